import dataclasses

import numpy as np
import pytest

from optimization.core.limits import JointLimits
from optimization.core.motion import PathMotion, ScaledMotion, TimeLaw, sample_times
from optimization.core.paths import LinePath
from optimization.core.timing import rescale, smoothed_law, time_optimal
from optimization.plane.checks import plane_certificate
from optimization.plane.corridor import DiskCorridor
from scara import Scara, fk, inverse_dynamics
from scara.drake_model import cached_drake_model
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import MapSpec, Rectangle, Scenario
from tpp.tolerances import RATE_RTOL

ROBOT = Scara()
START, GOAL = (0.15, 0.15), (0.42, 0.33)


def scenario(obstacles=(), goal=GOAL):
    return Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=0.04,
        start=START,
        goal=goal,
        obstacles=tuple(obstacles),
    )


@pytest.fixture(scope="module")
def line_motion():
    """The straight line start -> goal, smoothed toppra, rescaled to the binding limit."""
    path = LinePath(robot=ROBOT, a=START, b=GOAL, elbow=1)
    opt = time_optimal(path, ROBOT, inverse_dynamics_fn=cached_drake_model(ROBOT).inverse_dynamics)
    motion, _ = rescale(PathMotion(path, smoothed_law(opt)), ROBOT, JointLimits.plane(ROBOT))
    return motion


def test_a_feasible_motion_passes_with_its_margins(line_motion):
    cert = plane_certificate(line_motion, scenario(), robot=ROBOT)
    assert cert.ok, cert.failures
    assert cert.failures == () and cert.failed_checks == ()
    assert cert.num_samples == sample_times(line_motion.duration_s, 1e-3).size
    m = cert.margins
    binding = min(m["velocity"], m["acceleration"], m["jerk"], m["effort"])
    assert 0.0 <= binding < 1e-3  # rescaled to just under the binding limit
    assert m["clearance_m"] == np.inf  # no obstacles
    assert m["map_m"] > 0 and m["reach_m"] > 0
    assert m["endpoint_m"] < 1e-9 and m["rest"] < 1e-9
    assert set(m) >= {"velocity", "effort", "clearance_m", "map_m", "reach_m", "joint_position_rad"}


def test_certified_torque_is_the_analytic_torque(line_motion):
    cert = plane_certificate(line_motion, scenario(), robot=ROBOT)
    t = sample_times(line_motion.duration_s, 1e-3)
    q, qd, qdd, _ = line_motion.evaluate(t)
    tau = inverse_dynamics(ROBOT, q, qd, qdd)
    expected = 1.0 - np.max(np.abs(tau) / np.asarray(ROBOT.torque))
    assert cert.margins["effort"] == pytest.approx(expected, abs=1e-9)


def test_a_faster_run_of_the_same_path_fails_the_rate_limits_without_raising(line_motion):
    fast = ScaledMotion(line_motion, 0.7)
    cert = plane_certificate(fast, scenario(), robot=ROBOT)
    assert not cert.ok
    assert {"velocity", "acceleration", "jerk", "effort"} & set(cert.failed_checks)
    assert all("joint" in f for f in cert.failures)
    m = cert.margins
    assert min(m["velocity"], m["acceleration"], m["jerk"], m["effort"]) < -RATE_RTOL


def test_a_tighter_robot_fails_only_on_the_torque(line_motion):
    weak = dataclasses.replace(ROBOT, torque=(0.05, 0.02))
    cert = plane_certificate(line_motion, scenario(), robot=weak)
    assert "effort" in cert.failed_checks
    assert any(f.startswith("torque of joint") for f in cert.failures)
    assert "velocity" not in cert.failed_checks


def test_an_obstacle_between_two_samples_is_caught():
    # A fast pass over a 2 mm strip across the line: the sample points straddle it at dt = 50 ms.
    path = LinePath(robot=ROBOT, a=START, b=GOAL, elbow=1)
    law = TimeLaw.from_profile([0.0, 0.05, 0.25, 0.3], [0.0, 1.2, 1.2, 0.0], path.length_m)
    motion = PathMotion(path, law)
    heading = float(np.arctan2(GOAL[1] - START[1], GOAL[0] - START[0]))
    # Between the middle sample (t = 0.3 s, the midpoint by symmetry) and the next one.
    centre = np.add(START, GOAL) / 2 + 0.012 * np.array([np.cos(heading), np.sin(heading)])
    strip = Rectangle((float(centre[0]), float(centre[1])), (0.002, 0.3), angle_rad=heading)
    scn = dataclasses.replace(scenario([strip]), safety_margin_m=1e-4)
    t = sample_times(motion.duration_s, 0.05)
    field = ObstacleField.from_scenario(scn)
    sampled = field.distance(fk(ROBOT, motion.evaluate(t)[0]))
    assert sampled.min() > scn.safety_margin_m  # every sample looks clear...
    cert = plane_certificate(motion, scn, robot=ROBOT, dt_s=0.05)
    assert "clearance" in cert.failed_checks  # ...but the motion crosses the strip


def test_wrong_goal_and_leaving_the_corridor_are_reported(line_motion):
    cert = plane_certificate(line_motion, scenario(goal=(0.40, 0.33)), robot=ROBOT)
    assert "endpoint" in cert.failed_checks
    tiny = DiskCorridor(
        centers=np.array([START]),
        radii=np.array([0.01]),
        path_params_m=np.zeros(1),
        path_points=np.array([START]),
        epsilon_m=5e-4,
    )
    cert = plane_certificate(line_motion, scenario(), robot=ROBOT, corridor=tiny)
    assert "corridor" in cert.failed_checks
    assert cert.margins["corridor_m"] < -0.1


def test_an_absurdly_long_motion_is_refused_without_sampling(line_motion):
    cert = plane_certificate(ScaledMotion(line_motion, 1e9), scenario(), robot=ROBOT)
    assert not cert.ok
    assert cert.failed_checks == ("duration",)
