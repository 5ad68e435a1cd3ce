"""One Drake ``KinematicTrajectoryOptimization`` program for every problem, solved by SNOPT.

The decision variables are the control points of a clamped B-spline over the plant's three
positions ``(theta1, theta2, d3)`` and the duration: the whole arm moves all three; the plane's
problem holds joint 3 at 0 by its bounds (the plane is the arm with joint 3 held still). What
every problem shares is here:

- **the seed**: a timed guess fitted to the basis by least squares
  (:func:`fit_control_points`, ``samples_per_point`` samples per control point), its end
  control points pinned to the end positions (rest: zero velocity and acceleration there), its
  duration stretched to the boundary of the control-point rate bounds (:func:`stretch_factor`,
  a feasible start: seeding SNOPT outside the feasible set made it end slower than the guess);
- **the program** (:class:`KtoProgram`): B-spline order 5 (quartic: the jerk is continuous and
  piecewise linear), position, velocity, acceleration and jerk bounds (on the control points of
  the derivative splines, so they hold over the whole trajectory), the duration free within
  :data:`DURATION_WINDOW` of the seed's, duration cost plus a small path-energy cost (a smooth
  stand-in for the path length: Drake's ``AddPathLengthCost`` is not differentiable where
  rest-to-rest makes control points coincide), rest to rest; torque bounds at sampled times
  (:meth:`KtoProgram.add_torque_bounds`, the vectorised constraint of
  :mod:`optimization.core.effort`);
- **the solve** (:meth:`KtoProgram.solve`): SNOPT with :data:`SNOPT_OPTIONS` and a
  major-iteration cap, no time limit (so that the result is deterministic).

Each problem adds its own constraints between building and solving: the plane keeps the tool
point in its corridor's disks (:mod:`optimization.plane.refine`), the arm keeps the whole arm in
joint-space boxes proven free (:mod:`optimization.arm.refine`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from optimization.core.effort import TorqueSamples
from optimization.core.motion import Motion
from optimization.core.paths import clamped_uniform_knots
from scara import Scara

__all__ = [
    "DURATION_WINDOW",
    "FIXED_AT_ENDS",
    "ORDER",
    "SNOPT_OPTIONS",
    "KtoProgram",
    "KtoSolution",
    "fit_control_points",
    "snopt_available",
    "stretch_factor",
    "vec",
]

Array = NDArray[np.float64]

#: B-spline order of the refined trajectory (degree 4).
ORDER = 5
#: Control points pinned at each end: the end position with zero velocity and acceleration.
FIXED_AT_ENDS = 3
#: The duration may move within these factors of the seed's.
DURATION_WINDOW = (0.05, 4.0)
#: SNOPT's options besides the major-iteration cap. A major optimality tolerance of 1e-5 let
#: SNOPT stop at the seed in a fifth of the plane's benchmark cases (ratio ~1.35 instead of
#: ~1.1 with 1e-6 or 1e-7); 1e-7 only costs time.
SNOPT_OPTIONS: Mapping[str, int | float] = {
    "Iterations limit": 20000,
    "Major optimality tolerance": 1e-6,
    "Major feasibility tolerance": 1e-7,
}


def vec(x: ArrayLike) -> Any:
    """A float vector for pydrake calls (their stubs type arrays loosely)."""
    return np.asarray(x, dtype=float)


def snopt_available() -> bool:
    """Whether this Drake build has SNOPT enabled."""
    from pydrake.solvers import SnoptSolver

    solver = SnoptSolver()
    return bool(solver.available() and solver.enabled())


def fit_control_points(
    guess: Motion, num_control_points: int, *, samples_per_point: int, order: int = ORDER
) -> tuple[Array, float]:
    """Least-squares control points ``(n, dof)`` of ``guess`` in the clamped uniform basis on
    normalised time, and the guess's duration [s].

    The guess is sampled at ``samples_per_point * n + 1`` normalised times; the first and last
    :data:`FIXED_AT_ENDS` control points equal the end positions (rest at both ends), the others
    are fitted.
    """
    duration = guess.duration_s
    n = int(num_control_points)
    knots = clamped_uniform_knots(n, order, 0.0, 1.0)
    s = np.linspace(0.0, 1.0, samples_per_point * n + 1)
    q = guess.evaluate(s * duration)[0]
    basis = BSpline.design_matrix(s, knots, order - 1).toarray()
    fixed = FIXED_AT_ENDS
    cp = np.empty((n, q.shape[1]))
    cp[:fixed], cp[-fixed:] = q[0], q[-1]
    rhs = q - basis[:, :fixed].sum(axis=1)[:, None] * q[0]
    rhs -= basis[:, -fixed:].sum(axis=1)[:, None] * q[-1]
    cp[fixed:-fixed] = np.linalg.lstsq(basis[:, fixed:-fixed], rhs, rcond=None)[0]
    return cp, duration


def stretch_factor(
    cp: Array,
    duration: float,
    rates: tuple[ArrayLike, ArrayLike, ArrayLike],
    *,
    order: int = ORDER,
    torque: tuple[Scara, Array, ArrayLike] | None = None,
) -> float:
    """The time factor that puts the spline of control points ``cp`` over ``duration`` on the
    boundary of KTO's rate bounds (velocity, acceleration, jerk, per joint of ``cp``), and of
    the torque bounds at normalised times when ``torque = (robot, s, tau_max)`` is given.

    KTO bounds the rates through the control points of the derivative splines, which is stricter
    than the sampled limits a seed is rescaled to. 1 when the factor is not a positive number.
    """
    from scara import inverse_dynamics

    spline = BSpline(clamped_uniform_knots(cp.shape[0], order, 0.0, duration), cp, order - 1)
    factor = 0.0
    for m, lim in enumerate(rates, start=1):
        ratio = float(np.max(np.abs(spline.derivative(m).c) / np.asarray(lim)))
        factor = max(factor, ratio ** (1.0 / m))
    if torque is not None:
        robot, s, tau_max = torque
        t = np.asarray(s) * duration
        tau = inverse_dynamics(robot, spline(t), spline(t, nu=1), spline(t, nu=2))
        factor = max(factor, float(np.max(np.abs(tau) / np.asarray(tau_max))) ** 0.5)
    return factor if math.isfinite(factor) and factor > 0 else 1.0


@dataclass(frozen=True)
class KtoSolution:
    """What one SNOPT solve gave.

    Attributes
    ----------
    control_points : (n, 3) ndarray or None
        None when the solver returned non-finite values.
    knots : (n + order,) ndarray or None
        The solution's knots (its duration is ``knots[-1] - knots[0]``) [s].
    success : bool
        The solver reports success.
    status : str
        ``SolutionResult`` and SNOPT's info code.
    """

    control_points: Array | None
    knots: Array | None
    success: bool
    status: str


class KtoProgram:
    """The shared program (module docstring), ready for a problem's own constraints.

    Parameters
    ----------
    cp : (n, 3) ndarray
        The seed's control points (its ends are the rest positions).
    duration : float
        The seed's duration [s].
    lower, upper : (3,) array_like
        Position bounds [rad, rad, m].
    velocity : (3,) array_like
        Symmetric velocity bounds.
    acceleration : pair of (3,) array_like
        Lower and upper acceleration bounds.
    jerk : (3,) array_like
        Symmetric jerk bounds.
    energy_weight : float
        Weight of the path-energy regulariser relative to the duration [1/rad^2 s].
    """

    def __init__(
        self,
        cp: Array,
        duration: float,
        *,
        lower: ArrayLike,
        upper: ArrayLike,
        velocity: ArrayLike,
        acceleration: tuple[ArrayLike, ArrayLike],
        jerk: ArrayLike,
        energy_weight: float,
    ) -> None:
        from pydrake.math import BsplineBasis, KnotVectorType
        from pydrake.planning import KinematicTrajectoryOptimization
        from pydrake.trajectories import BsplineTrajectory

        n = cp.shape[0]
        self.num_control_points = n
        basis = BsplineBasis(ORDER, n, KnotVectorType.kClampedUniform, 0.0, duration)
        initial = BsplineTrajectory(basis, [vec(cp[i].reshape(3, 1)) for i in range(n)])
        self.kto = kto = KinematicTrajectoryOptimization(3, n, ORDER, duration)
        self.prog = kto.get_mutable_prog()
        kto.SetInitialGuess(initial)
        kto.AddPositionBounds(vec(lower), vec(upper))
        kto.AddVelocityBounds(-vec(velocity), vec(velocity))
        kto.AddAccelerationBounds(vec(acceleration[0]), vec(acceleration[1]))
        kto.AddJerkBounds(-vec(jerk), vec(jerk))
        kto.AddDurationConstraint(DURATION_WINDOW[0] * duration, DURATION_WINDOW[1] * duration)
        kto.AddDurationCost(1.0)
        if energy_weight > 0:
            kto.AddPathEnergyCost(energy_weight)
        zero = vec(np.zeros(3))
        for s, q_end in ((0.0, cp[0]), (1.0, cp[-1])):
            kto.AddPathPositionConstraint(vec(q_end), vec(q_end), s)
            kto.AddPathVelocityConstraint(zero, zero, s)
            kto.AddPathAccelerationConstraint(zero, zero, s)

    def add_torque_bounds(self, robot: Scara, tau_max: ArrayLike, s: ArrayLike) -> None:
        """Bound the torques of joints 1-2 by ``tau_max`` at normalised times ``s``, with
        ``robot``'s rigid-body model (the payload, if any, added to its ``m2_kg``): one
        vectorised constraint with exact gradients (:class:`TorqueSamples`)."""
        times = np.asarray(s, dtype=float)
        torque = TorqueSamples.build(robot, self.num_control_points, ORDER, times)
        cps = self.kto.control_points()
        variables = np.concatenate([cps[0, :], cps[1, :], [self.kto.duration()]])
        tau = np.repeat(np.asarray(tau_max, dtype=float), times.size)
        self.prog.AddConstraint(
            torque.constraint_function(), vec(-tau), vec(tau), variables, "joint torque"
        )

    def solve(
        self, max_iterations: int, extra_options: Mapping[str, int | float | str] | None = None
    ) -> KtoSolution:
        """Solve with SNOPT (:data:`SNOPT_OPTIONS`, ``max_iterations`` major iterations, then
        ``extra_options``)."""
        from pydrake.solvers import SnoptSolver, SolverOptions

        solver = SnoptSolver()
        options = SolverOptions()
        sid = solver.solver_id()
        options.SetOption(sid, "Major iterations limit", int(max_iterations))
        for name, value in {**SNOPT_OPTIONS, **(extra_options or {})}.items():
            options.SetOption(sid, name, value)
        result = solver.Solve(self.prog, None, options)
        info = getattr(result.get_solver_details(), "info", None)
        status = f"{result.get_solution_result().name} (SNOPT info {info})"
        traj = self.kto.ReconstructTrajectory(result)
        cps = np.hstack(traj.control_points()).T
        knots = np.asarray(traj.basis().knots(), dtype=float)
        n = self.num_control_points
        if cps.shape != (n, 3) or not np.all(np.isfinite(cps)) or not np.all(np.isfinite(knots)):
            return KtoSolution(None, None, bool(result.is_success()), status)
        return KtoSolution(np.asarray(cps, dtype=float), knots, bool(result.is_success()), status)
