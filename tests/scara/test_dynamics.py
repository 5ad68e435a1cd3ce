import math

import numpy as np
import pytest

from scara import (
    J_PER_KWH,
    Scara,
    coriolis_matrix,
    inverse_dynamics,
    mass_matrix,
    mechanical_energy_j,
    paper_torques,
)

ROBOT = Scara()


def lagrange_reference(q, qd, qdd, l1=0.35, l2=0.30, m1=7.872, m2=4.277):
    """Torques from the kinetic energy of two point masses by finite-differenced Lagrange."""

    def kinetic(qq, ww):
        s1, c1 = math.sin(qq[0]), math.cos(qq[0])
        s12, c12 = math.sin(qq[0] + qq[1]), math.cos(qq[0] + qq[1])
        v1 = l1 * ww[0] * np.array([-s1, c1])
        v2 = v1 + l2 * (ww[0] + ww[1]) * np.array([-s12, c12])
        return 0.5 * m1 * v1 @ v1 + 0.5 * m2 * v2 @ v2

    # Mass matrix from the quadratic form T = 1/2 w' M w.
    m = np.zeros((2, 2))
    e = np.eye(2)
    for i in range(2):
        for j in range(2):
            m[i, j] = kinetic(q, e[i] + e[j]) - kinetic(q, e[i]) - kinetic(q, e[j])
    # d/dt(dT/dqd) - dT/dq with dT/dq by central differences.
    h = 1e-5
    mdot = (
        np.array(
            [
                [
                    kinetic(q + h * qd, e[i] + e[j])
                    - kinetic(q + h * qd, e[i])
                    - kinetic(q + h * qd, e[j])
                    for j in range(2)
                ]
                for i in range(2)
            ]
        )
        - np.array(
            [
                [
                    kinetic(q - h * qd, e[i] + e[j])
                    - kinetic(q - h * qd, e[i])
                    - kinetic(q - h * qd, e[j])
                    for j in range(2)
                ]
                for i in range(2)
            ]
        )
    ) / (2 * h)
    dtdq = np.array(
        [(kinetic(q + h * e[i], qd) - kinetic(q - h * e[i], qd)) / (2 * h) for i in range(2)]
    )
    return m @ qdd + mdot @ qd - dtdq


def test_analytic_dynamics_match_lagrange_from_kinetic_energy():
    rng = np.random.default_rng(5)
    for _ in range(50):
        q, qd, qdd = rng.uniform(-2.5, 2.5, size=(3, 2))
        np.testing.assert_allclose(
            inverse_dynamics(ROBOT, q, qd, qdd), lagrange_reference(q, qd, qdd), atol=1e-5
        )


def test_mass_matrix_is_symmetric_positive_definite_over_the_joint_box():
    t2 = np.linspace(ROBOT.q_min[1], ROBOT.q_max[1], 2001)
    q = np.stack([np.zeros_like(t2), t2], axis=1)
    m = mass_matrix(ROBOT, q)
    np.testing.assert_array_equal(m, np.swapaxes(m, -1, -2))
    assert np.all(np.linalg.eigvalsh(m) > 1e-3)


def test_mass_matrix_derivative_minus_twice_coriolis_is_skew():
    rng = np.random.default_rng(9)
    h = 1e-6
    for _ in range(20):
        q, qd = rng.uniform(-2.5, 2.5, size=(2, 2))
        mdot = (mass_matrix(ROBOT, q + h * qd) - mass_matrix(ROBOT, q - h * qd)) / (2 * h)
        n = mdot - 2 * coriolis_matrix(ROBOT, q, qd)
        np.testing.assert_allclose(n, -n.T, atol=1e-8)


def test_paper_torques_reproduce_published_coefficients():
    """Probe Eq. 6-7 with states that isolate each coefficient."""
    zero = np.zeros(2)
    half_pi = math.pi / 2
    # Accelerations at theta = (pi/2, 0): C1 = 0, C12 = 0, C2 = 1, S2 = 0.
    q = np.array([half_pi, 0.0])
    tau = paper_torques(q, zero, [1.0, 0.0])
    np.testing.assert_allclose(tau, [1.873 + 0.898, 0.384 + 0.449], atol=1e-12)
    tau = paper_torques(q, zero, [0.0, 1.0])
    np.testing.assert_allclose(tau, [0.384 + 0.449, 0.384], atol=1e-12)
    # Velocity products at theta = (pi/2, pi/2): C1 = 0, C12 = -1, S2 = 1.
    q = np.array([half_pi, half_pi])
    grav = np.array([-12.574, -12.574])
    np.testing.assert_allclose(paper_torques(q, [1.0, 1.0], zero) - grav, [-0.769 - 0.384, 0.449])
    np.testing.assert_allclose(paper_torques(q, [0.0, 1.0], zero) - grav, [-0.384, 0.0])
    # Gravity at theta = 0: C1 = C12 = 1.
    np.testing.assert_allclose(paper_torques(zero, zero, zero), [12.574 + 41.671, 12.574])


def test_paper_gravity_coefficients_are_vertical_arm_gravity():
    m1, m2, l1, l2, g = 7.872, 4.277, 0.35, 0.30, 9.8
    assert m2 * g * l2 == pytest.approx(12.574, abs=5e-4)
    assert (m1 + m2) * g * l1 == pytest.approx(41.671, abs=5e-4)
    # The physical Coriolis coefficient is 2 m2 l1 l2 = 0.898, not the paper's 0.769.
    assert 2 * m2 * l1 * l2 == pytest.approx(0.898, abs=5e-4)


def test_consistent_model_matches_paper_inertia_but_not_its_gravity_or_coriolis():
    rng = np.random.default_rng(1)
    q = rng.uniform(-2, 2, size=(100, 2))
    qdd = rng.uniform(-3, 3, size=(100, 2))
    zero = np.zeros_like(q)
    paper_inertial = paper_torques(q, zero, qdd) - paper_torques(q, zero, zero)
    np.testing.assert_allclose(inverse_dynamics(ROBOT, q, zero, qdd), paper_inertial, atol=1e-2)
    # At rest the physical model has no torque; the paper's Eq. 6-7 does (gravity).
    assert np.all(inverse_dynamics(ROBOT, q, zero, zero) == 0)
    assert np.max(np.abs(paper_torques(q, zero, zero))) > 10


def test_energy_of_a_constant_torque_ramp_matches_closed_form():
    # Joint 1 accelerates uniformly: qd = a t on [0, T]; tau = M11(q2 fixed) a (no Coriolis
    # with qd2 = 0 and q2 = const). Energy = integral tau qd dt = M11 a^2 T^2 / 2.
    a, duration = 0.8, 1.5
    t = np.linspace(0, duration, 20001)
    q2 = 0.7
    q = np.stack([0.5 * a * t**2, np.full_like(t, q2)], axis=1)
    qd = np.stack([a * t, np.zeros_like(t)], axis=1)
    qdd = np.stack([np.full_like(t, a), np.zeros_like(t)], axis=1)
    tau = inverse_dynamics(ROBOT, q, qd, qdd)
    m11 = 7.872 * 0.35**2 + 4.277 * (0.35**2 + 0.30**2 + 2 * 0.35 * 0.30 * math.cos(q2))
    expected = 0.5 * m11 * a**2 * duration**2
    assert mechanical_energy_j(t, tau, qd) == pytest.approx(expected, rel=1e-6)
    # Joint 2 torque times zero velocity adds nothing, despite being non-zero.
    assert np.max(np.abs(tau[:, 1])) > 0.1


def test_energy_counts_braking_as_work_and_converts_to_kwh():
    # qd = sin(t) on [0, pi] for joint 2 alone with theta1 fixed: tau2 = m2 l2^2 qdd.
    t = np.linspace(0, math.pi, 40001)
    w = np.sin(t)
    qd = np.stack([np.zeros_like(t), w], axis=1)
    qdd = np.stack([np.zeros_like(t), np.cos(t)], axis=1)
    q = np.stack([np.zeros_like(t), 1 - np.cos(t)], axis=1)
    tau = np.stack([np.zeros_like(t), 4.277 * 0.09 * np.cos(t)], axis=1)
    # |cos t sin t| integrates to 1 on [0, pi].
    expected = 4.277 * 0.09 * 1.0
    energy = mechanical_energy_j(t, tau, qd)
    assert energy == pytest.approx(expected, rel=1e-6)
    assert energy / J_PER_KWH == pytest.approx(expected / 3.6e6, rel=1e-6)
    del q, qdd


def test_energy_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="shape"):
        mechanical_energy_j([0.0, 1.0, 2.0], np.zeros((2, 2)), np.zeros((2, 2)))
