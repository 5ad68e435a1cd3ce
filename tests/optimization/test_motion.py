import numpy as np
import pytest

from optimization.core.motion import (
    ChainMotion,
    PathMotion,
    ScaledMotion,
    SplineMotion,
    TimeLaw,
    sample_times,
)
from optimization.core.paths import LinePath, SplinePath, clamped_uniform_knots
from scara import Scara, fk

ROBOT = Scara()


def trapezoid_law(length=0.3, windows=(0.1, 0.2)):
    t = np.array([0.0, 0.3, 0.8, 1.1])
    sd = np.array([0.0, 0.4, 0.4, 0.0])
    return TimeLaw.from_profile(t, sd, length, windows_s=windows)


def numeric_derivative(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize(
    ("duration", "dt", "expected"),
    [
        (0.025, 0.01, [0.0, 0.01, 0.02, 0.025]),
        (0.02, 0.01, [0.0, 0.01, 0.02]),
        (0.0, 0.01, [0.0]),
        (0.005, 0.01, [0.0, 0.005]),
    ],
)
def test_sample_times_follow_the_result_file_grid(duration, dt, expected):
    t = sample_times(duration, dt)
    np.testing.assert_allclose(t, expected, rtol=0, atol=1e-15)
    assert t[-1] == duration
    if t.size > 1:
        assert 0 < t[-1] - t[-2] <= dt + 1e-15


def test_sample_times_reject_bad_steps():
    with pytest.raises(ValueError, match="dt_s"):
        sample_times(1.0, 0.0)
    with pytest.raises(ValueError, match="duration_s"):
        sample_times(float("nan"), 0.01)


def test_time_law_goes_rest_to_rest_over_the_length():
    law = trapezoid_law()
    assert law.duration_s == pytest.approx(1.1 + 0.3)
    s, sd, sdd, _ = law.evaluate(np.array([0.0, law.duration_s]))
    np.testing.assert_allclose(s, [0.0, 0.3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(sd, 0.0, atol=1e-15)
    np.testing.assert_allclose(sdd, 0.0, atol=1e-15)
    t = np.linspace(0, law.duration_s, 2001)
    s, sd, _, _ = law.evaluate(t)
    assert np.all(np.diff(s) >= -1e-15)
    assert sd.max() <= 0.4 + 1e-12  # a moving average never exceeds the profile


def test_time_law_derivatives_are_consistent():
    law = trapezoid_law()
    t = np.linspace(0.02, law.duration_s - 0.02, 301)
    vals = law.evaluate(t)
    for k in range(3):
        num = numeric_derivative(lambda x, k=k: law.evaluate(x)[k], t)
        np.testing.assert_allclose(num, vals[k + 1], rtol=0, atol=2e-5)


def test_time_law_rejects_bad_profiles():
    with pytest.raises(ValueError, match="increasing"):
        TimeLaw.from_profile([0.0, 0.0], [0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="windows"):
        TimeLaw.from_profile([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], 1.0, windows_s=(0.1,))


def test_spline_motion_matches_drake_bspline_trajectory():
    from pydrake.math import BsplineBasis, KnotVectorType
    from pydrake.trajectories import BsplineTrajectory

    rng = np.random.default_rng(3)
    cp = rng.uniform(-1, 1, size=(12, 2))
    duration = 2.7
    motion = SplineMotion.from_control_points(cp, 5, duration)
    basis = BsplineBasis(5, 12, KnotVectorType.kClampedUniform, 0.0, duration)
    np.testing.assert_allclose(clamped_uniform_knots(12, 5, 0.0, duration), basis.knots())
    drake = BsplineTrajectory(basis, [c.reshape(2, 1) for c in cp])
    t = np.linspace(0, duration, 37)
    ours = motion.evaluate(t)
    for k in range(4):
        ref = drake if k == 0 else drake.MakeDerivative(k)
        theirs = np.hstack([ref.value(x) for x in t]).T
        np.testing.assert_allclose(ours[k], theirs, rtol=1e-10, atol=1e-9)


def test_line_path_stays_on_the_segment_with_consistent_derivatives():
    path = LinePath(robot=ROBOT, a=(0.15, 0.15), b=(0.42, 0.33), elbow=1)
    u = np.linspace(0.0, path.length_m, 41)
    q, q1, q2, q3 = path.derivatives(u)
    a, b = np.array(path.a), np.array(path.b)
    expected = a + u[:, None] * (b - a) / path.length_m
    np.testing.assert_allclose(fk(ROBOT, q), expected, atol=1e-12)
    inner = u[1:-1]
    for k, d in enumerate((q1, q2, q3)):
        num = numeric_derivative(lambda x, k=k: path.derivatives(x)[k], inner, h=1e-5)
        np.testing.assert_allclose(num, d[1:-1], rtol=1e-5, atol=1e-5)
    for order in range(4):
        np.testing.assert_allclose(path(u, order), (q, q1, q2, q3)[order])


def test_spline_path_fit_interpolates_the_ends():
    u = np.linspace(0.0, 0.5, 200)
    q = np.stack([np.sin(3 * u), u**2], axis=1)
    path = SplinePath.fit(u, q, num_control_points=15)
    np.testing.assert_array_equal(path(0.0), q[0])
    np.testing.assert_allclose(path(0.5), q[-1], atol=1e-15)
    np.testing.assert_allclose(path(u), q, atol=1e-4)


def test_path_motion_obeys_the_chain_rule():
    path = LinePath(robot=ROBOT, a=(0.15, 0.15), b=(0.42, 0.33), elbow=1)
    law = trapezoid_law(length=path.length_m)
    motion = PathMotion(path, law)
    t = np.linspace(0.05, motion.duration_s - 0.05, 101)
    vals = motion.evaluate(t)
    for k in range(3):
        num = numeric_derivative(lambda x, k=k: motion.evaluate(x)[k], t)
        np.testing.assert_allclose(num, vals[k + 1], rtol=1e-4, atol=2e-4)
    q0, qd0, qdd0, _ = motion.evaluate(np.array([0.0, motion.duration_s]))
    np.testing.assert_allclose(fk(ROBOT, q0), [path.a, path.b], atol=1e-12)
    np.testing.assert_allclose(qd0, 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd0, 0.0, atol=1e-12)


def test_scaling_time_by_k_divides_the_derivatives_by_k_powers():
    path = LinePath(robot=ROBOT, a=(0.15, 0.15), b=(0.42, 0.33), elbow=1)
    motion = PathMotion(path, trapezoid_law(length=path.length_m))
    k = 1.7
    slow = ScaledMotion(motion, k)
    assert slow.duration_s == pytest.approx(k * motion.duration_s)
    t = np.linspace(0, motion.duration_s, 50)
    base, scaled = motion.evaluate(t), slow.evaluate(k * t)
    for p in range(4):
        np.testing.assert_allclose(scaled[p], base[p] / k**p, rtol=1e-12, atol=1e-14)
    spline = SplineMotion.from_control_points(np.random.default_rng(0).normal(size=(10, 2)), 5, 2)
    for p, (x, y) in enumerate(
        zip(spline.evaluate(t), spline.scaled(k).evaluate(k * t), strict=True)
    ):
        np.testing.assert_allclose(y, x / k**p, rtol=1e-9, atol=1e-12)


def test_chain_motion_runs_parts_in_order():
    p1 = LinePath(robot=ROBOT, a=(0.15, 0.15), b=(0.30, 0.20), elbow=1)
    p2 = LinePath(robot=ROBOT, a=(0.30, 0.20), b=(0.42, 0.33), elbow=1)
    m1 = PathMotion(p1, trapezoid_law(length=p1.length_m))
    m2 = PathMotion(p2, trapezoid_law(length=p2.length_m))
    chain = ChainMotion((m1, m2))
    assert chain.duration_s == pytest.approx(m1.duration_s + m2.duration_s)
    q, qd, _, _ = chain.evaluate(np.array([0.0, m1.duration_s, chain.duration_s]))
    np.testing.assert_allclose(fk(ROBOT, q), [p1.a, p1.b, p2.b], atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    bp = chain.breakpoints_s()
    assert bp[0] == 0.0 and bp[-1] == pytest.approx(chain.duration_s)
    assert np.all(np.diff(bp) > 0)
