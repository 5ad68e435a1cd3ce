"""What an optimisation returns, for every problem: the certified motion and how it was made.

An :class:`Outcome` holds the certified motion (a :class:`~optimization.core.motion.Motion` of two
or three joints), the limits it obeys, its certificate, how it was made (:class:`Status`,
:class:`Route`, the solver's runs), the stage times and the notes on the routes that were not
taken; its ``trajectory`` is the motion sampled for the result file. The result file's blocks are
written from it by :mod:`optimization.result`.
"""

from __future__ import annotations

import contextlib
import enum
import functools
import math
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.certificate import Certificate
from optimization.core.corridor import Corridor
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.core.samples import SampledTrajectory, sample_trajectory
from optimization.errors import CertificationError
from scara import Scara

__all__ = ["Clock", "Detour", "Outcome", "Route", "SolverInfo", "StageTimes", "Status"]

Efforts = Callable[[ArrayLike, ArrayLike, ArrayLike], NDArray[np.float64]]


class Status(enum.StrEnum):
    """How the returned motion was made."""

    OPTIMIZED = "optimized"  # Drake's KTO (or a cycle's arch over a KTO traverse), certified
    FALLBACK_TOPPRA = "fallback_toppra"  # a toppra-timed route without KTO, certified
    FAILED = "failed"  # nothing could be certified (only when asked not to raise)


class Route(enum.StrEnum):
    """Which motion was returned (the result file's ``optimization.route``)."""

    KTO = "kto"  # KTO inside the corridor (the plane's disks; the arm's box chain)
    KTO_SAMPLED = "kto_sampled"  # the arm: KTO seeded by the blended polyline, boxes at samples
    BLENDED = "blended"  # the arm: the blended polyline itself, rescaled to its binding limit
    ARCH = "arch"  # a pick-and-place leg: Z moves overlapping a traverse (optimization.cycle)
    CORRIDOR_TOPPRA = "corridor_toppra"  # the plane: the smoothed toppra route in the corridor
    POLYLINE_TOPPRA = "polyline_toppra"  # the planner's polyline, rest to rest at each vertex


@dataclass(frozen=True)
class SolverInfo:
    """The trajectory optimiser's runs.

    Attributes
    ----------
    name : str
        ``"SNOPT"``.
    status : str
        The last solve's result (``SolutionResult`` and SNOPT info code).
    solve_time_s : float
        Total solve wall time over all attempts [s] (reported, never used for a decision).
    attempts : int
    num_control_points : int
        Of the last attempt.
    order : int
        B-spline order.
    extra : mapping
        What the last attempt's corridor held (the arm: ``boxes`` or ``samples``).
    """

    name: str
    status: str
    solve_time_s: float
    attempts: int
    num_control_points: int
    order: int
    extra: Mapping[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class StageTimes:
    """Wall time per stage [s] (reported, never used for a decision)."""

    corridor: float = 0.0
    parameterize: float = 0.0
    optimize: float = 0.0
    certify: float = 0.0
    total: float = 0.0


class Clock:
    """Accumulates wall time per stage."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = {}
        self.start = time.perf_counter()

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.spent[name] = self.spent.get(name, 0.0) + time.perf_counter() - t0

    def times(self) -> StageTimes:
        return StageTimes(
            corridor=self.spent.get("corridor", 0.0),
            parameterize=self.spent.get("parameterize", 0.0),
            optimize=self.spent.get("optimize", 0.0),
            certify=self.spent.get("certify", 0.0),
            total=time.perf_counter() - self.start,
        )


@dataclass(frozen=True)
class Detour:
    """A path re-planned around a neck too thin for a smooth route.

    Attributes
    ----------
    extra_margin_m : float
        Room added to the safety margin for the re-planning [m].
    points : (N, 2) ndarray
        The re-planned path [m]; the trajectory follows its corridor (and its homotopy class).
    """

    extra_margin_m: float
    points: NDArray[np.float64]


@dataclass(frozen=True)
class Outcome:
    """A certified motion and how it was made (module docstring).

    Attributes
    ----------
    status : Status
    route : Route or None
        None when FAILED.
    motion : Motion or None
        The continuous trajectory that was certified (None when FAILED).
    limits : JointLimits
        The limits the motion obeys.
    certificate : Certificate or None
        Its certificate (for FAILED, the last failing one).
    robot : Scara
    solver : SolverInfo or None
        None if the optimiser never ran.
    times : StageTimes
    notes : tuple of str
        Why the earlier routes were not used (empty for a first-try OPTIMIZED).
    reference_duration_s : float
        toppra's time-optimal duration (no jerk limit) of the path the guess was timed on [s]
        (``nan`` when not computed).
    corridor : Corridor or None
        The corridor the motion was kept in, when one was built.
    detour : Detour or None
        Set when the motion follows a path re-planned with more room (the plane).
    dt_s : float
        The sampling step of :attr:`trajectory` [s].
    sample_efforts : callable or None
        ``(q, qd, qdd) -> effort`` of :attr:`trajectory` (the plane: Drake's plant); None: the
        analytic model of :func:`optimization.core.limits.efforts`.
    """

    status: Status
    route: Route | None
    motion: Motion | None
    limits: JointLimits
    certificate: Certificate | None
    robot: Scara
    solver: SolverInfo | None = None
    times: StageTimes = field(default_factory=StageTimes)
    notes: tuple[str, ...] = ()
    reference_duration_s: float = math.nan
    corridor: Corridor | None = field(default=None, repr=False)
    detour: Detour | None = None
    dt_s: float = 0.01
    sample_efforts: Efforts | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """True when a certified motion is returned."""
        return self.status is not Status.FAILED

    @property
    def certified_motion(self) -> Motion:
        """The certified motion.

        Raises
        ------
        CertificationError
            When there is none (FAILED).
        """
        if self.motion is None:
            raise CertificationError(f"no certified motion: {self.detail}")
        return self.motion

    @property
    def route_name(self) -> str:
        """The route's value, empty when FAILED."""
        return "" if self.route is None else self.route.value

    @property
    def duration_s(self) -> float:
        """Duration of the returned motion (``nan`` when FAILED) [s]."""
        return self.motion.duration_s if self.motion is not None else math.nan

    @property
    def duration_ratio(self) -> float:
        """Duration over the toppra-optimal reference duration."""
        return self.duration_s / self.reference_duration_s

    @property
    def detail(self) -> str:
        """The notes in one line."""
        return "; ".join(self.notes)

    def sampled(self, dt_s: float) -> SampledTrajectory:
        """The motion sampled every ``dt_s`` (the result file's ``trajectory`` samples).

        Raises
        ------
        CertificationError
            When there is no motion (FAILED).
        """
        return sample_trajectory(
            self.certified_motion,
            self.robot,
            self.limits,
            dt_s=dt_s,
            efforts_fn=self.sample_efforts,
        )

    @functools.cached_property
    def trajectory(self) -> SampledTrajectory | None:
        """The motion sampled every :attr:`dt_s` (None when FAILED)."""
        return None if self.motion is None else self.sampled(self.dt_s)
