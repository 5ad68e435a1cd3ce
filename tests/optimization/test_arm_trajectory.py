"""Three-joint trajectories of the whole arm: timing, the certificate, the pipeline, the result."""

import itertools
import json
import math

import numpy as np
import pytest

from optimization.arm.checks import arm_certificate
from optimization.arm.pipeline import optimize_arm
from optimization.core.bounds import effort_rate_bound
from optimization.core.limits import JointLimits
from optimization.core.motion import ScaledMotion, SplineMotion
from optimization.core.outcome import Route
from optimization.core.timing import polyline_motion, time_line
from scara import Scara, ik
from scara.bodies import body_distances
from scara.dynamics import STANDARD_GRAVITY_M_S2, inverse_dynamics_v2
from tests.arm_scenes import column_under_link2, low_block
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.planner import plan_arm_path

ROBOT = Scara()


def _certify(scenario, motion, payload=0.0):
    limits = JointLimits.arm(ROBOT, payload)
    q0 = motion.evaluate(np.zeros(1))[0][0]
    q1 = motion.evaluate(np.array([motion.duration_s]))[0][0]
    return arm_certificate(motion, scenario, robot=ROBOT, limits=limits, start=q0, goal=q1)


def test_the_effort_rate_bound_holds_on_random_motions():
    rng = np.random.default_rng(3)
    for _ in range(20):
        cp = rng.uniform([-1, -1, 0.0], [1, 1, 0.2], size=(9, 3))
        motion = SplineMotion.from_control_points(cp, 5, float(rng.uniform(0.5, 3.0)))
        t = np.linspace(0.0, motion.duration_s, 20001)
        q, qd, qdd, qddd = motion.evaluate(t)
        payload = float(rng.uniform(0.0, 2.0))
        tau = inverse_dynamics_v2(ROBOT, q, qd, qdd, payload_kg=payload)
        # Central differences average the rate over two steps: compare with the bound's
        # largest value over the same steps.
        rate = np.abs(np.gradient(tau, t, axis=0))[1:-1]
        bound = effort_rate_bound(ROBOT, payload, np.abs(qd), np.abs(qdd), np.abs(qddd))
        window = np.maximum(np.maximum(bound[:-2], bound[1:-1]), bound[2:])
        assert np.all(rate <= window * (1 + 1e-6) + 1e-9)
        assert np.any(rate > 0.5 * window)  # and it is not loose everywhere


def test_a_timed_segment_keeps_every_limit_and_holds_the_quill_against_gravity():
    limits = JointLimits.arm(ROBOT, 1.5)
    motion = time_line(ROBOT, limits, [0.1, 1.0, 0.15], [0.1, 1.0, 0.0])
    t = np.linspace(0.0, motion.duration_s, 5001)
    q, qd, qdd, qddd = motion.evaluate(t)
    assert np.all(np.abs(qd) <= limits.velocity * (1 + 1e-6))
    assert np.all(np.abs(qdd) <= limits.acceleration * (1 + 1e-6))
    assert np.all(np.abs(qddd) <= limits.jerk * (1 + 1e-3))
    f3 = inverse_dynamics_v2(ROBOT, q, qd, qdd, payload_kg=1.5)[:, 2]
    held = -(ROBOT.m3_kg + 1.5) * STANDARD_GRAVITY_M_S2
    assert f3[0] == pytest.approx(held) and f3[-1] == pytest.approx(held)
    assert motion.duration_s > 0.15 / ROBOT.d3_velocity  # it cannot beat the speed limit


def test_the_certificate_refuses_a_motion_through_an_obstacle():
    s = column_under_link2()
    limits = JointLimits.arm(ROBOT)
    qs, qg = (np.r_[ik(ROBOT, p[:2], elbow=1), 0.12] for p in (s.start, s.goal))
    cert = _certify(s, time_line(ROBOT, limits, qs, qg))
    assert not cert.ok
    assert cert.group("clearance_m")["link2"] < 0.0
    assert any("link2" in r for r in cert.failures)


def test_the_certificate_refuses_a_motion_run_too_fast():
    s = low_block(0.04)
    plan = plan_arm_path(s)
    motion = polyline_motion(ROBOT, JointLimits.arm(ROBOT), plan.q)
    assert _certify(s, motion).ok
    fast = _certify(s, ScaledMotion(motion, 0.8))
    assert not fast.ok
    assert any(
        "velocity" in r or "jerk" in r or "torque" in r or "force" in r for r in fast.failures
    )


@pytest.mark.parametrize("height", [0.04, 0.19])
def test_over_or_around_is_the_faster_certified_motion(height):
    s = low_block(height)
    chosen = plan_arm_path(s)
    other_z = 0.05 if chosen.tip_z_m > 0.05 + 1e-9 else height + 0.0201
    other = plan_arm_path(s, layers=[other_z])
    fast = optimize_arm(s, chosen, refine=False)
    slow = optimize_arm(s, other, refine=False)
    assert fast.certificate.ok and slow.certificate.ok
    assert fast.duration_s < slow.duration_s
    assert (chosen.tip_z_m > 0.05 + 1e-9) == (height < 0.1)  # over the low one only


def test_the_written_trajectory_keeps_every_body_clear_between_samples_too():
    s = column_under_link2()
    plan = plan_arm_path(s)
    result = optimize_arm(s, plan, refine=False)
    assert result.certificate.ok
    t = np.linspace(0.0, result.duration_s, 40001)  # 50x denser than the certificate
    q = result.motion.evaluate(t)[0]
    dist = body_distances(ROBOT, q, list(prisms_of(s)))
    for name, bound in result.certificate.group("clearance_m").items():
        truth = float(dist[name].min()) - s.safety_margin_m
        assert bound <= truth + 1e-9  # the certificate's bound is a lower bound
        assert truth - bound < 2e-3
        assert truth >= 0.0


def test_the_refined_motion_is_certified_and_faster_than_the_polyline():
    s = low_block(0.19)
    plan = plan_arm_path(s)
    result = optimize_arm(s, plan)  # real Drake KTO with SNOPT, seeded by the blended polyline
    polyline = optimize_arm(s, plan, refine=False)
    assert result.certificate.ok
    assert result.route is Route.KTO_SAMPLED
    assert result.solver is not None and result.solver.name == "SNOPT"
    assert result.duration_s < 0.9 * polyline.duration_s  # no stop at the vertices


def test_the_box_corridor_is_free_and_kto_keeps_its_control_points_in_it():
    from optimization.arm.boxes import box_chain
    from optimization.arm.refine import refine_in_boxes

    s = column_under_link2()
    plan = plan_arm_path(s)
    checker = ArmChecker.from_scenario(s, ROBOT, 0.0)
    corridor = box_chain(checker, plan.q)
    assert corridor is not None
    rng = np.random.default_rng(5)
    prisms = list(prisms_of(s))
    for box in corridor.boxes:  # every configuration in a box is free (exact distances)
        q = rng.uniform(box.lo, box.hi, size=(400, 3))
        q = np.vstack([q, box.lo, box.hi, [box.lo[0], box.hi[1], box.hi[2]]])
        dist = body_distances(ROBOT, q, prisms)
        assert min(float(d.min()) for d in dist.values()) >= s.safety_margin_m
    guide = corridor.guide  # each guide segment lies in one box
    for a, b in itertools.pairwise(guide):
        assert any(box.contains(np.vstack([a, b])).all() for box in corridor.boxes)
    refined = refine_in_boxes(s, plan, robot=ROBOT, limits=JointLimits.arm(ROBOT))
    assert refined.motion is not None
    cp = refined.motion.control_points
    inside = [any(box.contains(c[None], tol=1e-6)[0] for box in corridor.boxes) for c in cp]
    assert all(inside)  # the convex hull of each span lies in a proven-free box


def test_the_cli_writes_a_version_2_result(tmp_path, capsys):
    from optimization.app.cli import main

    scen = tmp_path / "arm.json"
    scen.write_text(json.dumps(low_block(0.04).to_json()))
    out = tmp_path / "r.json"
    assert main(["plan", str(scen), "--out", str(out), "--quiet"]) == 0
    doc = json.loads(out.read_text())
    assert doc["version"] == 2
    assert np.shape(doc["path"]["points"])[1] == 3 and np.shape(doc["path"]["q"])[1] == 3
    traj = doc["trajectory"]
    for key in ("q", "qd", "qdd", "qddd", "tau", "ee"):
        assert np.shape(traj[key])[1] == 3
    assert all(len(v) == 3 for v in doc["limits"].values())
    cert = doc["optimization"]["certificate"]
    assert set(cert["clearance_m"]) == {"link1", "link2", "quill"}
    assert min(cert["clearance_m"].values()) >= 0.0
    np.testing.assert_allclose(traj["ee"][0], low_block(0.04).start, atol=1e-9)
    assert traj["t"][-1] == pytest.approx(traj["duration"])
    # Deterministic: the same input gives the same file, timings aside.
    again = tmp_path / "r2.json"
    assert main(["plan", str(scen), "--out", str(again), "--quiet"]) == 0
    second = json.loads(again.read_text())
    for d in (doc, second):
        d.pop("timing")
        d["metrics"].pop("compute_time_s")
        d["optimization"]["solver"].pop("solve_time_s", None)
    assert doc == second


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d["obstacles"][0].pop("height"), "obstacles[0].height"),
        (lambda d: d["obstacles"][0].update(height=-0.1), "obstacles[0].height"),
        (lambda d: d.update(start=[0.5, 0.15, 0.3]), "start[2]"),
        (lambda d: d.update(start=[0.5, 0.15]), "start"),
        (lambda d: d.update(payload_kg=9.0), "payload_kg"),
        (lambda d: d.update(map_image_height=0.1), "map_image_height"),
        (
            lambda d: d["obstacles"].append(
                {"type": "circle", "center": [0.05, 0.05], "radius": 0.02, "height": 0.1}
            ),
            "obstacles[1]",
        ),
        (lambda d: d.update(goal=[0.37, 0.37, 0.05]), "goal"),
    ],
)
def test_bad_version_2_input_is_one_line_naming_the_field(tmp_path, capsys, change, field):
    from optimization.app.cli import main

    doc = low_block(0.1).to_json()
    change(doc)
    scen = tmp_path / "bad.json"
    scen.write_text(json.dumps(doc))
    out = tmp_path / "r.json"
    assert main(["plan", str(scen), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {field}")
    assert not out.exists()


def test_no_path_for_the_arm_is_exit_3(tmp_path, capsys):
    from optimization.app.cli import main

    doc = low_block(0.1).to_json()
    # A wall across the workspace, too tall to pass over and beyond the links' reach to pass.
    doc["obstacles"] = [
        {
            "type": "rectangle",
            "center": [0.45, 0.45],
            "size": [0.05, 0.9],
            "angle": -math.pi / 4,
            "height": 0.5,
        }
    ]
    scen = tmp_path / "wall.json"
    scen.write_text(json.dumps(doc))
    assert main(["plan", str(scen), "--no-optimize"]) == 3
    assert capsys.readouterr().err.startswith("error: no path")


def test_a_motion_that_rests_with_the_quill_fully_up_is_certified():
    """d3 = 0 is joint 3's limit: the bound between samples must not call it a breach (it did
    for this generated scenario, whose traverse runs with the quill fully up)."""
    from tpp.generate.arm import random_scenarios3d

    s = random_scenarios3d(145, 2023)[144]
    plan = plan_arm_path(s)
    assert plan.tip_z_m == pytest.approx(0.22)
    result = optimize_arm(s, plan, refine=False)
    assert result.certificate.ok
    q = result.motion.evaluate(np.linspace(0.0, result.duration_s, 20001))[0]
    assert q[:, 2].min() >= -1e-9
