"""The whole arm in configuration space: the free predicate, its segment proofs, the planner."""

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scara import Scara, ik_path
from scara.bodies import MOVING_BODIES, body_distances
from tests.arm_scenes import column_under_link2, low_block, tall_under_link1
from tpp import plan
from tpp.core.plan import PlanStatus
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.estimate import estimated_time_s
from tpp.cspace.planner import layers_of, plan_arm_path
from tpp.cspace.space import arm_space
from tpp.generate.arm import random_scenarios3d

ROBOT = Scara()


@pytest.fixture(scope="module")
def scenes():
    return random_scenarios3d(12, 11)


def _free_dense(scenario, q, step=2e-4):
    """Independently of the checker: the bodies' exact distances (no planning buffer) at points
    ``step`` apart along the joint polyline ``q`` (N, 3); returns the smallest clearance per
    body and whether the tool tip stayed over the map."""
    pieces = []
    for a, b in itertools.pairwise(q):
        k = max(2, math.ceil(np.abs(b - a).max() / step) + 1)
        pieces.append(a + np.outer(np.linspace(0.0, 1.0, k), b - a))
    dense = np.vstack(pieces)
    dist = body_distances(ROBOT, dense, list(prisms_of(scenario)))
    clear = {n: float(dist[n].min(initial=np.inf)) - scenario.safety_margin_m for n in dist}
    return clear


@pytest.mark.parametrize("points", ["random", "grid"])
def test_rooms_are_the_exact_clearances_near_the_margin(scenes, points):
    rng = np.random.default_rng(0)
    grid = arm_space(scenes[0], ROBOT, 0.1).grid.centers().reshape(-1, 2)
    for s in scenes[:4]:
        checker = ArmChecker.from_scenario(s, ROBOT, 0.1)
        if points == "grid":  # rows share theta1 (link 1 is computed once per value)
            q = grid[rng.choice(grid.shape[0], 4000, replace=False)]
        else:
            q = rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), size=(2000, 2))
        rooms = checker.rooms(q)
        full = np.column_stack([q, np.full(q.shape[0], 0.1)])
        exact = body_distances(ROBOT, full, list(checker.prisms))
        for k, name in enumerate(MOVING_BODIES):
            mask = checker.relevant[name]
            truth = exact[name][:, mask].min(axis=1, initial=np.inf) - s.safety_margin_m - 1e-5
            near = truth < 0.04
            np.testing.assert_allclose(rooms[near, k], truth[near], atol=1e-12)
            assert np.all(rooms[:, k] <= truth + 1e-12)  # a lower bound everywhere


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_a_segment_proven_free_is_free_at_every_point(seed):
    """Segments the checker proves free, checked densely with the exact distances."""
    s = random_scenarios3d(1, seed)[0]
    rng = np.random.default_rng(seed)
    d3 = float(rng.uniform(0.0, 0.2))
    checker = ArmChecker.from_scenario(s, ROBOT, d3)
    a = rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), size=(60, 2))
    b = a + rng.normal(0.0, 0.3, size=a.shape)
    ok = checker.segments_free(a, b)
    for qa, qb in zip(a[ok], b[ok], strict=True):
        q = np.array([[*qa, d3], [*qb, d3]])
        clear = _free_dense(s, q)
        assert min(clear.values()) >= -1e-9
        assert np.all(q[:, :2] >= ROBOT.q_lower()) and np.all(q[:, :2] <= ROBOT.q_upper())


def test_a_segment_through_an_obstacle_is_refused():
    s = column_under_link2()
    checker = ArmChecker.from_scenario(s, ROBOT, 0.12)
    qs = ik_path(ROBOT, np.array([s.start[:2]]), elbow=1)[0]
    qg = ik_path(ROBOT, np.array([s.goal[:2]]), elbow=1)[0]
    assert checker.points_free(np.array([qs]))[0]
    assert not checker.segments_free(qs[None], qg[None])[0]  # link 2 sweeps over the column


def test_the_grid_is_conservative(scenes):
    s = scenes[0]
    space = arm_space(s, ROBOT, 0.1)
    nodes = space.node_xy[space.free]  # the cell centres, or a bridge cell's free point
    checker = ArmChecker.from_scenario(s, ROBOT, 0.1)
    assert np.all(checker.rooms(nodes) >= 0.0)


def test_a_fixed_elbow_holds_at_every_quill_position():
    s = dataclasses.replace(column_under_link2(), start_elbow=-1, goal_elbow=-1)
    q = np.array([[0.75, 1.2], [0.75, -1.2]])  # both free when the elbow is not fixed
    free = ArmChecker.from_scenario(column_under_link2(), ROBOT, 0.12)
    for d3 in (0.0, 0.1, 0.2):
        assert free.at(d3).points_free(q).all()
        checker = ArmChecker.from_scenario(s, ROBOT, 0.12).at(d3)
        assert checker.elbow == -1
        assert list(checker.points_free(q)) == [False, True]


def test_layers_are_the_ends_height_the_tops_that_can_be_cleared_and_the_top():
    s = low_block(0.08)
    assert layers_of(s, ROBOT) == pytest.approx([0.05, 0.08 + 0.02 + 1e-4, 0.22])


def test_a_low_block_is_passed_over_and_a_tall_one_gone_around():
    low = plan_arm_path(low_block(0.04))
    tall = plan_arm_path(low_block(0.19))
    assert low.tip_z_m == pytest.approx(0.0601)  # over: the tip clears the top by the margin
    assert tall.tip_z_m == pytest.approx(0.05)  # around, at the ends' height
    for result in (low, tall):
        clear = _free_dense(low_block(0.04 if result is low else 0.19), result.q)
        assert min(clear.values()) >= 0.0


def test_the_tool_point_answer_hits_link_2_and_the_arm_answer_does_not():
    s = column_under_link2()
    tool_only = plan(s.plan_view())  # version 1: the tool point among the plan-view shapes
    for elbow in (1, -1):
        q = ik_path(ROBOT, tool_only.points, elbow=elbow)
        q3 = np.column_stack([q, np.full(q.shape[0], 0.12)])
        assert _free_dense(s, q3)["link2"] < 0.0
    arm = plan_arm_path(s)
    assert arm.status is PlanStatus.OK
    clear = _free_dense(s, arm.q)
    assert clear["link2"] >= 0.0 and min(clear.values()) >= 0.0


def test_a_post_under_link_1_forces_the_other_elbow():
    s = tall_under_link1()
    arm = plan_arm_path(s)
    assert arm.elbows == (1, 1)
    assert min(_free_dense(s, arm.q).values()) >= 0.0
    # The other branch's sweep meets the post.
    q = ik_path(ROBOT, np.array([s.start[:2], s.goal[:2]]), elbow=-1)
    q3 = np.column_stack([q, np.full(2, 0.12)])
    assert _free_dense(s, q3)["link1"] < 0.0
    free = plan_arm_path(tall_under_link1(with_post=False))
    assert free.status is PlanStatus.OK


def test_plans_are_free_deterministic_and_join_the_ends(scenes):
    for s in scenes:
        a, b = plan_arm_path(s), plan_arm_path(s)
        assert a.status is b.status
        if a.status is not PlanStatus.OK:
            continue
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_allclose(a.points[0], s.start, atol=1e-9)
        np.testing.assert_allclose(a.points[-1], s.goal, atol=1e-9)
        assert min(_free_dense(s, a.q).values()) >= 0.0
        assert a.length >= math.dist(s.start, s.goal) - 1e-9


def test_the_estimate_grows_with_every_joint_move():
    q = np.array([[0.0, 1.0, 0.1], [0.5, 1.0, 0.1]])
    longer = np.array([[0.0, 1.0, 0.1], [1.0, 1.0, 0.1]])
    lifted = np.array([[0.0, 1.0, 0.1], [0.0, 1.0, 0.0], [0.5, 1.0, 0.0]])
    assert estimated_time_s(ROBOT, q) < estimated_time_s(ROBOT, longer)
    assert estimated_time_s(ROBOT, q) < estimated_time_s(ROBOT, lifted)


@pytest.mark.parametrize("name", ["arm_low_block", "arm_tall_block", "arm_column", "arm_post"])
def test_the_version_2_example_scenarios_load_and_plan(name):
    from pathlib import Path

    from tpp import load_scenario
    from tpp.problem.scenario3d import Scenario3D

    path = Path(__file__).parents[2] / "examples" / "scenarios" / f"{name}.json"
    scenario = load_scenario(path)
    assert isinstance(scenario, Scenario3D)
    result = plan_arm_path(scenario)
    assert result.status is PlanStatus.OK
    assert min(_free_dense(scenario, result.q).values()) >= 0.0
