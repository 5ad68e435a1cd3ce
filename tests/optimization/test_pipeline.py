import dataclasses
import json
import math

import numpy as np
import pytest

import optimization.plane.pipeline as pipeline
import optimization.plane.run_state as run_state
from optimization import Status, optimize
from optimization.core.limits import JointLimits
from optimization.core.motion import sample_times
from optimization.core.samples import sample_trajectory, trajectory_metrics
from optimization.errors import CertificationError
from optimization.plane.checks import plane_certificate
from optimization.plane.refine import RefineResult, RefineStatus
from optimization.result.plane import optimization_json, trajectory_json
from scara import J_PER_KWH, Scara, mechanical_energy_j
from scara.drake_model import cached_drake_model
from tests.optimization.cases import (
    EXAMPLE_PATHS,
    channel_scenario,
    gap_scenario,
)
from tpp import plan
from tpp.errors import TppError
from tpp.generate.plane import random_scenarios
from tpp.plane.geometry import ObstacleField

ROBOT = Scara()
TOL_REL = 1e-9  # on rate limits
TOL_M = 1e-6  # on geometry and end points


CASE_NAMES = ["example-roomy", "example-taut", "random-7", "random-2023"]


@pytest.fixture(scope="module")
def results(case):
    return {name: optimize(*case(name)) for name in CASE_NAMES}


def assert_valid(result, scenario, robot=ROBOT, *, corridor=True):
    """Every spec limit, checked independently on 1 ms samples with Drake torques."""
    assert result.ok and result.certificate is not None and result.certificate.ok
    traj = sample_trajectory(
        result.motion,
        robot,
        JointLimits.plane(robot),
        dt_s=1e-3,
        efforts_fn=cached_drake_model(robot).inverse_dynamics,
    )
    for x, lim in (
        (traj.qd, robot.velocity),
        (traj.qdd, robot.acceleration),
        (traj.qddd, robot.jerk),
        (traj.tau, robot.torque),
    ):
        assert np.all(np.abs(x) <= np.asarray(lim) * (1 + TOL_REL))
    assert np.all(traj.q >= robot.q_lower()) and np.all(traj.q <= robot.q_upper())
    # Start and goal, at rest.
    np.testing.assert_allclose(traj.ee[0], scenario.start, rtol=0, atol=TOL_M)
    np.testing.assert_allclose(traj.ee[-1], scenario.goal, rtol=0, atol=TOL_M)
    for x in (traj.qd, traj.qdd):
        np.testing.assert_allclose(x[[0, -1]], 0.0, rtol=0, atol=1e-9)
    # True shapes, map, reach.
    field = ObstacleField.from_scenario(scenario)
    assert field.distance(traj.ee).min() >= scenario.safety_margin_m - TOL_M
    assert np.all(traj.ee >= -TOL_M) and np.all(traj.ee <= 0.6 + TOL_M)
    rho = np.hypot(traj.ee[:, 0], traj.ee[:, 1])
    assert rho.min() >= robot.r_min_m - TOL_M and rho.max() <= robot.r_max_m + TOL_M
    if corridor:
        depth = result.corridor.depth(traj.ee) + result.corridor.epsilon_m
        assert depth.min() >= -TOL_M
    return traj


@pytest.mark.parametrize("name", CASE_NAMES)
def test_the_trajectory_obeys_every_limit_at_1ms(case, results, name):
    scenario, _ = case(name)
    res = results[name]
    assert res.status is Status.OPTIMIZED, res.detail
    assert res.route == "kto"
    assert_valid(res, scenario)
    assert res.solver is not None and res.solver.name == "SNOPT" and res.solver.order == 5
    assert res.reference_duration_s > 0
    assert 0.7 < res.duration_ratio < 1.6


@pytest.mark.parametrize("name", CASE_NAMES)
def test_the_trajectory_block_follows_the_spec(results, name):
    res = results[name]
    block = trajectory_json(res)
    assert set(block) >= {"dt", "duration", "t", "q", "qd", "qdd", "qddd", "tau", "ee"}
    t = np.asarray(block["t"])
    np.testing.assert_array_equal(t, sample_times(res.duration_s, 0.01))
    assert block["dt"] == 0.01 and t[-1] == block["duration"] == res.duration_s
    assert 0 < t[-1] - t[-2] <= 0.01
    for key in ("q", "qd", "qdd", "qddd", "tau", "ee"):
        assert np.asarray(block[key]).shape == (t.size, 2)
    assert res.limits.to_json() == ROBOT.limits_dict()
    json.dumps(optimization_json(res), allow_nan=False)
    json.dumps(block, allow_nan=False)
    times = res.times
    assert 0.0 < times.optimize + times.parameterize <= times.total


def test_same_inputs_give_bit_identical_output(case, results):
    scenario, path = case("example-taut")
    again = optimize(scenario, path)
    first = results["example-taut"]
    for key in ("t", "q", "qd", "qdd", "qddd", "tau", "ee"):
        np.testing.assert_array_equal(
            getattr(again.trajectory, key), getattr(first.trajectory, key)
        )
    assert optimization_json(again) == optimization_json(first)


def test_a_tighter_torque_limit_makes_the_motion_slower_not_infeasible(case, results):
    scenario, path = case("example-roomy")
    weak = dataclasses.replace(ROBOT, torque=(0.5, 0.2))
    res = optimize(scenario, path, robot=weak)
    assert_valid(res, scenario, weak)
    assert res.duration_s > 1.2 * results["example-roomy"].duration_s
    assert res.certificate.margins["effort"] < 1e-3  # torque now binds
    assert res.limits.to_json()["torque"] == [0.5, 0.2]


def test_a_thin_corridor_falls_back_to_the_polyline():
    scenario, path = gap_scenario(6e-4)
    res = optimize(scenario, path)
    assert res.status is Status.FALLBACK_TOPPRA
    assert res.route == "polyline_toppra"
    assert "corridor too thin" in res.detail
    assert_valid(res, scenario, corridor=False)
    assert res.solver is None
    # A detour around the disks exists but is slower than this one straight segment.
    assert res.detour is None


def test_a_neck_too_thin_for_a_corridor_is_bypassed_when_that_is_faster(monkeypatch):
    # Generated scenario 20 of seed 2023: the shortest path squeezes between an obstacle and
    # the inner reach circle through a neck 0.5 mm wide, too thin for a corridor disk.
    scenario = random_scenarios(21, 2023)[20]
    path = plan(scenario).points
    res = optimize(scenario, path)
    assert res.detour is not None and res.status is Status.OPTIMIZED, res.detail
    assert_valid(res, scenario)
    assert 1.0 <= res.duration_ratio <= 1.6
    # The detour keeps the wider margin it was planned with, along its whole polyline.
    field = ObstacleField.from_scenario(scenario)
    extra = res.detour.extra_margin_m
    assert field.polyline_distance(res.detour.points) >= scenario.safety_margin_m + extra - 1e-9
    summary = optimization_json(res)
    assert summary["detour"]["points"] == res.detour.points.tolist()
    json.dumps(summary, allow_nan=False)
    # Without the detour, the only certified motion follows the polyline, stopping at every
    # vertex: slower.
    monkeypatch.setattr(pipeline, "_around_neck", lambda run, iterations: None)
    slow = optimize(scenario, path)
    assert slow.route == "polyline_toppra" and slow.detour is None
    assert res.duration_s < slow.duration_s


def test_a_taut_path_through_a_narrow_channel_is_refined_not_stopped_at_every_vertex():
    scenario = channel_scenario(0.004)
    path = plan(scenario).points
    res = optimize(scenario, path)
    assert res.status is Status.OPTIMIZED, res.detail
    assert_valid(res, scenario)
    # Following the polyline with a stop at every vertex was 1.72 times the optimum here.
    assert 1.0 <= res.duration_ratio <= 1.6


def test_an_impossible_torque_limit_raises_and_never_returns_a_trajectory(case):
    scenario, path = case("example-roomy")
    feeble = dataclasses.replace(ROBOT, torque=(1e-12, 1e-12))
    with pytest.raises(CertificationError, match="toppra") as info:
        optimize(scenario, path, robot=feeble)
    assert isinstance(info.value, TppError)
    res = optimize(scenario, path, robot=feeble, raise_on_failure=False)
    assert res.status is Status.FAILED and not res.ok
    assert res.trajectory is None and res.motion is None
    assert math.isnan(res.duration_s)
    with pytest.raises(CertificationError):
        trajectory_json(res)
    json.dumps(optimization_json(res), allow_nan=False)


def test_a_very_low_torque_limit_is_refused_by_duration_not_timed_for_hours(case):
    scenario, path = case("example-roomy")
    feeble = dataclasses.replace(ROBOT, torque=(1e-3, 1e-3))
    res = optimize(scenario, path, robot=feeble, raise_on_failure=False)
    assert res.status is Status.FAILED
    assert "max_duration_s" in res.detail


def test_an_optimiser_failure_falls_back_to_smoothed_toppra(case, monkeypatch):
    def failing_refine(corridor, guess, samples, model, *, num_control_points, **kw):
        return RefineResult(RefineStatus.FAILED, None, "SNOPT", "mocked", 0.0, num_control_points)

    monkeypatch.setattr(pipeline, "refine", failing_refine)
    scenario, path = case("example-roomy")
    res = optimize(scenario, path)
    assert res.status is Status.FALLBACK_TOPPRA
    assert res.route == "corridor_toppra"
    assert res.solver is not None and res.solver.attempts == 2
    assert_valid(res, scenario)


def test_one_major_iteration_still_gives_a_certified_trajectory(case):
    scenario, path = case("example-taut")
    res = optimize(scenario, path, max_iterations=1)
    assert res.ok
    assert_valid(res, scenario, corridor=res.route != "polyline_toppra")


def test_when_nothing_certifies_it_raises(case, monkeypatch):
    real = plane_certificate

    def always_failing(motion, scenario, **kw):
        cert = real(motion, scenario, **kw)
        return dataclasses.replace(cert, ok=False, failures=("mocked",), failed_checks=("map",))

    monkeypatch.setattr(run_state, "plane_certificate", always_failing)
    scenario, path = case("example-roomy")
    with pytest.raises(CertificationError, match="mocked"):
        optimize(scenario, path)
    res = optimize(scenario, path, raise_on_failure=False)
    assert res.status is Status.FAILED and res.trajectory is None
    assert res.certificate is not None and not res.certificate.ok


def test_metrics_of_the_trajectory(results):
    res = results["example-roomy"]
    traj = res.trajectory
    m = trajectory_metrics(traj)
    assert set(m) == {
        "distance_m",
        "points",
        "max_jerk_deg_s3",
        "accel_std_deg_s2",
        "energy_j",
        "energy_kwh",
    }
    assert m["points"] == traj.num_samples
    assert m["energy_j"] == mechanical_energy_j(traj.t, traj.tau, traj.qd) > 0
    assert m["energy_kwh"] == pytest.approx(m["energy_j"] / J_PER_KWH)
    assert 0 < m["max_jerk_deg_s3"] <= 500.0 * (1 + 1e-9)
    assert m["accel_std_deg_s2"] == pytest.approx(np.degrees(np.std(traj.qdd)))
    length = np.sum(np.linalg.norm(np.diff(EXAMPLE_PATHS["roomy"], axis=0), axis=1))
    assert 0.9 * length < m["distance_m"] < 1.2 * length
    assert trajectory_json(res)["metrics"]["energy_j"] == m["energy_j"]


def test_a_path_that_misses_the_start_is_rejected(case):
    scenario, path = case("example-roomy")
    with pytest.raises(ValueError, match="start"):
        optimize(scenario, path + np.array([0.01, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        optimize(scenario, path[:1])


def test_the_input_path_is_not_modified(case, results):
    scenario, path = case("example-taut")
    assert np.array_equal(path, EXAMPLE_PATHS["taut"])  # the module-scoped runs left it alone
    copy = path.copy()
    optimize(scenario, copy, max_iterations=5)
    np.testing.assert_array_equal(copy, path)


def test_follow_polyline_stops_at_every_vertex_and_is_slower_than_optimize(case, results):
    scenario, path = case("example-roomy")
    slow = pipeline.follow_polyline(scenario, path)
    assert slow.route == "polyline_toppra" and slow.certificate.ok
    traj = assert_valid(slow, scenario, corridor=False)
    # At rest at each interior vertex: the tool speed vanishes where the tool passes it.
    speed = np.linalg.norm(np.diff(traj.ee, axis=0), axis=1) / np.diff(traj.t)
    for vertex in path[1:-1]:
        k = int(np.argmin(np.linalg.norm(traj.ee - vertex, axis=1)))
        assert np.linalg.norm(traj.ee[k] - vertex) < 1e-6 and speed[max(k - 1, 0)] < 1e-3
    assert slow.duration_s > results["example-roomy"].duration_s
