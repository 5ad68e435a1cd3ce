"""Homotopy classes of the whole arm's motions (version 2): the tool tip's plan view around the
solids it cannot pass over, searched for on the configuration-space map.

**What a class is.** On a traverse height ``z`` the tool tip cannot pass over a solid whose top
is less than the safety margin below ``z``: in the plan view such a solid is a hole for the tool
tip, as an obstacle is for the tool point in version 1. The holes of a layer are the plane's
(:func:`tpp.core.holes.holes_of` on :func:`tall_view`, the plan view with those solids only),
named as there by the obstacles' ids; the **signature** of a motion is the plane's signature of
its tool tip's plan-view path around them (``post:L``: the tip passes the post with it on its
left). A solid that the traverse passes over is no hole of that layer and is left out of the
signature, so going over a low block and around it are different classes. An arm class is a
signature with the elbow branches at start and goal: the branches are different classes of the
joint motion (theta2 > 0 and < 0 are joined only through the straight arm).

**How classes are found.** The planner searches the configuration-space map (rad), where the
tool tip's holes are the configurations that put the tip at each hole's inside point (one per
elbow branch, :func:`cspace_holes`): those configurations are never free, and a joint-space path
that winds around neither of them sweeps the same angle around the plan-view point whatever
its shape, so the homotopy classes on the map refine the tool tip's. The search of
:func:`tpp.core.alternatives.class_paths` runs on the layer's TPP roadmap with those points as
holes, each class's path is shortcut with them as guard (it keeps its class, as every planned
arm path, without tightening; :func:`shortcut_classes`), and its plan-view signature is read from
the tool tip's path (:func:`tip_signature`, the joint segments sampled finely). Shortcutting keeps
the class on the map, hence the signature, which is therefore read on the roadmap path first,
and only the best roadmap path of each class is shortcut.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scara import Scara, UnreachableError, ik
from scara.kinematics import fk
from tpp.core.alternatives import ClassPath, class_paths
from tpp.core.graph import RoadmapGraph
from tpp.core.holes import holes_of
from tpp.core.homotopy import Hole, Holes, Signature, principal_angle
from tpp.core.space import FreeSpace
from tpp.core.waypoints import shortcut_many
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.shapes import obstacle_name

__all__ = [
    "ArmClassPath",
    "cspace_holes",
    "layer_holes",
    "search_classes",
    "shortcut_classes",
    "tall_view",
    "tip_signature",
]

Array = NDArray[np.float64]
#: The joint-space step of the samples on which the tool tip's signature is read [rad]: the tip
#: moves at most (l1 + l2) * step between samples (6 mm), far less than its distance to a hole's
#: point (the quill's radius at least).
TIP_SAMPLE_RAD = math.radians(0.5)


@dataclass(frozen=True)
class ArmClassPath(ClassPath):
    """A motion of one arm class: a :class:`~tpp.core.alternatives.ClassPath` whose ``points``
    are the tool tip ``[x, y, z]`` [m] at the joint waypoints ``q``, ``length`` the tip's 3-D
    polyline length, ``signature`` the tool tip's plan-view class (module docstring) and
    ``raw_points`` the roadmap path ``(theta1, theta2)`` it was made from.

    Attributes
    ----------
    traverse : (N, 2) ndarray
        The traverse's joint waypoints ``(theta1, theta2)``; the polyline is free.
    q : (M, 3) ndarray
        The whole motion's joint waypoints (rise, traverse, descent).
    elbows : (int, int)
        The sign of theta2 at start and goal.
    tip_z_m : float
        The traverse height [m].
    estimated_s : float
        The planner's estimate of the motion's time (:func:`tpp.cspace.estimate.estimated_time_s`).
    space : FreeSpace
        The layer's map.
    """

    traverse: Array = field(kw_only=True, repr=False)
    q: Array = field(kw_only=True, repr=False)
    elbows: tuple[int, int] = field(kw_only=True)
    tip_z_m: float = field(kw_only=True)
    estimated_s: float = field(kw_only=True)
    space: FreeSpace = field(kw_only=True, repr=False, compare=False)

    @property
    def key(self) -> tuple[str, tuple[int, int]]:
        """What makes two motions one arm class: the signature as printed and the elbows."""
        return (str(self.signature), self.elbows)


def tall_view(scenario: Scenario3D, tip_z_m: float) -> Scenario:
    """The plan view (version 1) with only the solids the tool tip cannot pass over at
    ``tip_z_m``: those whose top is less than the margin below it. Each kept obstacle is named
    as in the whole scenario (its ``id``, else its ``#index`` there)."""
    margin = scenario.safety_margin_m
    kept = tuple(
        dataclasses.replace(o, id=obstacle_name(scenario, i))
        for i, o in enumerate(scenario.obstacles)
        if (o.height_m or 0.0) + margin > tip_z_m
    )
    image = (
        scenario.occupancy is not None
        and scenario.map_image_height_m is not None
        and scenario.map_image_height_m + margin > tip_z_m
    )
    view = scenario.plan_view()
    return dataclasses.replace(
        view,
        obstacles=kept,
        occupancy=view.occupancy if image else None,
        map_image=view.map_image if image else None,
    )


def layer_holes(scenario: Scenario3D, robot: Scara, tip_z_m: float) -> tuple[Scenario, Holes]:
    """The tool tip's plan view at ``tip_z_m`` and its holes (module docstring)."""
    view = tall_view(scenario, tip_z_m)
    return view, holes_of(view, robot)


def cspace_holes(plan: Holes, robot: Scara, qs: Array, qg: Array) -> Holes:
    """The configurations that put the tool tip at each plan-view hole's point, on each elbow
    branch that reaches it, as holes of the configuration-space map for paths ``qs -> qg``."""
    holes, points = [], []
    for hole in plan.holes:
        for branch in (1, -1):
            try:
                q = ik(robot, np.asarray(hole.point, dtype=float), elbow=branch)
            except UnreachableError:
                continue
            holes.append(Hole(f"{hole.name}@{branch:+d}", hole.obstacles, (q[0], q[1]), q[None]))
            points.append(q)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    v = np.stack([qs[None, :] - pts, qg[None, :] - pts], axis=1)
    return Holes(
        holes=tuple(holes),
        points=pts,
        start=np.asarray(qs, dtype=float),
        goal=np.asarray(qg, dtype=float),
        base_angles=np.asarray(principal_angle(v[:, 0], v[:, 1]), dtype=float).reshape(-1),
    )


def tip_signature(plan: Holes, robot: Scara, path: Array) -> Signature:
    """The plan-view signature of the tool tip along the joint polyline ``path`` ``(N, 2)``."""
    step = np.diff(path, axis=0)
    n = np.maximum(1, np.ceil(np.max(np.abs(step), axis=1) / TIP_SAMPLE_RAD)).astype(int)
    seg = np.repeat(np.arange(n.size), n)
    t = (np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n) + 1) / n[seg]
    rows = [path[:1], path[seg] + t[:, None] * step[seg]]
    tips = fk(robot, np.vstack(rows))
    return plan.signature(tips)


def search_classes(
    space: FreeSpace,
    graph: RoadmapGraph,
    skeleton: NDArray[np.bool_],
    plan: Holes,
    robot: Scara,
    *,
    count: int,
    cache: dict[Any, Any] | None = None,
) -> list[tuple[Array, Signature]]:
    """Up to ``count`` roadmap paths from ``graph.start`` to ``graph.goal`` in distinct classes
    of the map (module docstring), shortest first, each with the tool tip's plan-view signature.
    Classes of the map that the tool tip does not tell apart give the same signature; the caller
    keeps the best of them and shortcuts it (:func:`shortcut_classes`). ``cache``: one dict per
    layer (:func:`tpp.core.alternatives.skeleton_classes`)."""
    holes = cspace_holes(plan, robot, graph.start, graph.goal)
    found = class_paths(
        space, holes, count=count, taut=False, graph=graph, skeleton=skeleton, cache=cache
    )
    return [(c.points, tip_signature(plan, robot, c.points)) for c in found]


def shortcut_classes(
    raws: list[Array], space: FreeSpace, plan: Holes, robot: Scara, *, window: int
) -> list[Array]:
    """Shortcut roadmap paths of one layer, each kept in its class (all in one batch): the guard
    is the layer's configuration-space holes, the same for every pair of ends."""
    if not raws:
        return []
    guard = cspace_holes(plan, robot, raws[0][0], raws[0][-1])
    return shortcut_many(raws, space.checker, guard=guard, window=window)
