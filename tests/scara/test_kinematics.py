import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scara import Scara, UnreachableError, fk, ik, ik_path, jacobian, jacobian_dot, reachable

ROBOT = Scara()


def random_joint_box(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), size=(n, 2))


@pytest.mark.parametrize("elbow", [1, -1])
def test_fk_of_ik_is_identity_for_thousands_of_points(elbow):
    rng = np.random.default_rng(2023 + elbow)
    q = random_joint_box(rng, 5000)
    q[:, 1] = elbow * np.abs(q[:, 1])
    points = fk(ROBOT, q)
    for p in points:
        np.testing.assert_allclose(fk(ROBOT, ik(ROBOT, p, elbow=elbow)), p, rtol=0, atol=1e-9)


def test_ik_recovers_the_joint_angles_on_the_right_branch():
    rng = np.random.default_rng(7)
    q = random_joint_box(rng, 500)
    q[:, 1] = np.where(np.abs(q[:, 1]) < 1e-3, 0.1, q[:, 1])
    for qk in q:
        elbow = 1 if qk[1] > 0 else -1
        q_ik = ik(ROBOT, fk(ROBOT, qk), elbow=elbow)
        np.testing.assert_allclose(q_ik, qk, rtol=0, atol=1e-7)


@pytest.mark.parametrize(
    "point", [(0.0, 0.0), (0.1, 0.1), (0.5, 0.5), (0.66, 0.0), (0.0, -0.7), (0.199, 0.0)]
)
def test_ik_of_unreachable_point_raises(point):
    with pytest.raises(UnreachableError, match="radius"):
        ik(ROBOT, point)


def test_ik_beyond_theta1_limit_raises_naming_limits():
    # Straight behind the base, both branches need |theta1| > 150 deg.
    with pytest.raises(UnreachableError, match="joint limits"):
        ik(ROBOT, (-0.64, 0.0), elbow=1)
    assert not reachable(ROBOT, (-0.64, 0.0))


def test_unreachable_error_is_a_value_error():
    assert issubclass(UnreachableError, ValueError)


def test_reach_radii_match_the_spec():
    assert ROBOT.r_max_m == pytest.approx(0.65, abs=1e-12)
    assert ROBOT.r_min_m == pytest.approx(0.201, abs=1e-3)
    # Independent: law of cosines with the interior angle 180 - 145 = 35 deg.
    expected = math.sqrt(0.35**2 + 0.30**2 - 2 * 0.35 * 0.30 * math.cos(math.radians(35)))
    assert ROBOT.r_min_m == pytest.approx(expected, abs=1e-12)


def test_reachable_matches_the_annulus_in_the_first_quadrant():
    rng = np.random.default_rng(11)
    p = rng.uniform(0.0, 0.7, size=(20000, 2))
    r = np.hypot(p[:, 0], p[:, 1])
    expected = (r >= ROBOT.r_min_m) & (r <= ROBOT.r_max_m)
    margin = np.abs(r - ROBOT.r_min_m) > 1e-6
    margin &= np.abs(r - ROBOT.r_max_m) > 1e-6
    np.testing.assert_array_equal(reachable(ROBOT, p)[margin], expected[margin])


def test_reachable_equals_the_image_of_the_joint_box():
    rng = np.random.default_rng(3)
    inside = fk(ROBOT, random_joint_box(rng, 3000))
    assert reachable(ROBOT, inside).all()


@given(st.floats(-2.6, 2.6), st.floats(-2.5, 2.5), st.floats(-3, 3), st.floats(-3, 3))
@settings(max_examples=200, deadline=None)
def test_jacobian_and_its_derivative_match_finite_differences(t1, t2, w1, w2):
    q = np.array([t1, t2])
    qd = np.array([w1, w2])
    h = 1e-6
    num = np.stack([(fk(ROBOT, q + h * e) - fk(ROBOT, q - h * e)) / (2 * h) for e in np.eye(2)], 1)
    np.testing.assert_allclose(jacobian(ROBOT, q), num, atol=1e-8)
    num_dot = (jacobian(ROBOT, q + h * qd) - jacobian(ROBOT, q - h * qd)) / (2 * h)
    np.testing.assert_allclose(jacobian_dot(ROBOT, q, qd), num_dot, atol=1e-7)


def test_ik_path_keeps_one_branch_and_is_continuous():
    t = np.linspace(0, 1, 400)
    points = np.stack([0.15 + 0.3 * t, 0.15 + 0.2 * np.sin(3 * t)], axis=1)
    for elbow in (1, -1):
        q = ik_path(ROBOT, points, elbow=elbow)
        assert np.all(np.sign(q[:, 1]) == elbow)
        assert np.max(np.abs(np.diff(q, axis=0))) < 0.05
        np.testing.assert_allclose(fk(ROBOT, q), points, atol=1e-9)


def test_ik_path_picks_a_branch_that_reaches_every_point():
    # Points just inside joint 1's limit: only one branch reaches them.
    q = np.array([[math.radians(140), 0.6], [math.radians(148), 0.4]])
    points = fk(ROBOT, q)
    path_q = ik_path(ROBOT, points)
    np.testing.assert_allclose(fk(ROBOT, path_q), points, atol=1e-9)
    assert np.all(path_q[:, 1] > 0)


def test_ik_path_names_the_failing_index():
    points = np.array([[0.3, 0.3], [0.4, 0.3], [0.05, 0.05]])
    with pytest.raises(UnreachableError, match="index 2"):
        ik_path(ROBOT, points)


def test_robot_rejects_bad_parameters():
    with pytest.raises(ValueError, match="torque"):
        Scara(torque=(2.0, -1.0))
    with pytest.raises(ValueError, match="l1_m"):
        Scara(l1_m=float("nan"))
