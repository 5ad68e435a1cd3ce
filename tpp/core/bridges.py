"""What bridge cells need in every planning space: the probe search and the neck test.

A neck of the free space narrower than a cell can hold no free cell centre although the true
geometry leaves it open. Each space finds the cells that may lie across such a neck its own way
(:mod:`tpp.plane.bridges` from the two shapes that make it, :mod:`tpp.cspace.bridges` from the
grid's rooms); both then look for a free point in those cells with :func:`probe_cells` and keep
the groups of found cells that join free cells apart around them (:func:`in_necks`). The room
function a space hands to the search is 1-Lipschitz in the space's coordinates (metres in the
plane, radians in configuration space) and ``>= 0`` exactly where a point is free.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

__all__ = ["EIGHT", "KEEP", "NEIGHBOURHOOD", "PROBES", "SPLIT", "in_necks", "probe_cells"]

#: Probes per cell side at the first level of the search.
PROBES = 4
#: The refinement of a cell with no free probe: its ``KEEP`` most promising squares, each split
#: into ``SPLIT x SPLIT``, per level (1 cm cells: 2.5 mm probe spacing, then 0.6 and 0.16 mm).
KEEP = 2
SPLIT = 4
#: 8-connectivity, for :func:`scipy.ndimage.label`.
EIGHT = np.ones((3, 3), dtype=bool)
#: A cell's 3 x 3 neighbourhood as ``[row, col]`` offsets, itself included.
NEIGHBOURHOOD = np.array([[dr, dc] for dr in (-1, 0, 1) for dc in (-1, 0, 1)])

Room = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def in_necks(found: NDArray[np.bool_], free: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The groups of ``found`` cells (8-connected) that join separate runs of ``free`` cells.

    A group in a neck touches the free cells in two or more places that are apart around it (two
    8-connected pieces of the free cells next to found cells); a group along the rim of a free
    region touches one strip of them and is dropped.
    """
    groups, count = ndimage.label(found, structure=EIGHT)
    if count == 0:
        return found
    cells = np.argwhere(found)
    # The 3 x 3 neighbourhoods of the found cells, on a grid padded by one cell.
    around = (cells[:, None, :] + 1 + NEIGHBOURHOOD[None, :, :]).reshape(-1, 2)
    touching = np.zeros((found.shape[0] + 2, found.shape[1] + 2), dtype=bool)
    touching[around[:, 0], around[:, 1]] = True
    touching[1:-1, 1:-1] &= free
    touching[[0, -1], :] = False
    touching[:, [0, -1]] = False
    strips, n_strips = ndimage.label(touching, structure=EIGHT)
    strip = strips[around[:, 0], around[:, 1]].reshape(cells.shape[0], -1)
    group = np.repeat(groups[cells[:, 0], cells[:, 1]], strip.shape[1]).reshape(strip.shape)
    pairs = np.unique((group * (n_strips + 1) + strip)[strip > 0])
    neck = np.bincount(pairs // (n_strips + 1), minlength=count + 1) >= 2
    neck[0] = False
    return np.asarray(neck[groups])


def probe_cells(
    centres: NDArray[np.float64], cell: float, room: Room, *, levels: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Look for a free point in each cell of side ``cell`` about ``centres`` ``(n, 2)``.

    The cell is split into ``PROBES x PROBES`` squares probed at their centres. ``room`` is
    1-Lipschitz, so a square whose centre has room ``s`` and half-diagonal ``h`` can hold a free
    point only if ``s >= -h``. While a cell has no free probe but a square that may hold one, its
    ``KEEP`` most promising squares are split into ``SPLIT x SPLIT`` and probed, for up to
    ``levels`` levels.

    Parameters
    ----------
    centres : (n, 2) ndarray of float
        The cells' centres, in the space's coordinates.
    cell : float
        The cells' side, in the same unit.
    room : callable
        ``(..., 2)`` points to their room ``(...)``, ``>= 0`` where free.
    levels : int, keyword-only
        Refinements after the first level.

    Returns
    -------
    nodes : (n, 2) ndarray of float
        Per cell its free probe of most room at the first level that has one; for a cell with
        none, its best probe.
    best : (n,) ndarray of float
        The room there (``>= 0``: the cell holds a free point).
    """
    n = centres.shape[0]
    offsets = ((np.arange(PROBES) + 0.5) / PROBES - 0.5) * cell
    ox, oy = np.meshgrid(offsets, offsets)
    probes = centres[:, None, :] + np.stack([ox.ravel(), oy.ravel()], axis=1)[None, :, :]
    step = float(offsets[1] - offsets[0])
    score = room(probes)
    nodes = centres.copy()
    best = np.full(n, -np.inf)
    active = np.arange(n)
    split = (np.arange(SPLIT) + 0.5) / SPLIT - 0.5
    sx, sy = np.meshgrid(split, split)
    children = np.stack([sx.ravel(), sy.ravel()], axis=1)  # in units of the parent's side
    for level in range(levels + 1):
        top_probe = np.argmax(score, axis=1)
        top = score[np.arange(active.size), top_probe]
        better = top > best[active]
        nodes[active[better]] = probes[better, top_probe[better]]
        best[active[better]] = top[better]
        done = top >= 0.0
        half_diagonal = step / np.sqrt(2.0)
        alive = ~done & (top >= -half_diagonal)
        if level == levels or not alive.any():
            break
        keep = np.argsort(-score[alive], axis=1)[:, :KEEP]
        kept = np.take_along_axis(probes[alive], keep[:, :, None], axis=1)
        kept_score = np.take_along_axis(score[alive], keep, axis=1)
        probes = (kept[:, :, None, :] + step * children[None, None, :, :]).reshape(
            kept.shape[0], -1, 2
        )
        active = active[alive]
        step /= SPLIT
        score = room(probes)
        # The children of a square that cannot hold a free point are never chosen.
        hopeless = np.repeat(kept_score < -half_diagonal, children.shape[0], axis=1)
        score = np.where(hopeless, -np.inf, score)
    return nodes, best
