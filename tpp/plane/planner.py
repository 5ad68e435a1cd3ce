"""Plan a path for the SCARA's tool point with TPP, TPP* or PRM.

Pipeline: ``Scenario -> FreeSpace -> roadmap -> graph (start and goal joined by free segments)
-> Dijkstra (scipy.sparse.csgraph) -> waypoints``. ``PlanResult.points`` holds, by default, the
shortcut waypoints (``waypoints="shortcut"``: fewest free segments along the roadmap path, then
pulled taut); ``waypoints="paper"`` gives the paper's points (roadmap nodes joined within a
neighbour radius, ~13 points for ~43 cm); ``waypoints="raw"`` the roadmap path itself.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara import Scara
from tpp.core.alternatives import ClassPath, class_paths, closed_passages
from tpp.core.graph import RoadmapGraph, connected_in_free_space
from tpp.core.holes import holes_of
from tpp.core.homotopy import (
    Holes,
    Side,
    Signature,
    class_constraints,
    describe_constraints,
)
from tpp.core.plan import Method, PlanResult, PlanStatus, Waypoints
from tpp.core.prm import prm_path
from tpp.core.roadmap import skeleton_roadmap, tpp_roadmap
from tpp.core.space import FreeSpace
from tpp.core.waypoints import paper_waypoints, path_length, shortcut, tighten
from tpp.plane.geometry import ObstacleField
from tpp.plane.space import free_space
from tpp.problem.scenario import Scenario

__all__ = ["DEFAULT_ALPHA", "PRM_RADIUS_M", "PRM_SAMPLES", "plan_path"]

#: Default TPP relaxation (cells; see :mod:`tpp.core.roadmap`).
DEFAULT_ALPHA = 4.0
#: PRM defaults: samples and neighbour radius [m] (the notes' baseline).
PRM_SAMPLES = 500
PRM_RADIUS_M = 0.10


def plan_path(
    scenario: Scenario,
    method: Method | str = Method.TPP,
    *,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    robot: Scara | None = None,
    space: FreeSpace | None = None,
    field: ObstacleField | None = None,
    alternatives: int = 1,
    required: Signature | str | None = None,
    sides: Mapping[str, Side] | None = None,
    prm_samples: int = PRM_SAMPLES,
    prm_radius_m: float = PRM_RADIUS_M,
) -> PlanResult:
    """Plan and return a :class:`PlanResult` whose ``status`` says whether it worked.

    Parameters
    ----------
    scenario : Scenario
    method : {"tpp", "tpp-star", "prm"}
    alpha : float, keyword-only
        TPP relaxation (>= 0); ignored by the other methods.
    seed : int, keyword-only
        PRM's random seed; ignored by the other methods.
    waypoints : Waypoints or its value, keyword-only
        What ``points`` holds (module docstring).
    robot : Scara, optional
    space : FreeSpace, optional
        A precomputed ``free_space(scenario, robot)`` (its time is then not counted).
    alternatives : int, keyword-only
        Up to this many paths in pairwise distinct homotopy classes (:mod:`tpp.core.alternatives`):
        the default path first, then the others shortest first, each pulled taut in its class.
        1 (default) plans exactly as without it.
    required : Signature or str, keyword-only
        Only paths of this class (as printed, e.g. ``"#0:L,#1:R"``).
    sides : mapping of str to {"left", "right"}, keyword-only
        Only paths that pass each named obstacle (``id``, or ``#index``) on that side.
    prm_samples, prm_radius_m : keyword-only
        PRM's number of samples and neighbour radius [m]; ignored by the other methods.

    Raises
    ------
    ValueError
        Bad ``method``, ``alpha``, ``waypoints``, ``alternatives``, ``required`` or ``sides``.
    """
    method = Method(method)
    if isinstance(alternatives, bool) or not isinstance(alternatives, int) or alternatives < 1:
        raise ValueError(f"alternatives must be an integer >= 1, got {alternatives!r}")
    if waypoints not in tuple(Waypoints):
        choices = ", ".join(w.value for w in Waypoints)
        raise ValueError(f"waypoints must be one of {choices}, got {waypoints!r}")
    waypoints = Waypoints(waypoints)
    if method is Method.TPP and not (alpha >= 0 and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number >= 0, got {alpha!r}")
    t0 = time.perf_counter()
    robot = robot or Scara()
    space = space or free_space(scenario, robot, field=field)
    start = np.asarray(scenario.start, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    roadmap = skeleton = graph = None
    prm_nodes = prm_edges = None
    if method is Method.PRM:
        if prm_samples < 2 or not (prm_radius_m > 0 and math.isfinite(prm_radius_m)):
            raise ValueError(
                f"prm_samples >= 2 and prm_radius_m > 0, got {prm_samples}, {prm_radius_m}"
            )
        rng = np.random.default_rng(seed)
        raw, prm_nodes, prm_edges = prm_path(space, start, goal, rng, prm_samples, prm_radius_m)
    else:
        skeleton = skeleton_roadmap(space)
        roadmap = (
            skeleton if method is Method.TPP_STAR else tpp_roadmap(space, alpha, skeleton=skeleton)
        )
        graph = RoadmapGraph.build(space, roadmap, skeleton, start, goal)
        raw = graph.path()
    common: dict[str, Any] = dict(
        method=method,
        alpha=alpha if method is Method.TPP else None,
        seed=seed if method is Method.PRM else None,
        prm=(prm_samples, prm_radius_m) if method is Method.PRM else None,
        waypoints=waypoints,
        space=space,
        roadmap=roadmap,
        prm_nodes=prm_nodes,
        prm_edges=prm_edges,
    )
    if raw is None:
        if method is Method.PRM and connected_in_free_space(space, start, goal):
            status, msg = (
                PlanStatus.PRM_FAILED,
                (
                    f"prm did not connect start and goal with {prm_samples} samples "
                    f"(radius {prm_radius_m} m, seed {seed}); a path exists"
                ),
            )
        else:
            status, msg = PlanStatus.NO_PATH, "start and goal are not connected in the free space"
        empty = np.zeros((0, 2))
        return PlanResult(
            status=status,
            points=empty,
            length=math.inf,
            raw_points=empty,
            compute_time_s=time.perf_counter() - t0,
            message=msg,
            **common,
        )
    points = _finish(raw, space, waypoints)
    found: tuple[ClassPath, ...] = ()
    if alternatives > 1 or required is not None or sides:
        holes = holes_of(scenario, robot)
        if isinstance(required, str):
            required = holes.parse(required)
        accept = holes.matcher(scenario, required=required, sides=sides)
        found = _in_classes(
            space,
            holes,
            raw,
            points,
            waypoints,
            alternatives,
            accept,
            graph or _tpp_graph(space, alpha, start, goal),
            skeleton,
        )
        common["holes"] = holes
        common["constraints"] = class_constraints(alternatives, required, sides)
        if not found:
            why = _why_not(space, holes, required, skeleton) if required is not None else ""
            return PlanResult(
                status=PlanStatus.NO_PATH,
                points=np.zeros((0, 2)),
                length=math.inf,
                raw_points=np.zeros((0, 2)),
                compute_time_s=time.perf_counter() - t0,
                message="no collision-free path " + describe_constraints(required, sides) + why,
                **common,
            )
        points, raw = found[0].points, found[0].raw_points
    return PlanResult(
        status=PlanStatus.OK,
        points=points,
        length=path_length(points),
        raw_points=raw,
        compute_time_s=time.perf_counter() - t0,
        alternatives=found,
        **common,
    )


def _tpp_graph(
    space: FreeSpace, alpha: float, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> RoadmapGraph:
    """TPP's roadmap graph with ``alpha``: what alternatives of a PRM plan are searched on."""
    skeleton = skeleton_roadmap(space)
    roadmap = tpp_roadmap(space, alpha, skeleton=skeleton)
    return RoadmapGraph.build(space, roadmap, skeleton, start, goal)


def _finish(
    raw: NDArray[np.float64], space: FreeSpace, waypoints: Waypoints
) -> NDArray[np.float64]:
    """The waypoints of a roadmap path (module docstring)."""
    if waypoints is Waypoints.SHORTCUT:
        return tighten(shortcut(raw, space.checker), space.checker)
    if waypoints is Waypoints.PAPER:
        return paper_waypoints(raw, space.checker)
    return raw


def _in_classes(
    space: FreeSpace,
    holes: Holes,
    raw: NDArray[np.float64],
    points: NDArray[np.float64],
    waypoints: Waypoints,
    count: int,
    accept: Callable[[Signature], bool],
    graph: RoadmapGraph,
    skeleton: NDArray[np.bool_] | None,
) -> tuple[ClassPath, ...]:
    """The default path (if accepted), then paths of other accepted classes, shortest first."""
    first = ClassPath(points, path_length(points), holes.signature(points), raw)
    head = [first] if accept(first.signature) else []
    others = class_paths(
        space,
        holes,
        count=count - len(head),
        accept=lambda sig: sig != first.signature and accept(sig),
        taut=waypoints is Waypoints.SHORTCUT,
        graph=graph,
        skeleton=skeleton,
        spare=1,
    )
    if waypoints is Waypoints.PAPER:
        others = [
            ClassPath(p, path_length(p), o.signature, o.raw_points)
            for o in others
            for p in [paper_waypoints(o.raw_points, space.checker)]
        ]
    return tuple([*head, *others][:count])


def _why_not(
    space: FreeSpace, holes: Holes, required: Signature, skeleton: NDArray[np.bool_] | None
) -> str:
    """Why a class has no path, when it is a passage the free space does not open ("" else)."""
    pairs = closed_passages(space, holes, required, skeleton=skeleton)
    if not pairs:
        return ""
    parts = []
    for i, j in pairs:
        a, b = (shapely.Polygon(holes.holes[k].outline) for k in (i, j))
        parts.append(
            f"between {holes.holes[i].name} and {holes.holes[j].name} "
            f"(their grown shapes {shapely.distance(a, b):.4f} m apart)"
        )
    return (
        ": the class passes "
        + " and ".join(parts)
        + f", where the free space's grid (cells of {space.grid.cell} m) opens no passage"
    )
