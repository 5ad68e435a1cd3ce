import dataclasses
import math

import numpy as np
import pytest

from optimization.core.limits import JointLimits
from optimization.core.motion import PathMotion
from optimization.core.paths import LinePath, SplinePath
from optimization.core.timing import (
    TimingStatus,
    rescale,
    slow_down_factor,
    smoothed_law,
    time_optimal,
)
from scara import Scara, inverse_dynamics
from scara.drake_model import cached_drake_model

ROBOT = Scara()


def joint_line(q0, q1):
    u = np.linspace(0.0, 1.0, 50)
    q = np.asarray(q0) + u[:, None] * (np.asarray(q1) - np.asarray(q0))
    return SplinePath.fit(u, q, num_control_points=8)


def bang_bang_duration(robot, dq):
    """Time-optimal rest-to-rest duration along a straight joint-space line (exact).

    With q = q0 + s dq, s in [0, 1]: |sd| <= V = min v_i/|dq_i|, |sdd| <= A = min a_i/|dq_i|.
    """
    dq = np.abs(np.asarray(dq))
    v = min(vi / d for vi, d in zip(robot.velocity, dq, strict=True) if d > 0)
    a = min(ai / d for ai, d in zip(robot.acceleration, dq, strict=True) if d > 0)
    if v * v / a <= 1.0:
        return 1.0 / v + v / a
    return 2.0 * math.sqrt(1.0 / a)


@pytest.mark.parametrize(
    ("q0", "q1"), [((0.2, 1.5), (1.4, 0.6)), ((-0.5, 2.0), (-0.3, 1.9)), ((0.0, 1.0), (2.0, 1.0))]
)
def test_toppra_matches_the_bang_bang_time_of_a_joint_line(q0, q1):
    strong = dataclasses.replace(ROBOT, torque=(1e3, 1e3))
    idyn = cached_drake_model(strong).inverse_dynamics
    res = time_optimal(joint_line(q0, q1), strong, inverse_dynamics_fn=idyn)
    assert res.status is TimingStatus.OK
    expected = bang_bang_duration(strong, np.subtract(q1, q0))
    assert res.duration_s == pytest.approx(expected, rel=1e-2)
    assert res.sd[0] == 0.0 and res.sd[-1] == 0.0


def test_toppra_with_torque_limits_is_never_faster_than_bang_bang():
    q0, q1 = (0.2, 1.5), (1.4, 0.6)
    res = time_optimal(
        joint_line(q0, q1), ROBOT, inverse_dynamics_fn=cached_drake_model(ROBOT).inverse_dynamics
    )
    assert res.ok
    assert res.duration_s >= bang_bang_duration(ROBOT, np.subtract(q1, q0)) * (1 - 1e-3)


def test_toppra_failure_is_a_status_not_an_exception():
    feeble = dataclasses.replace(ROBOT, torque=(1e-12, 1e-12))
    path = LinePath(robot=feeble, a=(0.15, 0.15), b=(0.42, 0.33), elbow=1)
    res = time_optimal(
        path, feeble, inverse_dynamics_fn=cached_drake_model(feeble).inverse_dynamics
    )
    assert res.status is TimingStatus.FAILED
    assert not res.ok
    assert "toppra" in res.message
    assert math.isnan(res.duration_s)
    with pytest.raises(ValueError, match="failed profile"):
        smoothed_law(res)


def test_rescale_brings_the_binding_limit_to_its_bound():
    path = LinePath(robot=ROBOT, a=(0.15, 0.15), b=(0.42, 0.33), elbow=1)
    opt = time_optimal(path, ROBOT, inverse_dynamics_fn=cached_drake_model(ROBOT).inverse_dynamics)
    motion = PathMotion(path, smoothed_law(opt))
    for fill in (1.0 - 1e-4, 0.9):
        scaled, k = rescale(motion, ROBOT, JointLimits.plane(ROBOT), fill=fill)
        assert scaled.duration_s == pytest.approx(k * motion.duration_s)
        t = np.linspace(0.0, scaled.duration_s, 20001)
        q, qd, qdd, qddd = scaled.evaluate(t)
        k = slow_down_factor(ROBOT, JointLimits.plane(ROBOT), qd, qdd, qddd, q)
        assert k == pytest.approx(fill, rel=1e-4)
        assert k <= fill * (1 + 1e-9)
    assert scaled.duration_s > opt.duration_s  # jerk-bounded is slower than time-optimal


def test_the_slow_down_factor_follows_each_limits_scaling_law():
    limits = JointLimits.plane(ROBOT)
    q = np.zeros((1, 2))  # theta2 = 0: the torques of a resting arm are zero
    zero = np.zeros((1, 2))
    # Half the velocity limit: k = 0.5 (v ~ 1/k); four times the acceleration limit: k = 2
    # (a ~ 1/k^2); 27 times the jerk limit: k = 3 (j ~ 1/k^3).
    half_speed = np.array([[0.5 * limits.velocity[0], 0.0]])
    assert slow_down_factor(ROBOT, limits, half_speed, zero, zero, q) == pytest.approx(0.5)
    fast = np.array([[0.0, 4.0 * limits.acceleration[1]]])
    k = slow_down_factor(ROBOT, limits, zero, fast, zero, q)
    tau = inverse_dynamics(ROBOT, q, zero, fast)
    assert k == pytest.approx(max(2.0, math.sqrt(float(np.max(np.abs(tau) / limits.effort)))))
    jerky = np.array([[27.0 * limits.jerk[0], 0.0]])
    assert slow_down_factor(ROBOT, limits, zero, zero, jerky, q) == pytest.approx(3.0)


def test_the_path_of_a_timed_motion_times_like_the_original_path():
    from optimization.core.timing import path_of_motion

    path = LinePath(robot=ROBOT, a=(0.15, 0.15), b=(0.42, 0.33), elbow=1)
    idyn = cached_drake_model(ROBOT).inverse_dynamics
    opt = time_optimal(path, ROBOT, inverse_dynamics_fn=idyn)
    motion, _ = rescale(PathMotion(path, smoothed_law(opt)), ROBOT, JointLimits.plane(ROBOT))
    again = time_optimal(path_of_motion(motion), ROBOT, inverse_dynamics_fn=idyn)
    assert again.ok
    assert again.duration_s == pytest.approx(opt.duration_s, rel=1e-2)
