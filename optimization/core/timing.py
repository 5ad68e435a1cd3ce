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
   one window left the jerk ~25x over) - exact, see :class:`optimization.core.motion.TimeLaw`;
2. use that as the initial guess of the Drake refinement (:mod:`optimization.plane.refine`), which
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
import itertools
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import (
    ChainMotion,
    Motion,
    PathMotion,
    ScaledMotion,
    SplineMotion,
    TimeLaw,
)
from optimization.core.paths import JointLine, JointPath
from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2

__all__ = [
    "TimeOptimal",
    "TimingStatus",
    "path_of_motion",
    "polyline_motion",
    "rescale",
    "slow_down_factor",
    "smoothed_law",
    "time_line",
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
    limits: JointLimits | None = None,
    gridpoints: ArrayLike | None = None,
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
    limits : JointLimits, keyword-only
        Per-joint symmetric bounds, one entry per joint of ``path``; default the robot's joints
        1-2 (:meth:`JointLimits.plane`). The three-joint arm passes joint 3's too.
    gridpoints : array_like, keyword-only
        The grid itself, increasing from one end of the path interval to the other (a path
        whose parameter runs unevenly wants more points where it does); replaces ``num_grid``.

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
    if gridpoints is None:
        grid = np.linspace(lo, hi, max(int(num_grid), 3))
    else:
        grid = np.asarray(gridpoints, dtype=float)
    nan = np.full(grid.shape, np.nan)

    def failed(message: str) -> TimeOptimal:
        return TimeOptimal(TimingStatus.FAILED, math.nan, grid, nan, nan, message)

    if limits is None:
        limits = JointLimits.plane(robot)
    vlim, alim, tlim = limits.velocity, limits.acceleration, limits.effort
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

    A least-squares quintic :class:`~optimization.core.paths.SplinePath` through ``samples`` points
    of the motion (knots every ``knot_spacing`` rad of arc length), so that toppra can time the
    *same* path again without its jerk limit (the motion's own parameter, time, has zero
    velocity at both ends, which toppra's grid handles badly).
    """
    from optimization.core.paths import SplinePath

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


def slow_down_factor(
    robot: Scara, limits: JointLimits, qd: Array, qdd: Array, qddd: Array, q: Array
) -> float:
    """The time factor ``k`` that brings the binding limit of samples exactly to its bound
    (module docstring); ``k < 1`` speeds up.

    Running a motion ``k`` times slower divides velocities by ``k``, accelerations and the
    torques of joints 1-2 by ``k^2`` (they feel no gravity) and jerks by ``k^3``. Joint 3's
    force ``f3 = m (d3_dd - g)`` keeps its gravity part: with ``x = 1 / k^2`` its bound
    ``|m (a x - g)| <= F`` holds for ``x <= (g + F / m) / a`` where ``a > 0`` and
    ``x <= (F / m - g) / |a|`` where ``a < 0`` (it needs ``F > m g``, which
    :meth:`~optimization.core.limits.JointLimits.arm` checks).
    """
    ratios = [
        float(np.max(np.abs(qd) / limits.velocity)),
        math.sqrt(float(np.max(np.abs(qdd) / limits.acceleration))),
        float(np.max(np.abs(qddd) / limits.jerk)) ** (1.0 / 3.0),
    ]
    # Joints 1-2: tau scales as 1 / k^2 (no gravity in the plane).
    tau = efforts(robot, limits, q, qd, qdd)[:, :2]
    ratios.append(math.sqrt(float(np.max(np.abs(tau) / limits.effort[:2]))))
    if limits.dof == 2:
        return max(ratios)
    # Joint 3: m (a x - g) within +-F, x = 1 / k^2.
    mass = robot.m3_kg + limits.payload_kg
    g = STANDARD_GRAVITY_M_S2
    a3 = qdd[:, 2]
    force = limits.effort[2] / mass
    with np.errstate(divide="ignore"):
        x_up = np.where(a3 > 0, (g + force) / np.where(a3 > 0, a3, 1.0), np.inf)
        x_down = np.where(a3 < 0, (force - g) / np.where(a3 < 0, -a3, 1.0), np.inf)
    x = float(min(np.min(x_up, initial=np.inf), np.min(x_down, initial=np.inf)))
    if x < math.inf:
        ratios.append(1.0 / math.sqrt(x))
    return max(ratios)


def rescale(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    *,
    dt_s: float = 2.5e-4,
    fill: float = 1.0 - 1e-4,
    allow_speed_up: bool = True,
) -> tuple[Motion, float]:
    """Run ``motion`` uniformly slower (or faster) so that its binding limit is just reached.

    The limits are checked on samples ``dt_s`` apart and at the motion's breakpoints (where the
    piecewise-polynomial jerk peaks) with the analytic dynamics
    (:func:`~optimization.core.limits.efforts`, equal to Drake's to rounding); ``fill`` leaves a
    small slack (the binding quantity reaches ``fill`` times its limit, in ``k`` units) so that a
    certificate on a different time grid still passes. Exact for every limit
    (:func:`slow_down_factor`): the path, hence the clearance, is unchanged.

    Returns
    -------
    motion : Motion
        The rescaled motion (a :class:`SplineMotion` stays one, with scaled knots).
    factor : float
        The time factor ``k`` applied (> 1 slower; never < 1 unless ``allow_speed_up``).
    """
    t = np.linspace(0.0, motion.duration_s, max(math.ceil(motion.duration_s / dt_s), 2) + 1)
    t = np.union1d(t, np.clip(motion.breakpoints_s(), 0.0, motion.duration_s))
    q, qd, qdd, qddd = motion.evaluate(t)
    k = slow_down_factor(robot, limits, qd, qdd, qddd, q) / fill
    if not allow_speed_up:
        k = max(k, 1.0)
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"cannot rescale a motion whose limit ratio is {k!r}")
    if isinstance(motion, SplineMotion):
        return motion.scaled(k), k
    if isinstance(motion, ScaledMotion):
        return ScaledMotion(motion.base, motion.factor * k), k
    return ScaledMotion(motion, k), k


def time_line(
    robot: Scara, limits: JointLimits, a: ArrayLike, b: ArrayLike, *, num_grid: int = 100
) -> Motion:
    """A rest-to-rest motion along the straight joint-space segment ``a -> b`` (module
    docstring), rescaled to its binding limit.

    Raises
    ------
    ValueError
        If toppra finds no profile (its message).
    """
    line = JointLine(np.asarray(a, dtype=float), np.asarray(b, dtype=float))

    def idyn(q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        return efforts(robot, limits, np.asarray(q), np.asarray(qd), np.asarray(qdd))

    profile = time_optimal(line, robot, inverse_dynamics_fn=idyn, num_grid=num_grid, limits=limits)
    if not profile.ok:
        raise ValueError(profile.message)
    # Windows in proportion to the segment's own time, so a short move is not slowed by them.
    w = min(0.1, 0.25 * profile.duration_s)
    motion = PathMotion(line, smoothed_law(profile, windows_s=(w, 2.0 * w)))
    return rescale(motion, robot, limits)[0]


def polyline_motion(robot: Scara, limits: JointLimits, q: Array) -> Motion:
    """Rest to rest along each straight segment of the joint waypoints ``(N, 3)``."""
    return ChainMotion(tuple(time_line(robot, limits, a, b) for a, b in itertools.pairwise(q)))
