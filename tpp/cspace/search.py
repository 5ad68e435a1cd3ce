"""The arm classes of a scenario over its traverse heights and elbow pairs (the class options of
:func:`tpp.cspace.planner.plan_arm_path`; classes defined in :mod:`tpp.cspace.classes`).

:class:`ClassSearch` takes the default motion, then, pair by pair in the order of their lower
bounds (the vertical moves and the straight joint-space move), each layer's classes as roadmap
paths (:func:`tpp.cspace.classes.search_classes`), the shortest of each arm class kept per layer,
shortcut in one batch per layer, and keeps per arm class the motion of smallest estimated time.
A pair whose bound cannot beat the ``count``-th best estimate is not searched; a layer without
holes has one signature, so its pairs' planned motions are its classes' best.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from scara import Scara
from scara.kinematics import tip_points
from tpp.core.graph import RoadmapGraph
from tpp.core.homotopy import Holes, Side, Signature
from tpp.core.space import FreeSpace
from tpp.core.waypoints import path_length
from tpp.cspace.classes import (
    ArmClassPath,
    layer_holes,
    search_classes,
    shortcut_classes,
    tip_signature,
)
from tpp.cspace.estimate import estimated_time_s
from tpp.problem.scenario3d import Scenario3D

__all__ = [
    "CLASS_SPARE",
    "CONSTRAINED_CLASSES",
    "SHORTCUT_WINDOW",
    "ClassSearch",
    "Layer",
    "motion_waypoints",
]

Array = NDArray[np.float64]
#: Classes of the map searched per layer and elbow pair beyond those asked for (the map tells
#: apart some that the tool tip does not), and with a class constraint.
CLASS_SPARE = 2
CONSTRAINED_CLASSES = 12
#: Candidates per shortcut step (:func:`tpp.core.waypoints.shortcut`), the planner's and the
#: classes': a joint-space segment costs far more to prove than a segment in the plane.
SHORTCUT_WINDOW = 16


class Layer(Protocol):
    """What the search needs of one layer's roadmap (the planner's)."""

    space: FreeSpace

    def path(self, qs: Array, qg: Array) -> Array | None: ...

    def search_graph(
        self, qs: Array, qg: Array
    ) -> tuple[RoadmapGraph, NDArray[np.bool_]] | None: ...


def motion_waypoints(
    path: NDArray[np.float64], d3_start: float, d3_layer: float, d3_goal: float
) -> NDArray[np.float64]:
    """Rise, traverse, descend, as joint waypoints ``(N, 3)``; repeated ones dropped."""
    rows = [np.append(path[0], d3_start)]
    rows += [np.append(p, d3_layer) for p in path]
    rows.append(np.append(path[-1], d3_goal))
    q = np.vstack(rows)
    keep = np.ones(q.shape[0], dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(q, axis=0)) > 1e-12, axis=1)
    return q[keep]


class ClassSearch:
    """The arm classes of a scenario over its layers and elbow pairs (:func:`plan_arm_path`)."""

    def __init__(
        self,
        scenario: Scenario3D,
        robot: Scara,
        todo: list[tuple[float, float, float, NDArray[np.float64], NDArray[np.float64]]],
        layer_at: Callable[[float, float], Layer],
        d3_ends: tuple[float, float],
        required: Signature | str | None,
        sides: Mapping[str, Side] | None,
    ) -> None:
        self.scenario, self.robot, self.todo, self.layer_at = scenario, robot, todo, layer_at
        self.d3_ends = d3_ends
        self.required, self.sides = required, sides
        self._views: dict[float, tuple[Holes, Callable[[Signature], bool] | None]] = {}
        self.refused: dict[float, str] = {}
        self._caches: dict[float, dict[Any, Any]] = {}  # per layer, for the skeleton search

    def holes_of(self, z: float) -> Holes:
        return self._view(z)[0]

    def _view(self, z: float) -> tuple[Holes, Callable[[Signature], bool] | None]:
        """The layer's plan-view holes and its test of signatures (None: it takes no class the
        constraints name)."""
        if z not in self._views:
            view, holes = layer_holes(self.scenario, self.robot, z)
            accept: Callable[[Signature], bool] | None
            try:
                required = self.required
                if isinstance(required, str):
                    required = holes.parse(required)
                tall = {o.id for o in view.obstacles}
                for ident in self.sides or {}:
                    if ident not in tall:
                        raise ValueError(f"the tool tip passes over {ident} at this height")
                accept = holes.matcher(view, required=required, sides=self.sides)
            except ValueError as exc:
                self.refused[z] = str(exc)
                accept = None
            self._views[z] = (holes, accept)
        return self._views[z]

    def _entry(self, path: Array, sig: Signature, raw: Array, z: float) -> ArmClassPath:
        d3 = float(self.robot.d3_of_z_tip(z))
        q = motion_waypoints(path, self.d3_ends[0], d3, self.d3_ends[1])
        points = tip_points(self.robot, q)
        return ArmClassPath(
            points,
            float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))),
            sig,
            raw,
            traverse=path,
            q=q,
            elbows=(int(np.sign(path[0, 1]) or 1), int(np.sign(path[-1, 1]) or 1)),
            tip_z_m=z,
            estimated_s=estimated_time_s(self.robot, q),
            space=self.layer_at(z, d3).space,
        )

    def run(
        self,
        best: tuple[float, NDArray[np.float64], float, FreeSpace],
        pair: tuple[NDArray[np.float64], NDArray[np.float64]],
        count: int,
    ) -> tuple[ArmClassPath, ...]:
        """The default motion (when accepted) and the others by estimated time, up to ``count``
        in distinct arm classes.

        Raises
        ------
        ValueError
            When no layer takes the class constraints (naming why, layer by layer).
        """
        _, q_best, z_best, _ = best
        holes, accept = self._view(z_best)
        traverse = q_best[np.abs(q_best[:, 2] - self.robot.d3_of_z_tip(z_best)) < 1e-12, :2]
        default = self._entry(
            traverse, tip_signature(holes, self.robot, traverse), traverse, z_best
        )
        found: dict[tuple[str, tuple[int, int]], ArmClassPath] = {}
        if accept is not None and accept(default.signature):
            found[default.key] = default
        constrained = self.required is not None or bool(self.sides)
        per_pair = CONSTRAINED_CLASSES if constrained else count + CLASS_SPARE
        # Layer by layer (in the order of the pairs' bounds): each pair's classes as roadmap
        # paths, the shortest of each arm class kept, all of them shortcut in one batch.
        order: list[float] = []
        pending: dict[float, dict[tuple[str, tuple[int, int]], tuple[float, Array, Signature]]] = {}
        for bound, z, d3, qs, qg in self.todo:
            holes, accept = self._view(z)
            if accept is None:
                continue
            times = sorted(e.estimated_s for e in found.values())
            if len(times) >= count and bound >= times[count - 1]:
                continue
            layer = self.layer_at(z, d3)
            if not len(holes):  # one signature: the planner's own path is its class's best
                elbows = (int(np.sign(qs[1]) or 1), int(np.sign(qg[1]) or 1))
                known = found.get(("-", elbows))
                if known is not None and (known is default or known.estimated_s <= bound):
                    continue  # its class has a motion this pair cannot beat
                path = layer.path(qs, qg)
                sig = tip_signature(holes, self.robot, path) if path is not None else None
                if path is not None and sig is not None and accept(sig):
                    entry = self._entry(path, sig, path, z)
                    old = found.get(entry.key)
                    if old is None or (old is not default and entry.estimated_s < old.estimated_s):
                        found[entry.key] = entry
                continue
            graph = layer.search_graph(qs, qg)
            if graph is None:
                continue
            if z not in pending:
                order.append(z)
                pending[z] = {}
            cache = self._caches.setdefault(z, {})
            for raw, sig in search_classes(
                layer.space, graph[0], graph[1], holes, self.robot, count=per_pair, cache=cache
            ):
                elbows = (int(np.sign(raw[0, 1]) or 1), int(np.sign(raw[-1, 1]) or 1))
                key = (str(sig), elbows)
                length = path_length(raw)
                if not accept(sig) or (z == z_best and key == default.key):
                    continue
                if key not in pending[z] or length < pending[z][key][0]:
                    pending[z][key] = (length, raw, sig)
        # The shortest roadmap path of each arm class, shortest first, as many as may be kept:
        # only those are shortcut (segment proofs are most of the search's time).
        flat = sorted(
            (
                (length, z, key, raw, sig)
                for z in order
                for key, (length, raw, sig) in pending[z].items()
            ),
            key=lambda item: (item[0], item[1]),
        )
        kept: dict[tuple[str, tuple[int, int]], tuple[float, float, Array, Signature]] = {}
        for length, z, key, raw, sig in flat:
            if key not in kept and len(kept) < count + CLASS_SPARE:
                kept[key] = (length, z, raw, sig)
        for z in order:
            holes, _ = self._view(z)
            items = [(length, raw, sig) for length, zz, raw, sig in kept.values() if zz == z]
            if not items:
                continue
            paths = shortcut_classes(
                [raw for _, raw, _ in items],
                self.layer_at(z, float(self.robot.d3_of_z_tip(z))).space,
                holes,
                self.robot,
                window=SHORTCUT_WINDOW,
            )
            for (_, raw, sig), path in zip(items, paths, strict=True):
                entry = self._entry(path, sig, raw, z)
                old = found.get(entry.key)
                if old is None or (old is not default and entry.estimated_s < old.estimated_s):
                    found[entry.key] = entry
        if not self._views or all(a is None for _, a in self._views.values()):
            raise ValueError(
                "; ".join(f"at z = {z:.4f} m: {why}" for z, why in sorted(self.refused.items()))
            )
        head = [default] if found.get(default.key) is default else []
        rest = sorted(
            (e for e in found.values() if e is not default),
            key=lambda e: (e.estimated_s, e.tip_z_m, str(e.signature), e.elbows),
        )
        return tuple([*head, *rest][:count])
