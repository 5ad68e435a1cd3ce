"""What :func:`optimization.plane.pipeline.optimize` returns, and its blocks of the result file.

:class:`Optimized` carries the certified trajectory, how it was made (:class:`OptimizeStatus`,
:class:`Route`), the corridor, the solver's runs, the certificate and the stage times; its
``*_json`` methods give the ``trajectory``, ``limits``, ``optimization`` and ``timing`` blocks
that :func:`optimization.result.plane.result_document` assembles (format: ``docs/formats.md``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.motion import Motion
from optimization.core.samples import SampledTrajectory, trajectory_metrics
from optimization.errors import CertificationError
from optimization.plane.certify import Certificate
from optimization.plane.corridor import Corridor
from scara import Scara

__all__ = ["Detour", "OptimizeStatus", "Optimized", "Route", "SolverInfo", "StageTimes"]


class OptimizeStatus(enum.StrEnum):
    """How the returned trajectory was made."""

    OPTIMIZED = "optimized"  # Drake refinement inside the corridor, certified
    FALLBACK_TOPPRA = "fallback_toppra"  # smoothed toppra + slow-down, certified
    FAILED = "failed"  # nothing could be certified (only with raise_on_failure=False)


class Route(enum.StrEnum):
    """Which motion the pipeline returned (the result file's ``optimization.route``)."""

    KTO = "kto"  # Drake KTO inside the corridor
    CORRIDOR_TOPPRA = "corridor_toppra"  # the smoothed toppra guess through the corridor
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
        Total solve wall time over all attempts [s].
    attempts : int
    num_control_points : int
        Of the last attempt.
    order : int
        B-spline order.
    """

    name: str
    status: str
    solve_time_s: float
    attempts: int
    num_control_points: int
    order: int


@dataclass(frozen=True)
class StageTimes:
    """Wall time per stage [s] (reported, never used for a decision)."""

    corridor: float = 0.0
    parameterize: float = 0.0
    optimize: float = 0.0
    certify: float = 0.0
    total: float = 0.0

    def to_json(self) -> dict[str, float]:
        return {
            "corridor": self.corridor,
            "parameterize": self.parameterize,
            "optimize": self.optimize,
            "certify": self.certify,
            "total": self.total,
        }


@dataclass(frozen=True)
class Detour:
    """A path re-planned around a neck too thin for a smooth route.

    Attributes
    ----------
    extra_margin_m : float
        Room added to the safety margin for the re-planning [m].
    points : (N, 2) ndarray
        The re-planned path (TPP, default parameters) [m]; the trajectory follows its corridor.
    """

    extra_margin_m: float
    points: NDArray[np.float64]


@dataclass(frozen=True)
class Optimized:
    """The outcome of :func:`optimize`.

    Attributes
    ----------
    status : OptimizeStatus
    trajectory : SampledTrajectory or None
        Sampled at ``dt_s`` (None when FAILED).
    motion : Motion or None
        The continuous trajectory that was certified.
    certificate : Certificate or None
        The certificate of ``motion`` at ``certify_dt_s`` (for FAILED, the last failing one).
    corridor : Corridor
    solver : SolverInfo or None
        None if the optimiser never ran.
    times : StageTimes
    reference_duration_s : float
        toppra's time-optimal duration (no jerk limit) of the geometric path the guess was timed
        on (the corridor route, or the polyline with stops when only that was available) [s].
    route : Route or None
        None when FAILED.
    detail : str
        Why the earlier routes were not used (empty for a first-try OPTIMIZED).
    robot : Scara
        The limits the trajectory obeys.
    detour : Detour or None
        Set when the trajectory follows a path re-planned with more room (see :func:`optimize`);
        ``corridor`` is then that path's.
    """

    status: OptimizeStatus
    trajectory: SampledTrajectory | None
    motion: Motion | None
    certificate: Certificate | None
    corridor: Corridor
    solver: SolverInfo | None
    times: StageTimes
    reference_duration_s: float
    route: Route | None
    detail: str
    robot: Scara
    detour: Detour | None = None

    @property
    def ok(self) -> bool:
        """True when a certified trajectory is returned."""
        return self.status is not OptimizeStatus.FAILED

    @property
    def duration_s(self) -> float:
        """Duration of the returned trajectory (``nan`` when FAILED) [s]."""
        return self.motion.duration_s if self.motion is not None else math.nan

    @property
    def duration_ratio(self) -> float:
        """Duration over the toppra-optimal reference duration."""
        return self.duration_s / self.reference_duration_s

    def trajectory_json(self) -> dict[str, Any]:
        """Return the result file's ``trajectory`` block, with its own ``metrics`` block.

        The metrics are :func:`optimization.core.samples.trajectory_metrics` of the samples, with
        ``compute_time_s`` the optimisation stage's wall time.

        Raises
        ------
        CertificationError
            If there is no certified trajectory (status FAILED).
        """
        if self.trajectory is None:
            raise CertificationError(f"no certified trajectory: {self.detail}")
        out = self.trajectory.to_json()
        out["metrics"] = trajectory_metrics(self.trajectory, compute_time_s=self.times.total)
        return out

    def limits_json(self) -> dict[str, list[float]]:
        """Return the result file's ``limits`` block: the limits the trajectory obeys (SI)."""
        return self.robot.limits_dict()

    def summary_json(self) -> dict[str, Any]:
        """Return how the trajectory was made, deterministic (no wall times), JSON-safe.

        Keys: ``status``, ``route``, ``duration``, ``reference_duration`` (toppra's optimum),
        ``duration_ratio``, ``solver`` (name, status, attempts, control points, order, or None),
        ``corridor`` (status, disks, smallest radius), ``certificate`` (ok, dt, slacks), ``detail``,
        ``detour`` (extra margin and points of a re-planned path, or None). Non-finite numbers
        become None.
        """

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        cert = self.certificate
        solver = self.solver
        return {
            "status": self.status.value,
            "route": "" if self.route is None else self.route.value,
            "duration": num(self.duration_s),
            "reference_duration": num(self.reference_duration_s),
            "duration_ratio": num(self.duration_ratio),
            "solver": None
            if solver is None
            else {
                "name": solver.name,
                "status": solver.status,
                "attempts": solver.attempts,
                "control_points": solver.num_control_points,
                "order": solver.order,
            },
            "corridor": {
                "status": self.corridor.status.value,
                "disks": self.corridor.num_disks,
                "min_radius": num(self.corridor.min_radius_m),
            },
            "certificate": None
            if cert is None
            else {
                "ok": cert.ok,
                "dt": cert.dt_s,
                "samples": cert.num_samples,
                "margins": {k: num(v) for k, v in cert.margins().items()},
                "failures": list(cert.failures),
            },
            "detail": self.detail,
            "detour": None
            if self.detour is None
            else {
                "extra_margin": self.detour.extra_margin_m,
                "points": self.detour.points.tolist(),
            },
        }

    def timing_json(self) -> dict[str, float]:
        """Return the ``timing`` entries of this stage [s]: ``optimize`` (corridor, KTO and
        certification) and ``parameterize`` (toppra, smoothing and rescaling)."""
        t = self.times
        return {"optimize": t.corridor + t.optimize + t.certify, "parameterize": t.parameterize}
