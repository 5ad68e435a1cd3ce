"""What "free" means for the whole arm (version 2), in configuration space.

A configuration ``q = (theta1, theta2, d3)`` is **free** when the joints are within their limits,
the tool tip's plan-view position lies in the map rectangle (tolerance ``HARD_TOL_M``; links may
overhang it) and every moving body (link 1, link 2, the quill) is at Euclidean distance >=
``safety_margin`` from every obstacle solid (``docs/formats.md``, version 2). Distances are the
exact closed form of :mod:`scara.bodies`. The planner's tests keep ``PLAN_BUFFER_M`` (10 um) more
than the margin, so that what it plans can be certified with bounds between samples.

:class:`ArmChecker` holds those tests for one scenario at one quill position ``d3`` (one layer of
the planner, :mod:`tpp.cspace.planner`), so that its points and segments are ``(theta1, theta2)``
and the planning machinery of the plane (:mod:`tpp.core.roadmap`, :mod:`tpp.core.graph`,
:mod:`tpp.core.waypoints`) runs on it unchanged. A straight joint-space segment from ``a`` to ``b``
is **proven** free with the bodies' speed bounds (:func:`scara.bodies.lipschitz_bounds`): no point
of body ``k`` moves more than ``D_k = L_k . |b - a|`` along it, so its clearance stays ``>= (c_k(a)
+ c_k(b) - D_k) / 2``; the tool tip moves at most ``(l1 + l2) |d theta1| + l2 |d theta2|``, which
bounds its distance to the map's sides the same way, and the joint box is convex. The map is a box
too, so the tip's room is also at least the smaller of its ends' less the tip path's distance from
its chord, at most ``(l1 d1^2 + l2 (d1 + d2)^2) / 8`` for joint steps ``d1, d2`` (the second
derivative's bound over 8): second order in the step, this proves pieces that leave a tip resting
on the map's edge, where the first-order bound never does. A segment that the
bound does not prove is first tested at points ``SAMPLE_STEP_RAD`` apart (refused if one is not
free), and each piece between them that the bound does not prove is halved, and its halves tested
the same way, down to ``MAX_SPLITS`` levels; it is refused when a point on it is not free or the
levels run out (conservative, never optimistic).

Quill positions: the quill's distances depend on ``d3`` only through its bottom, the tool tip at
``z = 0.22 - d3``; raising it (a smaller ``d3``) never brings it closer to a prism that stands on
the table. So a configuration that is free at ``d3`` is free at every ``d3' <= d3`` with the same
angles, and a vertical move up from a free configuration is free.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from scara import Scara
from scara.bodies import (
    MOVING_BODIES,
    Prism,
    body_distances,
    body_rows,
    circle_prism,
    lipschitz_bounds,
    packed_prisms,
    polygon_prism,
    rectangle_prism,
)
from scara.kinematics import fk
from tpp.problem.scenario import Circle, Obstacle, Rectangle, obstacle_name
from tpp.problem.scenario3d import Scenario3D
from tpp.tolerances import HARD_TOL_M, PLAN_BUFFER_M

if TYPE_CHECKING:
    from tpp.cspace.kernel import GridMemo, RoomsKernel

__all__ = [
    "EXACT_WITHIN_M",
    "MAX_SPLITS",
    "SAMPLE_STEP_RAD",
    "ArmChecker",
    "prisms_of",
]

#: Clearances are exact up to this much above the margin, lower bounds beyond [m].
EXACT_WITHIN_M = 0.05
#: Halvings of a segment piece that its bound does not prove free before it is refused.
MAX_SPLITS = 10
#: Largest joint step between the points at which a segment is first tested [rad].
SAMPLE_STEP_RAD = 0.02
#: From how many configurations :meth:`ArmChecker.rooms` computes link 1 once per theta1.
_UNIQUE_FROM = 256

Array = NDArray[np.float64]


def _prism(obstacle: Obstacle, name: str) -> Prism:
    height = obstacle.height_m
    if height is None:
        raise ValueError(f"{name}: a version-2 obstacle needs a height")
    if isinstance(obstacle, Circle):
        return circle_prism(obstacle.center, obstacle.radius_m, height_m=height, name=name)
    if isinstance(obstacle, Rectangle):
        return rectangle_prism(
            obstacle.center, obstacle.size, obstacle.angle_rad, height_m=height, name=name
        )
    return polygon_prism(obstacle.vertices(), height_m=height, name=name)


def prisms_of(scenario: Scenario3D) -> tuple[Prism, ...]:
    """The obstacle solids: one prism per obstacle, named as messages name it (its ``id`` or
    ``#index``), then the map image's dark pixels merged into rectangles of rows, each a prism of
    ``map_image_height_m`` named ``"map_image"``."""
    plan_view = scenario.plan_view()
    out = [_prism(o, obstacle_name(plan_view, i)) for i, o in enumerate(scenario.obstacles)]
    occ = scenario.occupancy
    if occ is not None and occ.any() and scenario.map_image_height_m is not None:
        res = scenario.map.resolution_m
        ox, oy = scenario.map.origin
        rows = occ.shape[0]
        boxes = []
        for r in range(rows):  # row 0 is the top of the image (largest y)
            cols = np.flatnonzero(occ[r])
            if cols.size == 0:
                continue
            # Runs of consecutive dark pixels of the row.
            breaks = np.flatnonzero(np.diff(cols) > 1)
            starts = np.concatenate([[cols[0]], cols[breaks + 1]])
            ends = np.concatenate([cols[breaks], [cols[-1]]]) + 1
            y0 = oy + (rows - 1 - r) * res
            boxes += [
                shapely.box(ox + a * res, y0, ox + b * res, y0 + res)
                for a, b in zip(starts, ends, strict=True)
            ]
        merged = shapely.union_all(boxes)
        for part in shapely.get_parts(merged):
            for piece in _simple_pieces(part, boxes):
                out.append(
                    polygon_prism(
                        np.asarray(piece.exterior.coords)[:-1],
                        height_m=scenario.map_image_height_m,
                        name="map_image",
                    )
                )
    return tuple(out)


def _simple_pieces(polygon: shapely.Polygon, boxes: list[shapely.Polygon]) -> list[shapely.Polygon]:
    """``polygon`` as simple polygons without holes: itself, or when it has holes (a ring of
    dark pixels) the rows' runs of pixels ``boxes`` it is made of, each a rectangle (a
    triangulation of a pixel outline has slivers no prism takes)."""
    if not polygon.interiors:
        return [polygon]
    inside = shapely.area(shapely.intersection(boxes, polygon)) > 0.0
    return [b for b, keep in zip(boxes, inside.tolist(), strict=True) if keep]


@dataclass(frozen=True)
class ArmChecker:
    """Exact tests of configurations ``(theta1, theta2)`` and straight joint-space segments at
    one quill position ``d3`` (module docstring).

    Attributes
    ----------
    robot : Scara
    prisms : tuple of Prism
    margin_m : float
    d3_m : float
        The quill position of this layer [m].
    map_lo, map_hi : (2,) ndarray
        The map rectangle [m].
    """

    robot: Scara
    prisms: tuple[Prism, ...]
    margin_m: float
    d3_m: float
    map_lo: Array
    map_hi: Array
    elbow: int | None = None  # when the scenario fixes it: theta2 keeps its sign

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario3D,
        robot: Scara,
        d3_m: float,
        *,
        prisms: tuple[Prism, ...] | None = None,
    ) -> ArmChecker:
        """The tests of ``scenario`` at ``d3_m``; ``prisms``: its :func:`prisms_of`, when the
        caller has them already."""
        lo = np.asarray(scenario.map.origin, dtype=float)
        return cls(
            robot=robot,
            prisms=prisms_of(scenario) if prisms is None else prisms,
            margin_m=scenario.safety_margin_m,
            d3_m=float(d3_m),
            map_lo=lo,
            map_hi=lo + np.asarray(scenario.map.size, dtype=float),
            elbow=scenario.elbow,
        )

    def at(self, d3_m: float) -> ArmChecker:
        """The same tests at another quill position."""
        return ArmChecker(
            self.robot,
            self.prisms,
            self.margin_m,
            float(d3_m),
            self.map_lo,
            self.map_hi,
            elbow=self.elbow,
        )

    # Bounds --------------------------------------------------------------------------------
    @functools.cached_property
    def speeds(self) -> Array:
        """Rows: per body (link 1, link 2, quill) and the tool tip, the most any point moves per
        radian of theta1 and of theta2 [m/rad]; last, theta2 itself (for a fixed elbow),
        ``(5, 2)``."""
        bounds = lipschitz_bounds(self.robot)
        rows = [bounds[name][:2] for name in MOVING_BODIES]
        rows.append(np.array([self.robot.l1_m + self.robot.l2_m, self.robot.l2_m]))
        rows.append(np.array([0.0, 1.0]))  # the elbow: theta2's distance from 0 [rad]
        return np.asarray(np.vstack(rows), dtype=float)

    @functools.cached_property
    def relevant(self) -> dict[str, NDArray[np.bool_]]:
        """Per body, the prisms that can come within the margin of it at this ``d3``: those
        whose top is less than the margin below the body's bottom (the others are cleared by the
        height gap alone, whatever the angles)."""
        heights = np.array([p.height_m for p in self.prisms], dtype=float)
        bodies = self.robot.bodies
        bottoms = {
            "link1": bodies.link1.z_range_m[0],
            "link2": bodies.link2.z_range_m[0],
            "quill": bodies.tip_height_m - self.d3_m,
        }
        reach = self.margin_m + PLAN_BUFFER_M
        return {name: heights > bottoms[name] - reach for name in MOVING_BODIES}

    def rooms(
        self,
        q: ArrayLike,
        *,
        known: dict[str, Array] | None = None,
        skip_below_rad: float = -math.inf,
        memo: GridMemo | None = None,
    ) -> Array:
        """Per body and for the tip, how far each configuration ``(N, 2)`` is from not free:
        ``(N, 5)``, the bodies' clearances minus the margin (over the :attr:`relevant`
        prisms; ``inf`` with none) and the tip's distance inside the map rectangle plus
        ``HARD_TOL_M`` [m], and with a fixed elbow ``elbow * theta2`` [rad] (else ``inf``);
        ``-inf`` outside the joint limits. Clearances beyond ``EXACT_WITHIN_M``
        of the margin are lower bounds (exact nearer: all that proofs need). ``known`` gives
        some bodies' columns already computed for the same ``q`` (links do not depend on d3).
        ``skip_below_rad``: where the tip's and the elbow's columns alone put the room in joint
        space (:meth:`room_rad`) at or below this, the bodies' columns are left ``inf`` (not
        computed: the configuration is that far from free whatever they are). ``memo``: what
        these ``q`` keep from one ``d3`` to the next (:class:`tpp.cspace.kernel.GridMemo`)."""
        q2 = np.atleast_2d(np.asarray(q, dtype=float))
        return self._kernel.rooms(q2, dict(known or {}), skip_below_rad, memo)

    def grid_memo(self, q: ArrayLike) -> GridMemo:
        """A :class:`~tpp.cspace.kernel.GridMemo` for configurations ``q`` ``(N, 2)``."""
        from tpp.cspace.kernel import GridMemo

        return GridMemo.of(
            np.atleast_2d(np.asarray(q, dtype=float)), self._kernel.lengths, len(self.prisms)
        )

    @functools.cached_property
    def _kernel(self) -> RoomsKernel:
        from tpp.cspace.kernel import RoomsKernel  # numba's import: see scara.bodies

        reach = self.margin_m + PLAN_BUFFER_M
        return RoomsKernel(
            d3_m=self.d3_m,
            lengths=np.array([self.robot.l1_m, self.robot.l2_m]),
            bodies=body_rows(self.robot),
            relevant=np.array([self.relevant[name] for name in MOVING_BODIES], dtype=bool).reshape(
                3, len(self.prisms)
            ),
            exact_below_m=reach + EXACT_WITHIN_M,
            packed=packed_prisms(self.prisms),
            reach_m=reach,
            box=np.array([self.map_lo, self.map_hi, [HARD_TOL_M, 0.0]], dtype=float),
            elbow=math.nan if self.elbow is None else float(self.elbow),
            limits=np.array(
                [self.robot.q_lower() - 1e-12, self.robot.q_upper() + 1e-12], dtype=float
            ),
            speeds=np.ascontiguousarray(self.speeds, dtype=float),
            norms=self._norms,
            unique_from=_UNIQUE_FROM,
        )

    @functools.cached_property
    def _norms(self) -> Array:
        return np.asarray(np.linalg.norm(self.speeds, axis=1), dtype=float)

    def room_rad(self, rooms: Array) -> Array:
        """The joint-space distance ``(N,)`` [rad] within which every configuration near one
        with ``rooms`` ``(N, 5)`` is still free: ``min_k rooms_k / |L_k|``."""
        from tpp.cspace.kernel import room_rad

        return room_rad(rooms, self._norms)

    # Points, segments, polylines (the interface of tpp.core.space.PathChecker)
    # ---------------------
    def points_free(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether each configuration ``(..., 2)`` is free at this layer's ``d3``."""
        p = np.asarray(points, dtype=float)
        flat = p.reshape(-1, 2)
        ok = np.all(self.rooms(flat) >= 0.0, axis=1) if flat.shape[0] else np.zeros(0, bool)
        return np.asarray(ok.reshape(p.shape[:-1]))

    def segments_free(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
        """Whether each straight joint-space segment ``[a_k, b_k]`` (``(N, 2)`` each) is proven
        free (module docstring)."""
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        # Compiled (tpp.cspace.kernel): points every SAMPLE_STEP_RAD along each segment, both
        # ends included; a segment with a point that is not free is refused at once, the others
        # are proven piece by piece, each piece halved up to MAX_SPLITS times.
        return self._kernel.segments_free(a, b, SAMPLE_STEP_RAD, MAX_SPLITS)

    def polyline_free(self, points: ArrayLike) -> bool:
        """Whether a joint-space polyline ``(N, 2)`` is free along its whole length."""
        p = np.asarray(points, dtype=float)
        if p.shape[0] == 1:
            return bool(self.points_free(p).all())
        return bool(self.segments_free(p[:-1], p[1:]).all())

    # Messages ------------------------------------------------------------------------------
    def why_not_free(self, q: ArrayLike) -> str | None:
        """Why configuration ``(theta1, theta2)`` is not free at this ``d3``, or None."""
        q2 = np.asarray(q, dtype=float).reshape(1, 2)
        lo, hi = self.robot.q_lower(), self.robot.q_upper()
        for j in range(2):
            if not lo[j] - 1e-12 <= q2[0, j] <= hi[j] + 1e-12:
                return (
                    f"theta{j + 1} = {q2[0, j]:.6g} rad is beyond its limits "
                    f"[{lo[j]:.6g}, {hi[j]:.6g}]"
                )
        tip = fk(self.robot, q2)[0]
        if np.any(tip < self.map_lo - HARD_TOL_M) or np.any(tip > self.map_hi + HARD_TOL_M):
            return f"the tool tip ({tip[0]:.6g}, {tip[1]:.6g}) is outside the map"
        full = np.array([[q2[0, 0], q2[0, 1], self.d3_m]])
        dist = body_distances(self.robot, full, self.prisms, exact_below_m=self.margin_m)
        worst = None
        for name in MOVING_BODIES:  # the nearest prism, the first body's on a tie
            row = dist[name][0]
            k = int(np.argmin(row)) if row.size else -1
            if k >= 0 and row[k] < self.margin_m and (worst is None or row[k] < worst[0]):
                worst = (float(row[k]), name, k)
        if worst is None:
            return None
        d, name, k = worst
        what = self.prisms[k].name or f"prisms[{k}]"
        if d <= 0.0:
            return f"{name} collides with {what}"
        return (
            f"{name} is inside the safety margin of {what} (distance {d:.6g} m < "
            f"{self.margin_m:.6g} m)"
        )
