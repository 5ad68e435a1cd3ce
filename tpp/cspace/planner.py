"""Planning for the whole arm (version 2): TPP on configuration-space maps, one per quill height.

**Configuration space.** The planner works on a grid over ``(theta1, theta2)`` that fills the
joint box (cells of ``resolution_rad``, default 2 degrees). A cell is free when the arm at its
centre is free (:mod:`tpp.cspace.checker`: every body, the joint limits, the tool tip over the map),
and its room to spare is how far in joint space the arm can move from it and stay free (the
bodies' speed bounds, :meth:`tpp.cspace.checker.ArmChecker.room_rad`). That grid is a
:class:`~tpp.plane.space.FreeSpace` like the plane's, so TPP, TPP\\* and PRM run on it unchanged:
the same skeleton, the same ``alpha`` relaxation (in units of 0.01 rad here), the same graph with
start and goal joined by free segments, the same shortcutting, and every edge and segment proven
free by :class:`~tpp.cspace.checker.ArmChecker`. Two differences, both measured: grid edges that the
cells' rooms do not prove free are dropped rather than checked (conservative; a proof costs far more
here than in the plane), and are proven one by one only when no grid finds a path without them;
and the path is not tightened (that cuts corners into more vertices, and the polyline route of
the trajectory stage stops at each: on 30 generated scenarios leaving it out shortens the
certified motions by 16 % on average). Necks narrower than a cell get bridge cells
(:mod:`tpp.cspace.bridges`: a free point found in a non-free cell between free cells that are apart
is its node); their edges are proven or dropped as any moved node's, and the rooms near a neck
rarely prove them. Where the grid finds no path, grids of half the cell are tried, down to 1
degree, then the same with the edges checked exactly; bridges are made on the last of these
only, so they open necks that no grid opens and never change a path found without them (made on
the 2-degree exact grid as well, they changed one plan of 40 generated scenarios: found there
rather than on the 1-degree grid, but 25 % slower; they add 20 to 30 % to a map's time).
Path lengths are joint-space lengths [rad]; the start and goal configurations are the inverse
kinematics of the tool-tip points on each elbow branch the scenario allows, and a path may change
branch (through theta2 = 0) where the arm is free, unless the scenario fixes the elbow: then the
map holds that branch only.

**The Z axis: layered maps.** Raising the quill only ever frees the arm (:mod:`tpp.cspace.checker`),
so the motion is planned as: rise at the start to a traverse height, move in the plane of the joints
at that height, descend at the goal. Traverse heights (layers) are the higher end's height (no
extra lift: between the two ends' heights the vertical travel is the same whatever the height,
and the highest is the freest), the height that clears each obstacle's top by the safety margin
when that lies between it and the quill's top, and the top itself (tip at 0.22 m). On each layer
the quill sits at that height for the whole traverse, so low obstacles vanish from the higher
layers' maps. Each layer and elbow pair gives a path, and the planner keeps the one of smallest
**estimated motion time** (trying them in order of a lower bound on it, the estimate of the
straight joint-space move, and skipping those whose bound cannot win): every straight segment
of the path (the two vertical moves and the traverse's segments) from rest to rest, the slowest
joint deciding, with its velocity and acceleration limits, ``a / j`` for the jerk-limited ramps
and the time the smoothing of each segment's law adds; that is how the polyline route of the
trajectory stage moves. The estimate ignores
torque; the trajectory stage times the chosen path exactly and may blend the vertical and the
horizontal motions inside the free region.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scara import Scara, UnreachableError, ik
from scara.kinematics import tip_points
from tpp.core.homotopy import Side, Signature, class_constraints, describe_constraints
from tpp.core.plan import Candidate, Method, PlanResult, PlanStatus, Waypoints
from tpp.core.space import FreeSpace
from tpp.core.waypoints import path_length
from tpp.cspace.checker import ArmChecker
from tpp.cspace.classes import ArmClassPath
from tpp.cspace.estimate import estimated_time_s
from tpp.cspace.layer import DEFAULT_ALPHA_3D, RoadmapLayer
from tpp.cspace.search import (
    ClassSearch,
    motion_waypoints,
)
from tpp.cspace.space import DEFAULT_RESOLUTION_RAD, arm_space
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.shapes import obstacle_name
from tpp.tolerances import SAME_POINT_TOL_M

Array = NDArray[np.float64]

__all__ = ["DEFAULT_ALPHA_3D", "ArmPlan", "layers_of", "plan_arm_path"]

#: The finest grid tried before there is said to be no path [rad] (1 degree).
FINEST_RESOLUTION_RAD = math.radians(1.0)
#: PRM defaults in configuration space: samples and neighbour radius [rad].
PRM_SAMPLES_3D = 1500
PRM_RADIUS_RAD = 0.35
#: A traverse height clears an obstacle's top by the margin plus this [m].
_CLEAR_EXTRA_M = 1e-4
#: TPP takes its skeleton's path instead of its roadmap's when that is estimated this many
#: times faster (a clear gain: the estimate ignores the blends).
SKELETON_GAIN = 1.2


@dataclass(frozen=True)
class ArmPlan(PlanResult):
    """A planned motion of the whole arm: a :class:`~tpp.core.plan.PlanResult` whose ``points``
    are the tool tip ``[x, y, z]`` [m] at the joint waypoints ``q``, and whose ``length`` is the
    tool tip's 3-D polyline length.

    Attributes
    ----------
    q : (N, 3) ndarray
        Joint-space waypoints ``[theta1, theta2, d3]``: the start, the start raised to the
        traverse height, the traverse, the goal at the traverse height, the goal (repeated
        configurations dropped). The joint-space polyline is free.
    tip_z_m : float
        The traverse height of the tool tip [m].
    candidates : tuple of Candidate
        Every layer and elbow pair considered, in order of height.
    resolution_rad : float
        The configuration-space grid's cell that gave the result [rad].
    alternatives : tuple of ArmClassPath
        With ``alternatives > 1`` or a class constraint: motions in pairwise distinct arm
        classes (:mod:`tpp.cspace.classes`), the returned one first, then the others by their
        estimated time; otherwise empty.
    """

    q: NDArray[np.float64] = field(kw_only=True)
    tip_z_m: float = field(kw_only=True)
    candidates: tuple[Candidate, ...] = field(default=(), kw_only=True)
    resolution_rad: float = field(default=DEFAULT_RESOLUTION_RAD, kw_only=True)

    def with_class(self, chosen: ArmClassPath) -> ArmPlan:
        """The same plan with ``chosen``'s motion as its path (first in ``alternatives``)."""
        return dataclasses.replace(
            self,
            q=chosen.q,
            points=chosen.points,
            length=chosen.length,
            tip_z_m=chosen.tip_z_m,
            space=chosen.space,
            raw_points=chosen.raw_points,
            alternatives=(chosen, *(c for c in self.alternatives if c is not chosen)),
        )

    @property
    def elbows(self) -> tuple[int, int]:
        """The sign of theta2 at start and goal."""
        return (int(np.sign(self.q[0, 1]) or 1), int(np.sign(self.q[-1, 1]) or 1))


def layers_of(scenario: Scenario3D, robot: Scara) -> list[float]:
    """The traverse heights of the tool tip to try, lowest first (module docstring) [m]."""
    top = float(robot.z_tip(0.0))
    low = max(scenario.start[2], scenario.goal[2])
    margin = scenario.safety_margin_m
    heights = [low, top]
    for o in scenario.obstacles:
        z = (o.height_m or 0.0) + margin + _CLEAR_EXTRA_M
        if low < z < top:
            heights.append(z)
    if scenario.occupancy is not None and scenario.map_image_height_m is not None:
        z = scenario.map_image_height_m + margin + _CLEAR_EXTRA_M
        if low < z < top:
            heights.append(z)
    out: list[float] = []
    for z in sorted(heights):
        if not out or z - out[-1] > SAME_POINT_TOL_M:
            out.append(z)
    return out


def _end_configurations(
    robot: Scara, checker: ArmChecker, point: tuple[float, float, float], elbow: int | None
) -> list[NDArray[np.float64]]:
    """The free configurations ``(theta1, theta2)`` that put the tool tip at ``point``."""
    out = []
    at = checker.at(float(robot.d3_of_z_tip(point[2])))
    for branch in (1, -1) if elbow is None else (elbow,):
        try:
            q = ik(robot, point[:2], elbow=branch)
        except UnreachableError:
            continue
        if at.points_free(q[None])[0]:
            out.append(q)
    return out


def plan_arm_path(
    scenario: Scenario3D,
    method: Method | str = Method.TPP,
    *,
    alpha: float = DEFAULT_ALPHA_3D,
    seed: int = 0,
    robot: Scara | None = None,
    resolution_rad: float = DEFAULT_RESOLUTION_RAD,
    prm_samples: int = PRM_SAMPLES_3D,
    prm_radius_rad: float = PRM_RADIUS_RAD,
    layers: Sequence[float] | None = None,
    finest_rad: float = FINEST_RESOLUTION_RAD,
    exact_edges: bool = False,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    alternatives: int = 1,
    required: Signature | str | None = None,
    sides: Mapping[str, Side] | None = None,
    rooms: dict[float, tuple[dict[str, Any], dict[float, Any], dict[Any, Any]]] | None = None,
) -> ArmPlan:
    """Plan the whole arm's motion; the result's ``status`` says whether it worked.

    ``layers`` replaces the traverse heights of the tool tip to choose from (default
    :func:`layers_of`), e.g. one height to force going over or around [m]. When the grid finds
    no path, the planner tries again on grids of half the cell down to ``finest_rad``: a
    passage narrower than a cell needs a finer one; and when none of them does, again with the
    grid edges near the obstacles proven one by one (``exact_edges``) rather than dropped.

    ``waypoints``: ``shortcut`` (default) or ``raw`` (the roadmap path itself, no shortcut).
    ``alternatives``, ``required`` and ``sides`` ask for motions in distinct arm classes
    (:mod:`tpp.cspace.classes`), as :func:`tpp.plane.planner.plan_path` does in the plane: up to
    ``alternatives`` of them in ``alternatives``, the default motion first when it is accepted, the
    others by their estimated time; with a constraint the returned motion is the first accepted
    one. Classes are searched on the grid that gave the default motion.

    ``rooms``: per grid cell [rad], the links' rooms, each layer's rooms (per d3) and its maps
    and roadmaps that an earlier call on the same scenario, robot and margin computed; used and
    added to (the retries share it: a retry with other edges rebuilds the same maps).
    """
    method = Method(method)
    if method is Method.TPP and not (alpha >= 0 and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number >= 0, got {alpha!r}")
    if not (resolution_rad > 0 and math.isfinite(resolution_rad)):
        raise ValueError(f"resolution_rad must be > 0, got {resolution_rad!r}")
    if isinstance(alternatives, bool) or not isinstance(alternatives, int) or alternatives < 1:
        raise ValueError(f"alternatives must be an integer >= 1, got {alternatives!r}")
    if waypoints not in (Waypoints.SHORTCUT, Waypoints.RAW):
        raise ValueError(
            f"waypoints must be shortcut or raw for the whole arm, got {waypoints!r} (the "
            "paper's points are the tool point's, in the plane)"
        )
    waypoints = Waypoints(waypoints)
    constrained = required is not None or bool(sides)
    if sides:
        known = [obstacle_name(scenario, i) for i in range(len(scenario.obstacles))]
        for ident in sides:
            if ident not in known:
                names = ", ".join(known) or "none"
                raise ValueError(f"no obstacle {ident!r} in the scenario (obstacles: {names})")
    t0 = time.perf_counter()
    robot = robot or Scara()
    base = ArmChecker.from_scenario(scenario, robot, 0.0)
    starts = _end_configurations(robot, base, scenario.start, scenario.start_elbow)
    goals = _end_configurations(robot, base, scenario.goal, scenario.goal_elbow)
    d3_s, d3_g = (float(robot.d3_of_z_tip(p[2])) for p in (scenario.start, scenario.goal))
    candidates: list[Candidate] = []
    best: tuple[float, NDArray[np.float64], float, FreeSpace] | None = None
    best_pair: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    rooms = {} if rooms is None else rooms
    links, rooms_at, built = rooms.setdefault(resolution_rad, ({}, {}, {}))
    maps: dict[float, RoadmapLayer] = {}
    # Each layer and elbow pair, in order of a lower bound on its estimate (the vertical moves
    # plus the straight joint-space move); one whose bound cannot beat the best found is not
    # planned at all.
    todo = []
    heights = layers_of(scenario, robot) if layers is None else [float(z) for z in layers]
    for z in heights:
        d3 = float(robot.d3_of_z_tip(z))
        for qs in starts:
            for qg in goals:
                straight = motion_waypoints(np.vstack([qs, qg]), d3_s, d3, d3_g)
                todo.append((estimated_time_s(robot, straight), z, d3, qs, qg))
    todo.sort(key=lambda item: (item[0], item[1]))
    # Bridge cells on the last grid tried only (docstring): they never change a path found without.
    last = exact_edges and resolution_rad / 2.0 < finest_rad * (1 - 1e-9)

    def layer_at(z: float, d3: float) -> RoadmapLayer:
        if z not in maps:
            # The same map and roadmap as an earlier try's on this grid (only edges differ).
            key = (d3, last, method, alpha)
            if key not in built:
                space = arm_space(
                    scenario,
                    robot,
                    d3,
                    resolution_rad=resolution_rad,
                    checker=base,
                    links=links,
                    make_bridges=last,
                    rooms_at=rooms_at,
                )
                built[key] = (space, {})
            space, roadmaps = built[key]
            maps[z] = RoadmapLayer(
                space,
                method,
                alpha,
                seed,
                prm_samples,
                prm_radius_rad,
                exact_edges,
                waypoints,
                roadmaps=roadmaps,
            )
            if skeletons:
                maps[z].use_skeleton()
        return maps[z]

    # TPP's relaxed roadmap can lose a connection its skeleton has (a crowded map): on the last
    # grid, when no pair finds a path, every layer searches its skeleton too before "no path".
    skeletons: list[bool] = []  # [True] once they do (layers made later then do it too)
    for skeleton in (False, True):
        if skeleton:
            if best is not None or method is not Method.TPP or not last:
                break
            candidates.clear()
            skeletons.append(True)
            for layer in maps.values():
                layer.use_skeleton()
        for bound, z, d3, qs, qg in todo:
            elbows = (int(np.sign(qs[1]) or 1), int(np.sign(qg[1]) or 1))
            if best is not None and bound >= best[0]:
                candidates.append(Candidate(math.nan, elbows=elbows, tip_z_m=z))
                continue
            traverse = layer_at(z, d3)
            path = traverse.path(qs, qg)
            if path is None:
                candidates.append(Candidate(math.inf, elbows=elbows, length=math.inf, tip_z_m=z))
                continue
            q = motion_waypoints(path, d3_s, d3, d3_g)
            est = estimated_time_s(robot, q)
            candidates.append(Candidate(est, elbows=elbows, length=path_length(path), tip_z_m=z))
            if best is None or est < best[0] - 1e-12:
                best = (est, q, z, traverse.space)
                best_pair = (qs, qg)
    if best is not None and method is Method.TPP:
        # The relaxed roadmap can also keep a connection only the long way round (another
        # elbow pair, a detour) that its skeleton has short: where the skeleton's motion is
        # estimated clearly faster, it is the plan.
        for bound, z, d3, qs, qg in todo:
            if bound * SKELETON_GAIN >= best[0]:
                continue
            layer = layer_at(z, d3)
            path = layer.skeleton_path(qs, qg)
            if path is None:
                continue
            q = motion_waypoints(path, d3_s, d3, d3_g)
            est = estimated_time_s(robot, q)
            if est * SKELETON_GAIN < best[0]:
                best = (est, q, z, layer.space)
                best_pair = (qs, qg)
                # The pair's candidate is the path it now takes.
                elbows = (int(np.sign(qs[1]) or 1), int(np.sign(qg[1]) or 1))
                candidates[:] = [c for c in candidates if (c.tip_z_m, c.elbows) != (z, elbows)] + [
                    Candidate(est, elbows=elbows, length=path_length(path), tip_z_m=z)
                ]
    candidates.sort(key=lambda c: (c.tip_z_m, *(-e for e in c.elbows or ())))
    elapsed = time.perf_counter() - t0
    retry = None
    if best is None and starts and goals and method is not Method.PRM:
        if resolution_rad / 2.0 >= finest_rad * (1 - 1e-9):
            retry = (resolution_rad / 2.0, exact_edges)
        elif not exact_edges:
            retry = (DEFAULT_RESOLUTION_RAD, True)
    if retry is not None:
        finer = plan_arm_path(
            scenario,
            method,
            alpha=alpha,
            seed=seed,
            robot=robot,
            resolution_rad=retry[0],
            prm_samples=prm_samples,
            prm_radius_rad=prm_radius_rad,
            layers=layers,
            finest_rad=finest_rad,
            exact_edges=retry[1],
            waypoints=waypoints,
            alternatives=alternatives,
            required=required,
            sides=sides,
            rooms=rooms,
        )
        return dataclasses.replace(finer, compute_time_s=elapsed + finer.compute_time_s)
    common: dict[str, Any] = dict(
        method=method,
        alpha=alpha if method is Method.TPP else None,
        waypoints=waypoints,
        candidates=tuple(candidates),
        resolution_rad=resolution_rad,
    )
    if best is None:
        why = _no_path_reason(starts, goals)
        if starts and goals:
            why += f" (tried {_tried(method, resolution_rad, exact_edges, finest_rad)})"
        return _no_path(why, elapsed, common)
    _, q, z, space = best
    points = tip_points(robot, q)
    plan = ArmPlan(
        status=PlanStatus.OK,
        points=points,
        length=float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))),
        q=q,
        tip_z_m=z,
        compute_time_s=elapsed,
        space=space,
        **common,
    )
    if not (alternatives > 1 or constrained):
        return plan
    assert best_pair is not None
    search = ClassSearch(scenario, robot, todo, layer_at, (d3_s, d3_g), required, sides)
    classes = search.run(best, best_pair, alternatives)
    common["holes"] = search.holes_of(classes[0].tip_z_m if classes else z)
    common["constraints"] = class_constraints(alternatives, required, sides)
    if not classes:
        why = "no collision-free path " + (
            describe_constraints(required, sides) or "in another class"
        )
        return _no_path(why, time.perf_counter() - t0, common)
    chosen = dataclasses.replace(plan, alternatives=classes, **common).with_class(classes[0])
    return dataclasses.replace(chosen, compute_time_s=time.perf_counter() - t0)


def _no_path(why: str, elapsed: float, common: dict[str, Any]) -> ArmPlan:
    return ArmPlan(
        status=PlanStatus.NO_PATH,
        q=np.zeros((0, 3)),
        points=np.zeros((0, 3)),
        length=math.inf,
        tip_z_m=math.nan,
        compute_time_s=elapsed,
        message=why,
        **common,
    )


def _tried(method: Method, resolution_rad: float, exact_edges: bool, finest_rad: float) -> str:
    """What the planner tried before saying "no path" (:func:`plan_arm_path`'s retries: grids
    from the default down to ``finest_rad``, then the same grids with exact edges, then TPP's
    skeletons on the last)."""
    if method is Method.PRM:
        return f"PRM's roadmap on a grid of {math.degrees(resolution_rad):.3g} degrees"
    what = "TPP's roadmap" if method is Method.TPP else "the skeleton (TPP*)"
    if not exact_edges:
        return f"{what} on a grid of {math.degrees(resolution_rad):.3g} degrees"
    grids = [max(DEFAULT_RESOLUTION_RAD, resolution_rad)]
    while grids[-1] / 2.0 >= finest_rad * (1 - 1e-9):
        grids.append(grids[-1] / 2.0)
    sizes = " and ".join(f"{math.degrees(g):.3g}" for g in grids)
    tried = (
        f"{what} on grids of {sizes} degrees, then again with every edge near an obstacle proven"
    )
    return tried + (", then its skeleton on the last" if method is Method.TPP else "")


def _no_path_reason(starts: list[NDArray[np.float64]], goals: list[NDArray[np.float64]]) -> str:
    """Why no layer gave a path, for the message of a "no path" result."""
    if not (starts and goals):
        return "no free configuration at start or goal"
    why = "start and goal are not connected in the arm's free space"
    branches_s = {int(np.sign(q[1]) or 1) for q in starts}
    branches_g = {int(np.sign(q[1]) or 1) for q in goals}
    if not branches_s & branches_g:  # every motion must change branch
        (s,), (g,) = branches_s, branches_g
        why += (
            f": start (elbow {s:+d}) and goal (elbow {g:+d}) lie on different elbow branches, so "
            "the motion must change branch through the straight arm (theta2 = 0), and no free "
            "way does"
        )
    return why
