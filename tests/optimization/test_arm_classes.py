"""Every capability of the plane for the whole arm: homotopy classes, the fastest motion and
elbow changes, on scenes with known answers (``tests/arm_scenes.py``).

The references are computed apart from the planner: the tool tip by the arm's forward
kinematics written out, the side a motion passes the post on by the angle its tool tip sweeps
around the post's centre, the quill's clearance from the post by plan-view distances (the post
is taller than any tool-tip height and lower than link 2 by more than the margin), and the other
bodies' clearances by :func:`scara.bodies.body_distances`.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from optimization.arm.objective import fastest_arm_motion
from optimization.arm.pipeline import optimize_arm
from optimization.cycle.legs import plan_leg
from optimization.cycle.plan import plan_cycle
from optimization.result import result_document
from optimization.solve import solve
from scara import Scara
from scara.bodies import MOVING_BODIES, body_distances
from tests.arm_scenes import (
    POST,
    cycle_flip,
    low_block,
    no_straight_arm,
    only_elbow_change,
    post_between,
)
from tpp import PlanStatus, plan, plan_path
from tpp.cspace.checker import prisms_of
from tpp.generate.arm import random_scenarios3d
from tpp.load import parse_scenario

ROBOT = Scara()
QUILL_R = 0.015
MARGIN = 0.02
#: Joint-space step of the dense samples on a joint polyline [rad].
STEP_RAD = math.radians(0.1)


def tip_xy(q):
    t1, t12 = q[:, 0], q[:, 0] + q[:, 1]
    return np.column_stack(
        [0.35 * np.cos(t1) + 0.3 * np.cos(t12), 0.35 * np.sin(t1) + 0.3 * np.sin(t12)]
    )


def dense(q):
    """Samples every :data:`STEP_RAD` (at most) along the joint polyline ``q`` ``(N, k)``."""
    rows = [q[:1]]
    for a, b in itertools.pairwise(q):
        n = max(1, math.ceil(float(np.max(np.abs(b[:2] - a[:2]))) / STEP_RAD))
        rows.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(rows)


def swept_deg(xy, center):
    """The angle the plan-view path ``xy`` sweeps around ``center`` (counter-clockwise > 0)."""
    v = xy - np.asarray(center)
    ang = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    return math.degrees(ang[-1] - ang[0])


def quill_clearance(q):
    """The quill's smallest plan-view clearance from the post over the joint polyline [m]."""
    d = np.linalg.norm(tip_xy(dense(q)) - np.asarray(POST["center"]), axis=1)
    return float(d.min()) - POST["radius"] - QUILL_R


@pytest.fixture(scope="module")
def post_scene():
    return parse_scenario(post_between(start_elbow=1, goal_elbow=1))


@pytest.fixture(scope="module")
def post_classes(post_scene):
    return plan(post_scene, alternatives=5, robot=ROBOT)


def test_the_post_has_a_class_on_each_side_and_both_are_found_free(post_scene, post_classes):
    alts = post_classes.alternatives
    assert sorted(str(a.signature) for a in alts) == ["post:L", "post:R"]
    assert all(a.elbows == (1, 1) for a in alts)
    np.testing.assert_array_equal(alts[0].q, post_classes.q)  # the returned motion first
    for a in alts:
        swept = swept_deg(tip_xy(dense(a.q)), POST["center"])
        # The post on the tool's left: the path goes around it counter-clockwise.
        assert (swept > 0) == (str(a.signature) == "post:L"), (a.signature, swept)
        assert 0 < abs(swept) < 360
        assert quill_clearance(a.q) >= MARGIN - 1e-6
        distances = body_distances(ROBOT, dense(a.q), prisms_of(post_scene))
        for body in MOVING_BODIES:
            assert float(distances[body].min()) >= MARGIN - 1e-9, body
        # The tool tip's path in plan view ends where it should.
        np.testing.assert_allclose(
            tip_xy(a.q[[0, -1]]), [post_scene.start[:2], post_scene.goal[:2]], atol=1e-9
        )


def test_objective_time_picks_the_faster_side_and_is_never_slower(post_scene, post_classes):
    fastest = fastest_arm_motion(post_scene, post_classes, robot=ROBOT)
    certified = {str(c.path.signature): c.certified_s for c in fastest.candidates}
    assert set(certified) == {"post:L", "post:R"} and None not in certified.values()
    # Each side timed apart by the pipeline: the chosen one is the faster.
    apart = {
        str(a.signature): optimize_arm(post_scene, post_classes.with_class(a), robot=ROBOT)
        for a in post_classes.alternatives
    }
    assert {k: v.duration_s for k, v in apart.items()} == certified
    faster = min(apart, key=lambda k: apart[k].duration_s)
    assert str(fastest.chosen.path.signature) == faster
    assert fastest.optimized.duration_s == min(certified.values())
    assert fastest.optimized.certificate.ok
    length = optimize_arm(post_scene, plan(post_scene, robot=ROBOT), robot=ROBOT)
    assert fastest.optimized.duration_s <= length.duration_s
    # The certified motion itself keeps the quill off the post.
    t = np.linspace(0.0, fastest.optimized.duration_s, 4001)
    q = fastest.optimized.certified_motion.evaluate(t)[0]
    d = np.linalg.norm(tip_xy(q) - np.asarray(POST["center"]), axis=1)
    assert float(d.min()) - POST["radius"] - QUILL_R >= MARGIN - 1e-6


def test_solve_with_objective_time_lists_what_it_weighed():
    scenario = parse_scenario(post_between())
    timed = solve(scenario, objective="time", robot=ROBOT)
    length = solve(scenario, robot=ROBOT)
    assert timed.duration_s <= length.duration_s
    doc = result_document(timed, robot=ROBOT)
    assert doc["parameters"]["objective"] == "time"
    alts = doc["alternatives"]
    assert sum(a["chosen"] for a in alts) == 1 and alts[0]["default"]
    keys = {(a["signature"], tuple(a["elbows"])) for a in alts}
    assert len(keys) == len(alts)  # pairwise distinct classes
    assert {a["signature"] for a in alts} == {"post:L", "post:R"}
    chosen = next(a for a in alts if a["chosen"])
    assert chosen["certified_duration"] == min(
        a["certified_duration"] for a in alts if a["certified_duration"] is not None
    )
    assert doc["path"]["signature"] == chosen["signature"]
    assert doc["path"]["q"] == chosen["q"]
    json.dumps(doc, allow_nan=False)


@pytest.mark.parametrize(
    ("required", "sides", "side"), [("post:R", None, -1), (None, {"post": "left"}, 1)]
)
def test_a_class_or_a_side_is_kept(post_scene, required, sides, side):
    got = plan(post_scene, required=required, sides=sides, robot=ROBOT)
    assert len(got.alternatives) == 1
    assert np.sign(swept_deg(tip_xy(dense(got.q)), POST["center"])) == side
    assert quill_clearance(got.q) >= MARGIN - 1e-6


def test_bad_class_options_name_what_is_wrong(post_scene):
    with pytest.raises(ValueError, match="expected L, R"):
        plan(post_scene, required="post:X", robot=ROBOT)
    with pytest.raises(ValueError, match="no obstacle 'pillar'"):
        plan(post_scene, sides={"pillar": "left"}, robot=ROBOT)
    with pytest.raises(ValueError, match="the side must be left or right"):
        plan(post_scene, sides={"post": "up"}, robot=ROBOT)
    with pytest.raises(ValueError, match="paper"):
        plan(post_scene, waypoints="paper", robot=ROBOT)
    # A solid that the traverse passes over is no hole there: no side to pass it on.
    block = low_block(0.04)
    with pytest.raises(ValueError, match=r"^at z = 0\.2000 m: the tool tip passes over #0"):
        plan(block, sides={"#0": "left"}, layers=[0.2], robot=ROBOT)
    assert plan(block, sides={"#0": "left"}, robot=ROBOT).tip_z_m < 0.04 + MARGIN


def test_raw_waypoints_are_the_roadmap_path(post_scene):
    raw = plan(post_scene, waypoints="raw", robot=ROBOT)
    short = plan(post_scene, robot=ROBOT)
    assert raw.q.shape[0] > short.q.shape[0]
    assert quill_clearance(raw.q) >= MARGIN - 1e-6
    np.testing.assert_allclose(raw.q[[0, -1]], short.q[[0, -1]])


def test_only_an_elbow_change_reaches_the_goal():
    scenario = parse_scenario(only_elbow_change())
    planned = plan(scenario, robot=ROBOT)
    assert planned.elbows == (1, -1)
    solved = solve(scenario, robot=ROBOT)
    assert solved.outcome.certificate.ok
    t = np.linspace(0.0, solved.outcome.duration_s, 2001)
    q = solved.outcome.certified_motion.evaluate(t)[0]
    assert q[0, 1] > 0 > q[-1, 1]  # through theta2 = 0
    np.testing.assert_allclose(
        tip_xy(q[[0, -1]]), [scenario.start[:2], scenario.goal[:2]], atol=1e-6
    )
    # Kept on one branch, the goal is not a free configuration: bad input.
    same = only_elbow_change() | {"start_elbow": 1, "goal_elbow": 1}
    with pytest.raises(ValueError, match=r"^goal: .*beyond the joint limits"):
        parse_scenario(same)


def test_differing_elbows_change_branch_on_the_way():
    scenario = parse_scenario(post_between(start_elbow=1, goal_elbow=-1))
    assert scenario.elbow is None
    planned = plan(scenario, robot=ROBOT)
    assert planned.elbows == (1, -1)
    solved = solve(scenario, robot=ROBOT)
    q = solved.outcome.certified_motion.evaluate(np.linspace(0.0, solved.outcome.duration_s, 2001))[
        0
    ]
    assert q[0, 1] > 0 > q[-1, 1]
    d = np.linalg.norm(tip_xy(q) - np.asarray(POST["center"]), axis=1)
    assert float(d.min()) - POST["radius"] - QUILL_R >= MARGIN - 1e-6


def test_a_branch_change_that_no_free_way_allows_is_no_path():
    free = parse_scenario(no_straight_arm())
    assert plan_path(free, robot=ROBOT).ok
    blocked = parse_scenario(no_straight_arm() | {"start_elbow": 1, "goal_elbow": -1})
    got = plan_path(blocked, robot=ROBOT)
    assert got.status is PlanStatus.NO_PATH
    assert "different elbow branches" in got.message and "theta2 = 0" in got.message


def test_a_cycle_leg_changes_branch_when_that_is_faster():
    scenario = parse_scenario(cycle_flip())
    result = plan_cycle(scenario, robot=ROBOT)
    (lm,) = result.legs
    assert lm.plan.elbows == (1, -1)
    assert lm.optimized.certificate.ok
    (leg,) = scenario.cycle.legs()
    kept = plan_leg(scenario, leg, start_elbow=1, goal_elbow=None, robot=ROBOT, change_elbow=False)
    assert kept.plan.elbows == (1, 1)
    assert lm.duration_s < kept.duration_s
    q = lm.optimized.motion.evaluate(np.linspace(0.0, lm.duration_s, 2001))[0]
    assert q[0, 1] > 0 > q[-1, 1]


def test_a_closed_cycle_keeps_a_change_of_branch_only_when_the_cycle_is_faster():
    scenario = parse_scenario(cycle_flip(closed=True))
    result = plan_cycle(scenario, robot=ROBOT)
    first, last = result.legs
    assert last.plan.elbows[1] == first.plan.elbows[0] == 1
    legs = scenario.cycle.legs()
    kept = [
        plan_leg(
            scenario, legs[0], start_elbow=1, goal_elbow=None, robot=ROBOT, change_elbow=False
        ),
    ]
    kept.append(
        plan_leg(
            scenario,
            legs[1],
            start_elbow=kept[0].end_elbow,
            goal_elbow=1,
            robot=ROBOT,
            change_elbow=False,
        )
    )
    assert result.cycle_time_s <= sum(lm.duration_s for lm in kept) + 1e-12


@pytest.mark.parametrize("index", range(6))
def test_alternatives_of_generated_scenes_are_distinct_free_and_honestly_signed(index):
    scenario = random_scenarios3d(6, 2023)[index]
    one = plan_path(scenario, robot=ROBOT)
    if not one.ok:
        pytest.skip("no path")
    many = plan_path(scenario, alternatives=3, robot=ROBOT)
    assert many.ok and 1 <= len(many.alternatives) <= 3
    np.testing.assert_array_equal(many.q, one.q)  # the default motion first, unchanged
    keys = [(str(a.signature), a.elbows) for a in many.alternatives]
    assert len(set(keys)) == len(keys)
    assert [a.estimated_s for a in many.alternatives[1:]] == sorted(
        a.estimated_s for a in many.alternatives[1:]
    )
    prisms = prisms_of(scenario)
    for a in many.alternatives:
        samples = dense(a.q)
        distances = body_distances(ROBOT, samples, prisms) if prisms else {}
        for body, d in distances.items():
            assert float(d.min()) >= scenario.safety_margin_m - 1e-6, (body, a.signature)
        # Each hole's side, read from the tool tip's path apart from the planner.
        sig = a.signature
        holes = many.holes if a.tip_z_m == many.tip_z_m else None
        if holes is not None:
            for name, point in zip(holes.names, holes.points, strict=True):
                swept = swept_deg(tip_xy(samples), point)
                assert (sig.side_of(name) == "left") == (swept > 0), (name, swept)
        assert a.elbows == (int(np.sign(a.q[0, 1])), int(np.sign(a.q[-1, 1])))


def _cli(argv, capsys):
    from optimization.app.cli import main

    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize(
    ("scene", "options", "status", "text"),
    [
        (post_between(), ["--class", "post:Q"], 2, "--class: "),
        (post_between(), ["--pass", "pillar:left"], 2, "no obstacle 'pillar'"),
        (post_between(), ["--waypoints", "paper"], 2, "--waypoints: paper"),
        (no_straight_arm() | {"start_elbow": 1, "goal_elbow": -1}, [], 3, "theta2 = 0"),
        (cycle_flip(), ["--class", "-"], 2, "--class: not available for cycles"),
        (cycle_flip(), ["--waypoints", "raw"], 2, "--waypoints: not available for cycles"),
    ],
)
def test_the_command_line_refuses_or_answers_no_path_in_one_line(
    scene, options, status, text, tmp_path, capsys
):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(scene))
    out = tmp_path / "r.json"
    got, _, err = _cli(
        ["plan", path, "--no-optimize" if status == 3 else "--quiet", "--out", out, *options],
        capsys,
    )
    assert got == status
    assert err.count("\n") == 1 and text in err, err
    assert not out.exists()


def test_the_command_line_lists_the_arm_classes(tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(post_between(start_elbow=1, goal_elbow=1)))
    out = tmp_path / "r.json"
    status, printed, _ = _cli(
        ["plan", path, "--alternatives", "3", "--no-optimize", "--out", out], capsys
    )
    assert status == 0
    doc = json.loads(out.read_text())
    assert doc["parameters"]["alternatives"] == 3
    assert sorted(a["signature"] for a in doc["alternatives"]) == ["post:L", "post:R"]
    assert doc["path"]["signature"] == doc["alternatives"][0]["signature"]
    assert "class 1: post:" in printed
