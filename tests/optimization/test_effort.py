import numpy as np
import pytest

from optimization.core.effort import TorqueSamples
from optimization.core.motion import SplineMotion
from scara import Scara, inverse_dynamics
from scara.drake_model import cached_drake_model

ROBOT = Scara()
N, ORDER = 14, 5
S = np.linspace(0.0, 1.0, 23)


def random_point(seed):
    rng = np.random.default_rng(seed)
    cp = rng.uniform(ROBOT.q_lower() * 0.8, ROBOT.q_upper() * 0.8, size=(N, 2))
    return cp, float(rng.uniform(0.8, 3.0))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_torque_samples_equal_the_analytic_model(seed):
    cp, duration = random_point(seed)
    samples = TorqueSamples.build(ROBOT, N, ORDER, S)
    tau = samples.torques(np.r_[cp[:, 0], cp[:, 1], duration]).reshape(2, -1).T
    q, qd, qdd, _ = SplineMotion.from_control_points(cp, ORDER, duration).evaluate(S * duration)
    np.testing.assert_allclose(tau, inverse_dynamics(ROBOT, q, qd, qdd), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1])
def test_torque_samples_equal_drakes_effort_constraint(seed):
    """Cross-check against AddEffortBoundsAtNormalizedTimes on the plant (Drake's own model)."""
    from pydrake.math import BsplineBasis, KnotVectorType
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.trajectories import BsplineTrajectory

    model = cached_drake_model(ROBOT)
    cp, duration = random_point(seed)
    kto = KinematicTrajectoryOptimization(3, N, ORDER, duration)
    big = np.full(3, 1e6)
    bindings = kto.AddEffortBoundsAtNormalizedTimes(model.plant, S, -big, big, model.context)
    basis = BsplineBasis(ORDER, N, KnotVectorType.kClampedUniform, 0.0, duration)
    cp3 = np.hstack([cp, np.zeros((N, 1))])
    kto.SetInitialGuess(BsplineTrajectory(basis, [c.reshape(3, 1) for c in cp3]))
    prog = kto.prog()
    x = prog.GetInitialGuess(prog.decision_variables())
    drake_tau = np.array([prog.EvalBinding(b, x)[:2] for b in bindings])
    ours = TorqueSamples.build(ROBOT, N, ORDER, S).torques(np.r_[cp[:, 0], cp[:, 1], duration])
    np.testing.assert_allclose(ours.reshape(2, -1).T, drake_tau, rtol=1e-9, atol=1e-9)


def test_torque_jacobian_matches_finite_differences():
    cp, duration = random_point(5)
    samples = TorqueSamples.build(ROBOT, N, ORDER, S)
    z = np.r_[cp[:, 0], cp[:, 1], duration]
    _, jac = samples.torques_and_jacobian(z)
    h = 1e-6
    num = np.empty_like(jac)
    for i in range(z.size):
        e = np.zeros_like(z)
        e[i] = h
        num[:, i] = (samples.torques(z + e) - samples.torques(z - e)) / (2 * h)
    np.testing.assert_allclose(jac, num, rtol=1e-6, atol=1e-5)


def test_constraint_function_accepts_floats_and_autodiff():
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    cp, duration = random_point(6)
    samples = TorqueSamples.build(ROBOT, N, ORDER, S)
    z = np.r_[cp[:, 0], cp[:, 1], duration]
    f = samples.constraint_function()
    np.testing.assert_allclose(f(z), samples.torques(z))
    out = f(InitializeAutoDiff(z).reshape(-1))
    y, jac = samples.torques_and_jacobian(z)
    np.testing.assert_allclose(np.asarray(ExtractValue(out)).reshape(-1), y)
    np.testing.assert_allclose(ExtractGradient(out), jac)
