"""What a corridor is, in every planning space: a chain of convex regions proven free, in path
order.

Any motion that stays inside the chain is free and in the planner's homotopy class. The plane's
corridor is a chain of disks of the tool point (:class:`optimization.plane.corridor.DiskCorridor`);
the whole arm's a chain of boxes in joint space (:class:`optimization.arm.boxes.BoxCorridor`).
Both are :class:`Corridor` s: the refiners keep their motions inside them, and the outcome of an
optimisation carries the corridor it used.
"""

from __future__ import annotations

import enum
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Corridor", "CorridorStatus"]


class CorridorStatus(enum.Enum):
    """Whether a corridor could be built."""

    OK = "ok"
    TOO_THIN = "too_thin"


class Corridor(Protocol):
    """A chain of convex regions proven free, in path order."""

    @property
    def status(self) -> CorridorStatus: ...

    @property
    def detail(self) -> str:
        """Where and why the corridor is too thin; empty when OK."""
        ...

    @property
    def ok(self) -> bool:
        """True when the chain is usable."""
        ...

    @property
    def num_regions(self) -> int:
        """The number of regions in the chain."""
        ...

    def contains(self, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether each point lies in the chain (a region grown by ``tol``)."""
        ...
