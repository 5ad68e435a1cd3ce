"""From a roadmap path to waypoints: collision-checked shortcutting, or the paper's spacing.

Every segment these functions emit is checked against the true geometry with
:class:`tpp.core.space.PathChecker`. Given a :class:`ClassGuard` (:class:`tpp.core.homotopy.Holes`),
:func:`shortcut` and :func:`tighten` also keep the path's homotopy class: a shortcut or a move is
taken only when the old and the new piece enclose no hole.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from tpp.core.space import PathChecker

__all__ = [
    "ClassGuard",
    "paper_waypoints",
    "path_length",
    "shortcut",
    "shortcut_many",
    "tighten",
    "tighten_many",
]

#: The paper's neighbour radius between consecutive path points, in the space's unit (0.035 m:
#: ~13 points for ~43 cm in the plane).
PAPER_NEIGHBOUR_RADIUS = 0.035


def path_length(points: NDArray[np.float64]) -> float:
    """Length of a polyline ``(N, 2)`` [m]."""
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


class ClassGuard(Protocol):
    """Keeps a path in its homotopy class while it is shortened
    (:class:`tpp.core.homotopy.Holes`)."""

    def shortcut_mask(
        self, raw: NDArray[np.float64], i: int, later: NDArray[np.intp]
    ) -> NDArray[np.bool_]:
        """Whether ``raw[i..j]`` may become the segment ``raw[i] -> raw[j]``, for ``j`` in later."""
        ...

    def loops_free(self, loops: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each closed polygon ``(M, L, 2)`` encloses no hole."""
        ...


def shortcut(
    raw: NDArray[np.float64],
    checker: PathChecker,
    *,
    guard: ClassGuard | None = None,
    window: int | None = None,
) -> NDArray[np.float64]:
    """Return the greedy fewest-segment subsequence of ``raw`` whose segments are free.

    From each kept point the next one is the farthest later point of ``raw`` that it sees
    (all candidates are tested in one batch), and with ``guard`` one whose shortcut keeps the
    class. ``raw`` must be a free polyline itself. With ``window``, only the next ``window``
    points are candidates unless the last of them is seen (then all are): the same result on a
    path that hugs curved margins, at a cost linear in its length.
    """
    return shortcut_many([raw], checker, guard=guard, window=window)[0]


def shortcut_many(
    raws: Sequence[NDArray[np.float64]],
    checker: PathChecker,
    *,
    guard: ClassGuard | None = None,
    window: int | None = None,
) -> list[NDArray[np.float64]]:
    """:func:`shortcut` of several polylines at once: the same result for each, with the
    candidates of all of them tested in one batch per step."""
    keeps = [[0] for _ in raws]
    cur = [0] * len(raws)
    active = [j for j, r in enumerate(raws) if r.shape[0] > 1]
    while active:
        later = {j: np.arange(cur[j] + 1, raws[j].shape[0]) for j in active}
        near = {
            j: later[j][:window] for j in active if window is not None and later[j].size > window
        }
        full = [j for j in active if j not in near]
        for j, ok in zip(near, _visible(raws, checker, guard, cur, near), strict=True):
            if ok.any() and not ok[-1]:
                cur[j] = int(near[j][ok].max())
            else:
                full.append(j)
        full.sort()
        for j, ok in zip(full, _visible(raws, checker, guard, cur, later, full), strict=True):
            visible = later[j][ok]
            if visible.size == 0:
                raise RuntimeError(
                    f"roadmap segment {cur[j]}->{cur[j] + 1} is not free: raster bug"
                )
            cur[j] = int(visible.max())
        for j in active:
            keeps[j].append(cur[j])
        active = [j for j in active if cur[j] < raws[j].shape[0] - 1]
    return [r[k] for r, k in zip(raws, keeps, strict=True)]


def _visible(
    raws: Sequence[NDArray[np.float64]],
    checker: PathChecker,
    guard: ClassGuard | None,
    cur: list[int],
    candidates: dict[int, NDArray[np.intp]],
    which: Sequence[int] | None = None,
) -> list[NDArray[np.bool_]]:
    """For each polyline ``j`` in ``which`` (default: all of ``candidates``), whether the
    segment from its point ``cur[j]`` to each candidate is free (and keeps the class)."""
    which = list(candidates) if which is None else which
    if not which:
        return []
    if guard is None:
        kept = [np.ones(candidates[j].size, dtype=bool) for j in which]
    else:  # only the shortcuts that keep the class are proven free
        kept = [guard.shortcut_mask(raws[j], cur[j], candidates[j]) for j in which]
    a = np.vstack(
        [
            np.repeat(raws[j][cur[j] : cur[j] + 1], k.sum(), 0)
            for j, k in zip(which, kept, strict=True)
        ]
    )
    b = np.vstack([raws[j][candidates[j][k]] for j, k in zip(which, kept, strict=True)])
    free = np.split(checker.segments_free(a, b), np.cumsum([k.sum() for k in kept])[:-1])
    out = []
    for k, f in zip(kept, free, strict=True):
        ok = np.zeros(k.size, dtype=bool)
        ok[k] = f
        out.append(ok)
    return out


def densify(points: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    """Insert points so that no segment is longer than ``step`` (the vertices are kept)."""
    pieces = [points[:1]]
    for a, b in itertools.pairwise(points):
        k = max(1, math.ceil(float(np.linalg.norm(b - a)) / step - 1e-9))
        pieces.append(a + np.outer(np.arange(1, k) / k, b - a))
        pieces.append(b[None])
    return np.vstack(pieces)


def tighten(
    points: NDArray[np.float64],
    checker: PathChecker,
    *,
    rounds: int = 2,
    passes: int = 1,
    guard: ClassGuard | None = None,
    min_turn_rad: float = 0.0,
) -> NDArray[np.float64]:
    """Pull the polyline taut while its segments stay free; it never gets longer.

    Two moves, each only ever shortening the path: *sliding* an interior vertex toward its
    projection on its neighbours' chord, by the largest free fraction among ``1, 1/2, ... 1/512``
    of the way (``|a - v| + |v - b|`` is convex in ``v``), and *cutting* a corner ``a, v, b`` into
    ``a, a', b', b`` with ``a'``, ``b'`` on its two segments, as far from ``v`` as the new segment
    stays free (so the path can wrap around a curved margin). Vertices whose neighbours see each
    other are dropped. ``rounds`` of cutting, each followed by ``passes`` of sliding, until a
    round gains nothing. With ``guard``, a move is taken only when it sweeps over no hole (the
    class is kept). Corners that turn by less than ``min_turn_rad`` are not cut (it bounds how
    many vertices an arc gets).
    """
    return tighten_many(
        [points], checker, rounds=rounds, passes=passes, guard=guard, min_turn_rad=min_turn_rad
    )[0]


def tighten_many(
    paths: Sequence[NDArray[np.float64]],
    checker: PathChecker,
    *,
    rounds: int = 2,
    passes: int = 1,
    guard: ClassGuard | None = None,
    min_turn_rad: float = 0.0,
) -> list[NDArray[np.float64]]:
    """:func:`tighten` of several polylines at once: the same result for each, with the moves
    of all of them checked in one batch."""
    out = list(paths)
    active = list(range(len(out)))
    for _ in range(rounds):
        if not active:
            break
        before = [path_length(out[j]) for j in active]
        batch = _Batch.of([out[j] for j in active])
        batch = _pull(_cut(batch, checker, guard, min_turn_rad), checker, passes, guard)
        still = []
        for j, part, length in zip(active, batch.split(), before, strict=True):
            out[j] = part
            if path_length(part) <= length - 1e-7:
                still.append(j)
        active = still
    return out


@dataclass(frozen=True)
class _Batch:
    """Polylines end to end, ``points (N, 2)``, with the number of points of each."""

    points: NDArray[np.float64]
    sizes: NDArray[np.intp]

    @classmethod
    def of(cls, paths: Sequence[NDArray[np.float64]]) -> _Batch:
        return cls(np.vstack(paths), np.array([p.shape[0] for p in paths], dtype=np.intp))

    def split(self) -> list[NDArray[np.float64]]:
        return np.split(self.points, np.cumsum(self.sizes)[:-1])

    def local(self) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
        """Per point: its path, its index in the path, the index of its path's last point."""
        path = np.repeat(np.arange(self.sizes.size), self.sizes)
        starts = np.cumsum(self.sizes) - self.sizes
        return path, np.arange(self.points.shape[0]) - starts[path], (self.sizes - 1)[path]


def _cut(
    batch: _Batch,
    checker: PathChecker,
    guard: ClassGuard | None = None,
    min_turn_rad: float = 0.0,
) -> _Batch:
    """Cut every corner whose cut is free (module docstring of :func:`tighten`), except those
    that turn by less than ``min_turn_rad``."""
    points = batch.points
    path, local, last = batch.local()
    k = np.nonzero((local > 0) & (local < last))[0]
    if k.size == 0:
        return batch
    a, v, b = points[k - 1], points[k], points[k + 1]
    # Cut points along each side, measured from v; the same fraction of the shorter side.
    side = np.minimum(np.linalg.norm(a - v, axis=1), np.linalg.norm(b - v, axis=1))
    ua = (a - v) / np.maximum(np.linalg.norm(a - v, axis=1), 1e-300)[:, None]
    ub = (b - v) / np.maximum(np.linalg.norm(b - v, axis=1), 1e-300)[:, None]
    # At most half of the shorter side, so that cuts of neighbouring corners never overlap.
    dist = 0.5 * side[:, None] * _FRACTIONS[None, :]
    pa = v[:, None, :] + dist[..., None] * ua[:, None, :]
    pb = v[:, None, :] + dist[..., None] * ub[:, None, :]
    ok = checker.segments_free(pa.reshape(-1, 2), pb.reshape(-1, 2)).reshape(k.size, -1)
    if guard is not None:  # the cut-off triangle (pa, v, pb) must hold no hole
        tri = np.stack([pa, np.broadcast_to(v[:, None, :], pa.shape), pb], axis=2)
        ok &= guard.loops_free(tri.reshape(-1, 3, 2)).reshape(ok.shape)
    if min_turn_rad > 0.0:  # a nearly straight corner gains ~turn^2 / 8 of its sides: skip it
        turn = np.pi - np.arccos(np.clip(np.einsum("ij,ij->i", ua, ub), -1.0, 1.0))
        ok &= (turn >= min_turn_rad)[:, None]
    first = np.argmax(ok, axis=1)
    rows = np.arange(k.size)
    cut = ok[rows, first] & (dist[rows, first] > 1e-7)
    # A cut corner becomes its two cut points, in place.
    counts = np.ones(points.shape[0], dtype=np.intp)
    counts[k[cut]] = 2
    out = np.repeat(points, counts, axis=0)
    at = (np.cumsum(counts) - counts)[k[cut]]
    out[at] = pa[rows[cut], first[cut]]
    out[at + 1] = pb[rows[cut], first[cut]]
    return _Batch(
        out, np.bincount(path, weights=counts, minlength=batch.sizes.size).astype(np.intp)
    )


_FRACTIONS = 0.5 ** np.arange(10)


def _pull(
    batch: _Batch,
    checker: PathChecker,
    passes: int,
    guard: ClassGuard | None = None,
) -> _Batch:
    """Slide vertices toward their neighbours' chords; odd and even vertices alternate, so each
    batch of moves is checked against neighbours that stay put.

    A vertex that slides all the way lies on its neighbours' chord, which is then free, and is
    dropped (the polyline's shape does not change), unless a neighbour moved or is dropped after
    it in the same pass: no two neighbours go in one pass, so every new segment was checked.
    A polyline that a pass leaves as it was stays so in the next: passes go on while any moves.
    """
    p = batch.points.copy()
    sizes = batch.sizes.copy()
    nf = _FRACTIONS.size
    for _ in range(passes):
        path, local, last = _Batch(p, sizes).local()
        moved = False
        on_chord: dict[int, NDArray[np.intp]] = {}
        touched = np.zeros(p.shape[0], dtype=bool)  # moved or dropped by the second batch
        for parity in (1, 2):
            k = np.nonzero((local >= parity) & (local < last) & ((local - parity) % 2 == 0))[0]
            if k.size == 0:
                continue
            a, v, b = p[k - 1], p[k], p[k + 1]
            ab = b - a
            denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
            t = np.clip(np.einsum("ij,ij->i", v - a, ab) / denom, 0.0, 1.0)
            target = a + t[:, None] * ab
            cand = v[:, None, :] + _FRACTIONS[None, :, None] * (target - v)[:, None, :]
            flat = cand.reshape(-1, 2)
            ok = checker.segments_free(
                np.vstack([np.repeat(a, nf, axis=0), flat]),
                np.vstack([flat, np.repeat(b, nf, axis=0)]),
            )
            ok = (ok[: flat.shape[0]] & ok[flat.shape[0] :]).reshape(k.size, nf)
            if guard is not None:  # the swept quadrilateral a, v, b, new must hold no hole
                quad = np.stack(
                    [
                        np.repeat(a, nf, axis=0),
                        np.repeat(v, nf, axis=0),
                        np.repeat(b, nf, axis=0),
                        flat,
                    ],
                    axis=1,
                )
                ok &= guard.loops_free(quad).reshape(k.size, nf)
            first = np.argmax(ok, axis=1)
            can = ok[np.arange(k.size), first]
            new = cand[np.arange(k.size), first]
            upd = can & (np.linalg.norm(new - v, axis=1) > 1e-7)
            if upd.any():
                p[k[upd]] = new[upd]
                moved = True
            on_chord[parity] = k[can & (first == 0)]
            if parity == 2:
                touched[k[upd]] = True
                touched[on_chord[2]] = True
        first_batch = on_chord.get(1, np.zeros(0, dtype=np.intp))
        calm = first_batch[~touched[first_batch - 1] & ~touched[first_batch + 1]]
        drop = np.concatenate([calm, on_chord.get(2, np.zeros(0, dtype=np.intp))])
        if drop.size:
            sizes = sizes - np.bincount(path[drop], minlength=sizes.size)
            p = np.delete(p, drop, axis=0)
            moved = True
        if not moved:
            break
    return _Batch(p, sizes)


def paper_waypoints(
    raw: NDArray[np.float64],
    checker: PathChecker,
    *,
    radius: float = PAPER_NEIGHBOUR_RADIUS,
) -> NDArray[np.float64]:
    """Return the paper-style path points: roadmap nodes linked within a neighbour radius.

    Long roadmap edges (start/goal links) are first split into pieces of at most ``radius``;
    then from each kept point the next is the farthest later point within ``radius`` that it
    sees. The goal is always last.
    """
    raw = densify(raw, radius)
    n = raw.shape[0]
    keep = [0]
    i = 0
    while i < n - 1:
        later = np.arange(i + 1, n)
        near = np.linalg.norm(raw[later] - raw[i], axis=1) <= radius
        near[0] = True  # the next roadmap point is always a neighbour
        cand = later[near]
        ok = checker.segments_free(np.repeat(raw[i : i + 1], cand.size, axis=0), raw[cand])
        i = int(cand[ok].max()) if ok.any() else i + 1
        keep.append(i)
    return raw[keep]
