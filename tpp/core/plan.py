"""What planning returns, in every planning space: the methods, the status, the result, and the
candidates an objective weighs.

A :class:`PlanResult` holds the planner's path as points of the problem (the tool point ``(x, y)``
in the plane, the tool tip ``(x, y, z)`` for the whole arm), its length, the method and its
parameters, the map it was found on, and, when asked for, the paths of other homotopy classes;
the whole arm's plan adds its joint waypoints and traverse height
(:class:`tpp.cspace.planner.ArmPlan`). A :class:`Candidate` is one motion that a choice weighed
(a homotopy class on an elbow branch, a traverse height of the quill): what it was estimated to
take and, when it was timed, what its certified motion takes.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tpp.core.alternatives import ClassPath
from tpp.core.homotopy import Holes, Signature
from tpp.core.space import FreeSpace
from tpp.errors import NoPathError

__all__ = ["Candidate", "Method", "PlanResult", "PlanStatus", "PrmFailedError", "Waypoints"]


class Method(enum.StrEnum):
    TPP = "tpp"
    TPP_STAR = "tpp-star"
    PRM = "prm"


class Waypoints(enum.StrEnum):
    """What ``PlanResult.points`` holds."""

    SHORTCUT = "shortcut"  # fewest free segments along the roadmap path, pulled taut
    PAPER = "paper"  # the paper's points: roadmap nodes joined within a neighbour radius
    RAW = "raw"  # the roadmap path itself


class PlanStatus(enum.StrEnum):
    OK = "ok"
    NO_PATH = "no_path"  # start and goal are not connected in the free space
    PRM_FAILED = "prm_failed"  # connected, but the samples did not connect them


class PrmFailedError(NoPathError):
    """PRM's samples did not connect start and goal (a path may exist)."""


@dataclass(frozen=True)
class PlanResult:
    """A planned path and what produced it.

    Attributes
    ----------
    points : (N, d) ndarray
        Waypoints of the problem's point (``d = 2``: the tool point; 3: the tool tip) [m], first
        = start, last = goal; the path between them is free (exact geometry).
    length : float
        The polyline's length through ``points`` [m].
    raw_points : (M, 2) ndarray
        The graph path before waypoint selection, in the planning space's coordinates.
    compute_time_s : float
        Planning wall time [s] (reported, never used for a decision).
    space : FreeSpace or None
        The map the path was found on (None when there is none).
    roadmap : (rows, cols) ndarray of bool or None
        The grid roadmap (TPP, TPP*); None for PRM.
    prm_nodes : (K, 2) ndarray or None
        PRM samples (start and goal last).
    prm_edges : (E, 2) ndarray of int or None
        PRM edges as node index pairs.
    alternatives : tuple of ClassPath
        With ``alternatives > 1`` or a class constraint: paths in pairwise distinct homotopy
        classes, ``points`` first; otherwise empty.
    prm : (int, float) or None
        PRM's samples and neighbour radius (in the space's unit).
    holes : Holes or None
        The holes the signatures refer to (set with ``alternatives``).
    constraints : dict
        The class options that were given (``alternatives``, ``class``, ``pass``).
    """

    status: PlanStatus
    method: Method
    alpha: float | None
    points: NDArray[np.float64]
    length: float
    compute_time_s: float
    seed: int | None = None
    waypoints: Waypoints = Waypoints.SHORTCUT
    raw_points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    space: FreeSpace | None = field(default=None, repr=False)
    roadmap: NDArray[np.bool_] | None = field(default=None, repr=False)
    prm_nodes: NDArray[np.float64] | None = field(default=None, repr=False)
    prm_edges: NDArray[np.intp] | None = field(default=None, repr=False)
    message: str = ""
    alternatives: tuple[ClassPath, ...] = field(default=(), repr=False)
    prm: tuple[int, float] | None = None
    holes: Holes | None = field(default=None, repr=False)
    constraints: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def signature(self) -> Signature | None:
        """The homotopy class of ``points`` (when alternatives were asked for)."""
        return self.alternatives[0].signature if self.alternatives else None

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.OK


@dataclass(frozen=True)
class Candidate:
    """One motion a choice weighed, and what came of it.

    Attributes
    ----------
    estimated_s : float
        The estimate the choice ranked by [s]: ``inf`` when there is no path or no route, ``nan``
        when it was not tried (its lower bound could not win).
    elbows : (int, int) or None
        The sign of theta2 at start and goal (None: no path to tell).
    length : float
        The path's length in its planning space's unit (the tool point's path [m] in the plane,
        the traverse's joint-space length [rad] for the whole arm); ``inf`` without a path,
        ``nan`` when not tried.
    tip_z_m : float
        The traverse height of the tool tip [m] (the whole arm; ``nan`` in the plane).
    path : ClassPath or None
        The path of a homotopy class (the plane's ``--objective time``).
    certified_s : float or None
        The certified motion's duration, when it was timed [s].
    blend : float or None
        A cycle leg's share of the rise and descent overlapped with the traverse, when timed.
    default : bool
        The candidate that ``--objective length`` gives.
    chosen : bool
    """

    estimated_s: float
    elbows: tuple[int, int] | None = None
    length: float = math.nan
    tip_z_m: float = math.nan
    path: ClassPath | None = field(default=None, repr=False)
    certified_s: float | None = None
    blend: float | None = None
    default: bool = False
    chosen: bool = False

    @property
    def tried(self) -> bool:
        """Whether it was planned at all (its estimate is known)."""
        return not math.isnan(self.estimated_s)

    @property
    def planned(self) -> bool:
        """Whether a path (and an estimate for it) was found."""
        return math.isfinite(self.estimated_s)
