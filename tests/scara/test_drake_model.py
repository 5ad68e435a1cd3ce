import numpy as np
import pytest

from scara import Scara, fk, inverse_dynamics
from scara.drake_model import DrakeInverseDynamics, load_plant
from scara.urdf import default_urdf_path, urdf_text

ROBOT = Scara()


@pytest.fixture(scope="module")
def plant():
    return load_plant(ROBOT)


def test_urdf_file_is_the_generated_default():
    assert default_urdf_path().read_text() == urdf_text(ROBOT)


def test_plant_has_three_actuated_joints_with_spec_limits(plant):
    p = plant.plant
    assert p.num_positions() == 3
    assert p.num_actuators() == 3
    np.testing.assert_allclose(p.GetPositionLowerLimits()[:2], ROBOT.q_lower())
    np.testing.assert_allclose(p.GetPositionUpperLimits()[:2], ROBOT.q_upper())
    np.testing.assert_allclose(p.GetPositionUpperLimits()[2], 0.20)
    np.testing.assert_allclose(p.GetEffortUpperLimits()[:2], ROBOT.torque)
    np.testing.assert_allclose(p.GetVelocityUpperLimits()[:2], ROBOT.velocity)


def test_total_mass_is_m1_plus_m2(plant):
    p = plant.plant
    context = p.CreateDefaultContext()
    mass = sum(
        p.get_body(i).get_mass(context) for i in p.GetBodyIndices(p.GetModelInstanceByName("scara"))
    )
    assert mass == pytest.approx(7.872 + 4.277, abs=1e-12)


def test_fk_matches_drake_tool_frame(plant):
    rng = np.random.default_rng(2)
    for q in rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), size=(200, 2)):
        for d3 in (0.0, 0.13):
            p = plant.tool_position(q, d3)
            np.testing.assert_allclose(p[:2], fk(ROBOT, q), atol=1e-12)
            assert p[2] == pytest.approx(ROBOT.d1_m - d3 - 0.04, abs=1e-12)


def test_drake_inverse_dynamics_equals_analytic_model(plant):
    rng = np.random.default_rng(2023)
    idyn = DrakeInverseDynamics(plant)
    q = rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), size=(500, 2))
    qd = rng.uniform(-3, 3, size=(500, 2))
    qdd = rng.uniform(-10, 10, size=(500, 2))
    np.testing.assert_allclose(idyn(q, qd, qdd), inverse_dynamics(ROBOT, q, qd, qdd), atol=1e-6)
    np.testing.assert_allclose(
        idyn(q[0], qd[0], qdd[0]), inverse_dynamics(ROBOT, q[0], qd[0], qdd[0]), atol=1e-6
    )


def test_gravity_exerts_no_torque_on_joints_1_and_2(plant):
    p = plant.plant
    context = p.CreateDefaultContext()
    rng = np.random.default_rng(4)
    for q in rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), size=(50, 2)):
        p.SetPositions(context, [q[0], q[1], 0.1])
        g = p.CalcGravityGeneralizedForces(context)
        np.testing.assert_allclose(g[:2], 0.0, atol=1e-12)
        assert abs(g[2]) > 1.0  # the quill does feel gravity


def test_non_default_robot_builds_from_generated_urdf():
    robot = Scara(l1_m=0.4, m2_kg=3.0)
    idyn = DrakeInverseDynamics(load_plant(robot))
    q, qd, qdd = np.array([0.3, -1.1]), np.array([0.5, 0.2]), np.array([1.0, -2.0])
    np.testing.assert_allclose(idyn(q, qd, qdd), inverse_dynamics(robot, q, qd, qdd), atol=1e-9)


def test_inverse_dynamics_rejects_bad_shapes(plant):
    with pytest.raises(ValueError, match="shape"):
        DrakeInverseDynamics(plant)(np.zeros((3, 2)), np.zeros((2, 2)), np.zeros((3, 2)))
