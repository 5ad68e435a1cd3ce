"""Time parameterisation with toppra, and uniform time scaling to the binding limit.

:func:`time_optimal` runs toppra (TOPP-RA, reachability analysis) on a joint path under the
robot's joint velocity, acceleration and torque limits, the torque from Drake's inverse dynamics
(:class:`scara.drake_model.DrakeInverseDynamics`), with ``DiscretizationType.Interpolation`` for
the second-order constraints (the collocation scheme let torque overshoot ~3x between grid points)
and the ``seidel`` solver. Its duration is the reference time-optimal duration of that path
(no jerk limit). A toppra failure (e.g. "the 0-th controllable set is empty") is a status.

toppra bounds no jerk: its profile has piecewise-constant path acceleration. The jerk-bounded
trajectory is obtained as follows (the prototype's recipe, kept because it always gives a
feasible, smooth starting point):

1. smooth toppra's path-velocity profile with two moving averages in a row (0.1 s, then 0.2 s;
   one window left the jerk ~25x over) - exact, see :class:`optimization.motion.TimeLaw`;
2. use that as the initial guess of the Drake refinement (:mod:`optimization.refine`), which
   bounds velocity, acceleration and jerk on the whole spline and torque at sampled times;
3. check densely and rescale time uniformly to the binding limit (:func:`rescale_to_limits`).

Step 3 is exact for this arm because its planar joints feel no gravity: running a motion ``k``
times slower divides ``qd`` by ``k``, ``qdd`` and ``tau = M(q) qdd + C(q, qd) qd`` by ``k^2``
and ``qddd`` by ``k^3``, and leaves the path (hence the clearance) unchanged. Measured on 100
generator scenarios planned by TPP: the smoothed, rescaled toppra motion alone is 1.3-1.6x the
time optimum, after the refinement and rescale the median is 1.09 (the jerk limit's own price
on a rest-to-rest move is about ``a_max / j_max`` = 0.2 s per acceleration phase).
"""

from __future__ import annotations

import enum
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.motion import JointPath, Motion, ScaledMotion, SplineMotion, TimeLaw
from scara import Scara, inverse_dynamics

__all__ = [
    "LimitRatios",
    "TimeOptimal",
    "TimingStatus",
    "limit_ratios",
    "path_of_motion",
    "rescale_to_limits",
    "smoothed_law",
    "time_optimal",
]

Array = NDArray[np.float64]
InverseDynamics = Callable[[ArrayLike, ArrayLike, ArrayLike], Array]

_log = logging.getLogger(__name__)


class TimingStatus(enum.Enum):
    """Outcome of :func:`time_optimal`."""

    OK = "ok"
    FAILED = "failed"


@dataclass(frozen=True)
class TimeOptimal:
    """toppra's time-optimal profile of a path.

    Attributes
    ----------
    status : TimingStatus
    duration_s : float
        Time-optimal duration (``nan`` on failure) [s].
    gridpoints : (N,) ndarray
        Path positions of toppra's grid [m].
    sd : (N,) ndarray
        Path velocity at the grid points [m/s], 0 at both ends.
    t_s : (N,) ndarray
        Time at each grid point (constant path acceleration in between) [s].
    message : str
        Why it failed; empty when OK.
    """

    status: TimingStatus
    duration_s: float
    gridpoints: Array
    sd: Array
    t_s: Array
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status is TimingStatus.OK


def _torque_constraint(
    idyn: InverseDynamics, tau_lim: Array, discretization: Any
) -> Any:  # toppra.constraint.JointTorqueConstraint
    """toppra's joint torque constraint with the inverse dynamics called once per array."""
    from toppra.constraint import DiscretizationType, JointTorqueConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    class _VectorisedTorque(JointTorqueConstraint):
        def compute_constraint_params(self, path: Any, gridpoints: Any) -> Any:
            p = path(gridpoints, 0)
            ps = path(gridpoints, 1)
            pss = path(gridpoints, 2)
            zero = np.zeros_like(p)
            dof = path.dof
            c = idyn(p, zero, zero)
            a = idyn(p, zero, ps) - c
            b = idyn(p, ps, pss) - c
            f = np.vstack([np.eye(dof), -np.eye(dof)])
            g = np.concatenate([self.tau_lim[:, 1], -self.tau_lim[:, 0]])
            if self.discretization_type == DiscretizationType.Interpolation:
                return canlinear_colloc_to_interpolate(
                    a, b, c, f, g, None, None, gridpoints, identical=True
                )
            return a, b, c, f, g, None, None

    return _VectorisedTorque(idyn, tau_lim, np.zeros(tau_lim.shape[0]), discretization)


def time_optimal(
    path: JointPath,
    robot: Scara,
    *,
    inverse_dynamics_fn: InverseDynamics,
    num_grid: int = 300,
    limits: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None,
) -> TimeOptimal:
    """Return toppra's time-optimal rest-to-rest profile of ``path``.

    Parameters
    ----------
    path : JointPath
        ``q(u)`` with derivatives of order 0-2 [rad, rad/m, rad/m^2].
    robot : Scara
        Velocity, acceleration and torque limits (symmetric).
    inverse_dynamics_fn : callable, keyword-only
        ``(q, qd, qdd) -> tau`` on ``(N, 2)`` arrays, e.g. ``DrakeInverseDynamics``.
    num_grid : int, keyword-only
        Number of uniformly spaced grid points.
    limits : (velocity, acceleration, effort), keyword-only
        Per-joint symmetric bounds, one entry per joint of ``path``; default the robot's (two
        joints). The three-joint arm passes joint 3's too.

    Returns
    -------
    TimeOptimal
        ``status = FAILED`` (with toppra's reason) instead of raising when toppra finds no
        parameterisation.
    """
    import toppra
    import toppra.algorithm
    import toppra.constraint
    from toppra.constraint import DiscretizationType

    logging.getLogger("toppra").setLevel(logging.ERROR)
    lo, hi = (float(x) for x in path.path_interval)
    grid = np.linspace(lo, hi, max(int(num_grid), 3))
    nan = np.full(grid.shape, np.nan)

    def failed(message: str) -> TimeOptimal:
        return TimeOptimal(TimingStatus.FAILED, math.nan, grid, nan, nan, message)

    if limits is None:
        limits = (robot.velocity, robot.acceleration, robot.torque)
    vlim, alim, tlim = (np.asarray(x, dtype=float) for x in limits)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-vlim, vlim], axis=1)),
        toppra.constraint.JointAccelerationConstraint(
            np.stack([-alim, alim], axis=1),
            discretization_scheme=DiscretizationType.Interpolation,
        ),
        _torque_constraint(
            inverse_dynamics_fn, np.stack([-tlim, tlim], axis=1), DiscretizationType.Interpolation
        ),
    ]
    try:
        instance = toppra.algorithm.TOPPRA(
            constraints, path, gridpoints=grid, solver_wrapper="seidel"
        )
        _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    except (ValueError, ArithmeticError, toppra.exceptions.ToppraError) as exc:
        return failed(f"toppra raised {type(exc).__name__}: {exc}")
    code = instance.problem_data.return_code
    if sd is None or code != toppra.algorithm.ParameterizationReturnCode.Ok:
        return failed(f"toppra failed ({code}): the controllable set is empty or ill-conditioned")
    sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
    sd[0] = sd[-1] = 0.0
    mean = 0.5 * (sd[1:] + sd[:-1])
    if not np.all(mean > 0) or not np.all(np.isfinite(sd)):
        return failed("toppra returned a profile that stops inside the path")
    dt = np.diff(grid) / mean
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return TimeOptimal(TimingStatus.OK, float(t[-1]), grid, sd, t)


def path_of_motion(motion: Motion, *, samples: int = 2001, knot_spacing: float = 0.01) -> Any:
    """Return the geometric path of a timed motion, parameterised by joint-space arc length.

    A least-squares quintic :class:`~optimization.motion.SplinePath` through ``samples`` points
    of the motion (knots every ``knot_spacing`` rad of arc length), so that toppra can time the
    *same* path again without its jerk limit (the motion's own parameter, time, has zero
    velocity at both ends, which toppra's grid handles badly).
    """
    from optimization.motion import SplinePath

    t = np.linspace(0.0, motion.duration_s, int(samples))
    q = motion.evaluate(t)[0]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(arc) > 1e-12])
    n = max(math.ceil(arc[-1] / knot_spacing), 1) + 5
    return SplinePath.fit(arc[keep], q[keep], num_control_points=n)


def smoothed_law(profile: TimeOptimal, *, windows_s: tuple[float, float] = (0.1, 0.2)) -> TimeLaw:
    """Return toppra's profile smoothed by two moving averages (see :class:`TimeLaw`)."""
    if not profile.ok:
        raise ValueError(f"cannot smooth a failed profile: {profile.message}")
    length = float(profile.gridpoints[-1] - profile.gridpoints[0])
    return TimeLaw.from_profile(profile.t_s, profile.sd, length, windows_s=windows_s)


@dataclass(frozen=True)
class LimitRatios:
    """Largest ``|value| / limit`` over the samples, per quantity (both joints)."""

    velocity: float
    acceleration: float
    jerk: float
    torque: float

    def slow_down_factor(self) -> float:
        """Return the time factor ``k`` that makes the binding quantity exactly reach its limit.

        ``v ~ 1/k``, ``a`` and ``tau ~ 1/k^2``, ``j ~ 1/k^3``; ``k < 1`` speeds up.
        """
        return max(
            self.velocity,
            math.sqrt(self.acceleration),
            math.sqrt(self.torque),
            self.jerk ** (1.0 / 3.0),
        )

    def binding(self) -> str:
        """Name of the quantity that sets :meth:`slow_down_factor`."""
        scores = {
            "velocity": self.velocity,
            "acceleration": math.sqrt(self.acceleration),
            "torque": math.sqrt(self.torque),
            "jerk": self.jerk ** (1.0 / 3.0),
        }
        return max(scores, key=lambda k: scores[k])


def limit_ratios(robot: Scara, qd: Array, qdd: Array, qddd: Array, tau: Array) -> LimitRatios:
    """Return the largest ratio of each quantity to its limit over ``(N, 2)`` samples."""

    def ratio(x: Array, lim: tuple[float, float]) -> float:
        return float(np.max(np.abs(x) / np.asarray(lim))) if x.size else 0.0

    return LimitRatios(
        velocity=ratio(qd, robot.velocity),
        acceleration=ratio(qdd, robot.acceleration),
        jerk=ratio(qddd, robot.jerk),
        torque=ratio(tau, robot.torque),
    )


def rescale_to_limits(
    motion: Motion,
    robot: Scara,
    *,
    dt_s: float = 2.5e-4,
    fill: float = 1.0 - 1e-4,
    allow_speed_up: bool = True,
) -> tuple[Motion, float]:
    """Run ``motion`` uniformly slower (or faster) so that its binding limit is just reached.

    The limits are checked on samples ``dt_s`` apart and at the motion's breakpoints (where the
    piecewise-polynomial jerk peaks) with the analytic dynamics
    (:func:`scara.inverse_dynamics`, equal to Drake's to rounding); ``fill`` leaves a small
    slack (the binding quantity reaches ``fill`` times its limit, in ``k`` units) so that a
    certificate on a different time grid still passes.

    Returns
    -------
    motion : Motion
        The rescaled motion (a :class:`SplineMotion` stays one, with scaled knots).
    factor : float
        The time factor ``k`` applied (> 1 slower).
    """
    t = np.linspace(0.0, motion.duration_s, max(math.ceil(motion.duration_s / dt_s), 2) + 1)
    t = np.union1d(t, np.clip(motion.breakpoints_s(), 0.0, motion.duration_s))
    q, qd, qdd, qddd = motion.evaluate(t)
    tau = inverse_dynamics(robot, q, qd, qdd)
    k = limit_ratios(robot, qd, qdd, qddd, tau).slow_down_factor() / fill
    if not allow_speed_up:
        k = max(k, 1.0)
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"cannot rescale a motion whose limit ratio is {k!r}")
    if isinstance(motion, SplineMotion):
        return motion.scaled(k), k
    if isinstance(motion, ScaledMotion):
        return ScaledMotion(motion.base, motion.factor * k), k
    return ScaledMotion(motion, k), k
