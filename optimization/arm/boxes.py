"""A chain of joint-space boxes proven free around the planned motion: the arm's corridor.

Each box is ``[theta1_lo, theta1_hi] x [theta2_lo, theta2_hi] x [0, d3_hi]``. Raising the quill
only frees the arm (:mod:`tpp.cspace.checker`), so the box is free when its angle rectangle is free
with the quill at ``d3_hi``; that is proven by cutting the rectangle into cells of at most
``PROOF_CELL_RAD`` and checking, at each cell's centre, that every body's clearance (and the
tool tip's distance inside the map) exceeds how far the cell lets it move
(:meth:`tpp.cspace.checker.ArmChecker.rooms` against the speed bounds; exact, conservative). Every
configuration in a box is then free, and so is every curve whose points stay in the boxes: a
B-spline whose control points lie in one box stays in it (convex hull).

The chain follows the planned joint waypoints (densified): a box grows face by face, while the
grown rectangle stays proven free, around the first path point that the previous box does not
hold (or one a few steps back, so that the two overlap); where the path touches the margin (a
taut path does at its corners) the box grows around the point nearby with the most room. The
chain's guide polyline (start, a point in each overlap, goal) has every segment inside one box:
it is free, and it is the refinement's seed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.corridor import CorridorStatus
from tpp.cspace.checker import ArmChecker

__all__ = ["PROOF_CELL_RAD", "Box", "BoxCorridor", "box_around", "box_chain", "rectangle_free"]

Array = NDArray[np.float64]

#: Largest cell side of a box's proof [rad].
PROOF_CELL_RAD = 0.01
#: Spacing of the path points the chain is built on [rad] (and per metre of d3).
_STEP = 0.01
#: Growth: first step of a face [rad], doubled after each success; largest box side [rad].
_GROW_STEP = 0.02
_MAX_SIDE = 1.2
#: How far back along the path a new box may start, in path points.
_BACK = 6
#: A box centre with less room (half-side) than this is pushed away from the margin [rad].
_MIN_BUDGET = 0.004
_PUSH_RAD = 0.04
#: A path point this close to a box counts as followed by it [rad] (a taut path touches the
#: margin, where no box can hold it).
_NEAR_RAD = 0.03
#: At most this many boxes (a path that needs more gets the polyline route).
_MAX_BOXES = 60


@dataclass(frozen=True)
class Box:
    """An axis-aligned joint-space box ``[lo, hi]`` over ``(theta1, theta2, d3)``."""

    lo: Array
    hi: Array

    def contains(self, q: Array, tol: float = 1e-12) -> NDArray[np.bool_]:
        """Whether each configuration ``(N, 3)`` lies in the box."""
        return np.asarray(np.all((q >= self.lo - tol) & (q <= self.hi + tol), axis=-1))

    def intersect(self, other: Box) -> Box:
        return Box(np.maximum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    @property
    def empty(self) -> bool:
        return bool(np.any(self.hi < self.lo))


def rectangle_free(checker: ArmChecker, lo: Array, hi: Array) -> bool:
    """Whether the angle rectangle ``[lo, hi]`` (2,) is free at the checker's ``d3`` (proof in
    the module docstring)."""
    qlo, qhi = checker.robot.q_lower(), checker.robot.q_upper()
    if np.any(lo < qlo - 1e-12) or np.any(hi > qhi + 1e-12) or np.any(hi < lo):
        return False
    cells = np.maximum(1, np.ceil((hi - lo) / PROOF_CELL_RAD - 1e-9)).astype(int)
    half = 0.5 * (hi - lo) / cells
    axes = [lo[k] + half[k] * (2 * np.arange(cells[k]) + 1) for k in range(2)]
    centers = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    rooms = checker.rooms(centers)
    need = checker.speeds @ half  # per body (and tip): how far a cell lets a point move
    return bool(np.all(rooms >= need))


def _densify(q: Array) -> Array:
    pieces = [q[:1]]
    for a, b in itertools.pairwise(q):
        k = max(1, math.ceil(float(np.abs(b - a).max()) / _STEP))
        pieces.append(a + np.outer(np.arange(1, k + 1) / k, b - a))
    return np.vstack(pieces)


def _budget(checker: ArmChecker, centers: Array) -> Array:
    """Half-side of the largest square around each centre ``(N, 2)`` that its own rooms prove."""
    rooms = checker.rooms(centers)
    return np.asarray(np.min(rooms / checker.speeds.sum(axis=1), axis=1), dtype=float)


def _center(checker: ArmChecker, point: Array) -> Array | None:
    """``point``, or where its room is too small (a taut path touches the margin at corners) the
    point nearby with the most room, up to ``_PUSH_RAD`` away; None when there is no room."""
    if _budget(checker, point[None])[0] >= _MIN_BUDGET:
        return point
    angles = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    radii = _PUSH_RAD * 0.5 ** np.arange(4)[::-1]
    candidates = np.vstack([point[None], *(point + r * ring for r in radii)])
    budget = _budget(checker, candidates)
    best = int(np.argmax(budget))
    return candidates[best] if budget[best] > 0.0 else None


def _grow(checker: ArmChecker, point: Array) -> tuple[Array, Array] | None:
    """The largest rectangle grown face by face around ``point`` (2,) or a point near it
    (:func:`_center`), or None when not even a small one is proven free."""
    center = _center(checker, point)
    if center is None:
        return None
    budget = float(_budget(checker, center[None])[0])
    lo, hi = center - budget, center + budget
    if not rectangle_free(checker, lo, hi):
        return None
    steps = np.full((2, 2), _GROW_STEP)  # [axis, side]
    alive = np.ones((2, 2), dtype=bool)
    while alive.any():
        for axis, side in itertools.product(range(2), range(2)):
            if not alive[axis, side]:
                continue
            new_lo, new_hi = lo.copy(), hi.copy()
            if side == 0:
                new_lo[axis] -= steps[axis, side]
            else:
                new_hi[axis] += steps[axis, side]
            if new_hi[axis] - new_lo[axis] > _MAX_SIDE:
                alive[axis, side] = False
                continue
            # Only the new strip needs a proof.
            strip_lo, strip_hi = new_lo.copy(), new_hi.copy()
            if side == 0:
                strip_hi[axis] = lo[axis]
            else:
                strip_lo[axis] = hi[axis]
            if rectangle_free(checker, strip_lo, strip_hi):
                lo, hi = new_lo, new_hi
                steps[axis, side] *= 2.0
            elif steps[axis, side] > 0.25 * _GROW_STEP:
                steps[axis, side] *= 0.5
            else:
                alive[axis, side] = False
    return lo, hi


def _box_at(checker: ArmChecker, points: Array, i: int) -> Box | None:
    """A box grown around path point ``i``, its quill depth the deepest of the points that
    follow within a few steps (so that it can cover them)."""
    n = points.shape[0]
    for j in (min(n - 1, i + 40), min(n - 1, i + 10), i):
        d3_hi = float(points[i : j + 1, 2].max())
        grown = _grow(checker.at(d3_hi), points[i, :2])
        if grown is not None:
            lo, hi = grown
            return Box(np.array([lo[0], lo[1], 0.0]), np.array([hi[0], hi[1], d3_hi]))
    return None


def box_around(checker: ArmChecker, q: Array) -> Box | None:
    """A box proven free around configuration ``q`` (3,), its quill no deeper than ``q``'s: the
    square its own rooms prove, doubled once when the doubled one is proven too (cheap, unlike
    the corridor's growth); None when ``q`` has no room."""
    at = checker.at(float(q[2]))
    center = np.asarray(q[:2], dtype=float)
    budget = float(_budget(at, center[None])[0])
    if not budget > 0.0:
        return None
    lo, hi = center - budget, center + budget
    if rectangle_free(at, center - 2.0 * budget, center + 2.0 * budget):
        lo, hi = center - 2.0 * budget, center + 2.0 * budget
    return Box(np.array([lo[0], lo[1], 0.0]), np.array([hi[0], hi[1], float(q[2])]))


def _overlap(a: Box, b: Box) -> bool:
    """Whether two boxes share a region of positive size in the angles."""
    both = a.intersect(b)
    return bool(np.all(both.hi[:2] - both.lo[:2] > 1e-6) and both.hi[2] >= both.lo[2])


@dataclass(frozen=True)
class BoxCorridor:
    """A chain of joint-space boxes proven free, in path order (a
    :class:`~optimization.core.corridor.Corridor`), and a guide polyline through it: start, a
    point in the overlap of each pair of consecutive boxes, goal. Each guide segment lies in one
    box, so the guide is free."""

    boxes: list[Box]
    guide: Array
    status: CorridorStatus = CorridorStatus.OK
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.status is CorridorStatus.OK

    @property
    def num_regions(self) -> int:
        return len(self.boxes)

    def contains(self, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether each configuration ``(..., 3)`` lies in a box of the chain (grown by ``tol``)."""
        q = np.asarray(points, dtype=float)
        flat = q.reshape(-1, 3)
        inside = np.zeros(flat.shape[0], dtype=bool)
        for box in self.boxes:
            inside |= box.contains(flat, tol=tol)
        return inside.reshape(q.shape[:-1])


def _near(box: Box, points: Array) -> NDArray[np.bool_]:
    """Whether each path point ``(N, 3)`` is within ``_NEAR_RAD`` of the box in the angles (and
    its quill no deeper than the box's)."""
    gap = np.maximum(np.maximum(box.lo[:2] - points[:, :2], points[:, :2] - box.hi[:2]), 0.0)
    return np.asarray((np.hypot(gap[:, 0], gap[:, 1]) <= _NEAR_RAD) & (points[:, 2] <= box.hi[2]))


def _run(box: Box, points: Array, first: int) -> int:
    """The last index of the run of points from ``first`` that are near the box (``first - 1``
    when ``first`` is not)."""
    near = _near(box, points[first:])
    return first - 1 + (int(np.argmin(near)) if not near.all() else near.size)


def box_chain(checker: ArmChecker, q: Array) -> BoxCorridor | None:
    """Boxes proven free along the joint polyline ``q`` ``(N, 3)``, each overlapping the next,
    the first holding the start and the last the goal (module docstring); None when the path
    gets too close to the obstacles for one."""
    points = _densify(np.asarray(q, dtype=float))
    n = points.shape[0]
    first = _box_at(checker, points, 0)
    if first is None or not first.contains(points[0]):
        return None
    boxes = [first]
    covered = _run(first, points, 0)  # points 0..covered lie near the boxes so far
    while covered < n - 1 or not boxes[-1].contains(points[-1]):
        j = min(covered + 1, n - 1)
        order = [*range(j, max(0, j - _BACK) - 1, -1), *range(j + 1, min(n, j + 3 * _BACK))]
        found = None
        for i in order:
            box = _box_at(checker, points, i)
            if box is None or not _overlap(boxes[-1], box):
                continue
            end = _run(box, points, j)
            if end > covered or (j == n - 1 and box.contains(points[-1])):
                found = (box, max(end, covered))
                break
        if found is None or len(boxes) >= _MAX_BOXES:
            return None
        boxes.append(found[0])
        covered = found[1]
    if not boxes[-1].contains(points[-1]):
        return None
    guide = [points[0]]
    for a, b in itertools.pairwise(boxes):
        both = a.intersect(b)
        mid = 0.5 * (both.lo + both.hi)
        mid[2] = both.hi[2]  # the quill as deep as both boxes allow (as planned)
        guide.append(mid)
    guide.append(points[-1])
    return BoxCorridor(boxes, _straighten(np.vstack(guide), boxes))


def _straighten(guide: Array, boxes: list[Box]) -> Array:
    """Drop guide points while the segment that replaces them has both ends in one box (so it
    stays in that box): from each kept point, the farthest later one that shares a box."""
    keep = [0]
    while keep[-1] < guide.shape[0] - 1:
        i = keep[-1]
        for j in range(guide.shape[0] - 1, i, -1):
            ends = guide[[i, j]]
            if any(box.contains(ends).all() for box in boxes):
                keep.append(j)
                break
    return guide[keep]
