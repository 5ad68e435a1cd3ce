"""Bridge cells of the configuration-space grid (:mod:`tpp.cspace.planner`): necks narrower than a
cell.

A cell of the grid over ``(theta1, theta2)`` is free when the arm at its centre is free; a neck of
the arm's free space narrower than a cell can hold no free centre although the true geometry leaves
it open. The plane's :mod:`tpp.plane.bridges` finds such cells from the two shapes that make a neck;
in configuration space the obstacles' images have no closed form, so the cells are found from the
grid's rooms (:meth:`tpp.cspace.checker.ArmChecker.room_rad`, 1-Lipschitz in joint space) and probed
exactly:

- **candidates**: cells whose centre is not free and whose room there is at least minus the
  half-diagonal (else no point of the cell is free), and that lie between free cells that are
  apart: either their eight neighbours hold free cells in two or more runs that do not touch
  (neighbours next to each other, corners included, make one run), or they belong to a chain of
  at most ``_CHAIN`` *ridge* cells (the room falls from the cell to both neighbours across some
  direction, and its peak there, estimated as a tent, is at least -0.1 cells) that touches free
  cells in two or more pieces (the free cells next to the chains, 8-connected);
- **search**: each candidate is probed at the centres of 4 x 4 squares; in a cell with no free
  probe, the two best squares that may still hold a free point (Lipschitz bound) are split 4 x 4
  once more (2-degree cells: probes 0.5, then 0.125 degrees apart). The node is the probe of most
  room; the cell is found when it is free (every body, the tip over the map, the joint box, with
  the planner's buffer, as for any cell);
- **kept**: groups of found cells (8-connected) that touch free cells in two or more pieces: a
  neck, not the rim of a free region.

The kept cells become free, their node is the found point and their room to spare the room there
(capped as any cell's); no other cell changes. The graph treats their links as it treats any
moved node's (:func:`tpp.core.roadmap.grid_edges`): proven by the rooms at the true node positions,
or checked exactly, or dropped. Deterministic: fixed patterns, no randomness. Not found: necks more
than ``_CHAIN`` cells long, and necks whose free part in a cell is missed by both probe levels.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from tpp.core.bridges import EIGHT, in_necks, probe_cells
from tpp.cspace.checker import ArmChecker

__all__ = ["ArmBridges", "arm_bridges", "neck_candidates"]

#: Refinements of the probe search (:func:`tpp.core.bridges.probe_cells`; 2-degree cells:
#: probes 0.5, then 0.125 degrees apart).
_LEVELS = 1
#: The eight neighbours in cyclic order around a cell (row, column offsets).
_RING = np.array([(-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1)])
_CORNER = np.all(_RING != 0, axis=1)
_NEXT = (np.arange(8) + 1) % 8
_PREV = (np.arange(8) - 1) % 8
#: Ridge cells count when the room's estimated peak across them is at least minus this many cells,
#: and chains of them up to this many cells long are searched.
_TENT_TOL = 0.1
_CHAIN = 6


@dataclass(frozen=True)
class ArmBridges:
    """The bridge cells of one map.

    Attributes
    ----------
    cells : (k, 2) ndarray of int
        ``[row, col]`` of each bridge cell.
    nodes : (k, 2) ndarray of float
        Its node, a free point inside it ``(theta1, theta2)`` [rad].
    room_rad : (k,) ndarray of float
        The room in joint space at the node, ``>= 0`` [rad].
    candidates : int
        How many cells were searched.
    """

    cells: NDArray[np.intp]
    nodes: NDArray[np.float64]
    room_rad: NDArray[np.float64]
    candidates: int


def neck_candidates(
    free: NDArray[np.bool_], room: NDArray[np.float64], res: float
) -> NDArray[np.intp]:
    """The cells to search, ``(n, 2)`` ``[row, col]`` (module docstring).

    Parameters
    ----------
    free : (rows, cols) ndarray of bool
        The cells whose centre is free.
    room : (rows, cols) ndarray of float
        The room in joint space at each centre [rad] (negative where not free).
    res : float
        The cell [rad].
    """
    cells = np.argwhere(~free & (room >= -res / math.sqrt(2.0)))
    if cells.size == 0:
        return cells
    ring = _ring_indices(cells, free.shape)
    near = np.pad(free, 1, constant_values=False).ravel().take(ring)
    # A corner between two free edge neighbours joins them (8-connectivity).
    near |= _CORNER & near[:, _PREV] & near[:, _NEXT]
    runs = np.count_nonzero(~near & near[:, _NEXT], axis=1)
    # Ridge cells: the room peaks there across some direction (it falls to both neighbours).
    # With slopes equal on both sides (a tent) the peak between the neighbours is the centre's
    # room plus half their difference.
    around = np.pad(room, 1, constant_values=-np.inf).ravel().take(ring)
    here = room[cells[:, 0], cells[:, 1]][:, None]
    a, b = around[:, :4], around[:, 4:]  # opposite neighbours: _RING[k] = -_RING[k + 4]
    top = (here >= a) & (here >= b) & ((here > a) | (here > b))
    gap = np.abs(np.subtract(a, b, out=np.zeros_like(a), where=np.isfinite(a) & np.isfinite(b)))
    ridge = np.any(top & (here + gap / 2.0 >= -_TENT_TOL * res), axis=1)
    chains = np.zeros(cells.shape[0], dtype=bool)
    if ridge.any():
        # Short chains of ridge cells between free cells that are apart.
        mask = np.zeros(free.shape, dtype=bool)
        mask[cells[ridge, 0], cells[ridge, 1]] = True
        groups, _ = ndimage.label(mask, structure=EIGHT)
        short = np.bincount(groups.ravel()) <= _CHAIN
        short[0] = False
        mask &= short[groups]
        if mask.any():
            chains = in_necks(mask, free)[cells[:, 0], cells[:, 1]]
    return np.asarray(cells[(runs >= 2) | chains])


def _ring_indices(cells: NDArray[np.intp], shape: tuple[int, ...]) -> NDArray[np.intp]:
    """Flat indices ``(n, 8)`` of the eight neighbours of ``cells`` in the grid padded by one."""
    cols = shape[1] + 2
    flat = (cells[:, 0] + 1) * cols + cells[:, 1] + 1
    return np.asarray(flat[:, None] + (_RING[:, 0] * cols + _RING[:, 1])[None, :])


def _room(points: NDArray[np.float64], checker: ArmChecker) -> NDArray[np.float64]:
    """The room in joint space at configurations ``(..., 2)`` [rad] (``>= 0``: free)."""
    flat = points.reshape(-1, 2)
    return checker.room_rad(checker.rooms(flat)).reshape(points.shape[:-1])


def arm_bridges(
    free: NDArray[np.bool_],
    room: NDArray[np.float64],
    centers: NDArray[np.float64],
    checker: ArmChecker,
    res: float,
) -> ArmBridges:
    """Find the bridge cells of a configuration-space map (module docstring).

    Parameters
    ----------
    free : (rows, cols) ndarray of bool
        The cells whose centre is free.
    room : (rows, cols) ndarray of float
        The room in joint space at each centre [rad], uncapped.
    centers : (rows, cols, 2) ndarray of float
        Cell centres ``(theta1, theta2)`` [rad].
    checker : ArmChecker
        The map's exact tests (its layer's ``d3``).
    res : float
        The cell [rad].
    """
    none = ArmBridges(np.zeros((0, 2), np.intp), np.zeros((0, 2)), np.zeros(0), 0)
    cells = neck_candidates(free, room, res)
    if cells.size == 0:
        return none
    nodes, best = probe_cells(
        centers[cells[:, 0], cells[:, 1]], res, lambda p: _room(p, checker), levels=_LEVELS
    )
    hit = best >= 0.0
    cells, nodes, best = cells[hit], nodes[hit], best[hit]
    if cells.size == 0:
        return dataclasses.replace(none, candidates=hit.size)
    found = np.zeros(free.shape, dtype=bool)
    found[cells[:, 0], cells[:, 1]] = True
    keep = in_necks(found, free)[cells[:, 0], cells[:, 1]]
    return ArmBridges(
        cells=np.asarray(cells[keep]),
        nodes=np.asarray(nodes[keep]),
        room_rad=np.asarray(best[keep]),
        candidates=hit.size,
    )
