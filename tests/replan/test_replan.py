"""Replanning from a moving state, on cases whose answer is known.

The plane (version 1, the default scenario) and the whole arm (version 2, the arm among a
post), each planned once, then a changed cell: an obstacle dropped across the rest of the path
(continued, around it), beside it (unchanged), a wall shut around the goal just ahead of the
moving arm (stopped), the same too close to stop (unavoidable, naming when, the body and the
obstacle), a tall and a low solid across the whole arm's path (around it, over it).

Every executed motion is checked here without the planner's code: the tool point or every body
against the obstacles sampled every half millisecond (shapely, or the robot's exact body
distances), the rates by finite differences of the sampled positions, the junction's state from
both sides.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity

from optimization.app.bench.arm import independent_clearance
from optimization.export.source import read_result
from optimization.replan import Outcome, replan
from optimization.replan.motions import state_at
from scara import Scara
from scara.kinematics import tip_points
from tests.replan.conftest import read, ring, with_obstacles
from tpp.load import parse_scenario
from tpp.problem.scenario3d import Scenario3D

ROBOT = Scara()
DT = 5e-4

#: An obstacle on the default motion's path at t = 1.2 s (its tool point there, rounded).
ACROSS = {"type": "circle", "center": [0.3467, 0.2289], "radius": 0.015, "id": "box_new"}
BESIDE = {"type": "circle", "center": [0.1, 0.55], "radius": 0.02, "id": "aside"}
#: A wall 6 cm around the default goal: no path reaches it.
SHUT = ring(0.42, 0.33, 0.06)
#: The arm_post motion's tool tip at t = 1.3 s (rounded).
POST_TIP = [0.343, 0.3486]


def _tool(q: np.ndarray) -> np.ndarray:
    """The tool point of joint rows ``q``, from the link lengths alone."""
    a, b = q[:, 0], q[:, 0] + q[:, 1]
    return np.column_stack(
        [
            ROBOT.l1_m * np.cos(a) + ROBOT.l2_m * np.cos(b),
            ROBOT.l1_m * np.sin(a) + ROBOT.l2_m * np.sin(b),
        ]
    )


def _shape(o: dict) -> shapely.Geometry:
    if o["type"] == "circle":
        return shapely.Point(o["center"]).buffer(o["radius"], quad_segs=256)
    if o["type"] == "rectangle":
        (cx, cy), (w, h) = o["center"], o["size"]
        box = shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        return shapely.affinity.rotate(box, o.get("angle", 0.0), origin=(cx, cy), use_radians=True)
    return shapely.Polygon(o["vertices"])


def _plane_clearance(scenario: dict, motion, t0: float) -> float:
    """The tool point's smallest distance to any obstacle minus the margin, from ``t0`` on,
    sampled every ``DT`` (a circle by its exact distance, other shapes by shapely)."""
    t = np.arange(t0, motion.duration_s, DT)
    p = _tool(motion.evaluate(t)[0])
    best = math.inf
    for o in scenario["obstacles"]:
        if o["type"] == "circle":
            d = np.hypot(p[:, 0] - o["center"][0], p[:, 1] - o["center"][1]) - o["radius"]
        else:
            d = shapely.distance(_shape(o), shapely.points(p))
        best = min(best, float(np.min(d)))
    return best - scenario["safety_margin"]


def _rates_hold(motion, limits, t0: float) -> None:
    """Velocity and acceleration by central differences of the sampled positions, and the jerk
    by differences of the accelerations, within the limits (a little slack for the
    differencing), from ``t0`` on."""
    t = np.arange(t0, motion.duration_s, DT)
    q = motion.evaluate(t)[0]
    v = (q[2:] - q[:-2]) / (2 * DT)
    a = (q[2:] - 2 * q[1:-1] + q[:-2]) / DT**2
    assert np.all(np.abs(v) <= limits.velocity * (1 + 1e-3))
    assert np.all(np.abs(a) <= limits.acceleration * (1 + 1e-2))
    # The jerk from the analytic acceleration's differences: a jump in acceleration anywhere
    # (where two pieces join) would show as a jerk far over the limit.
    qdd = motion.evaluate(t)[2]
    assert np.all(np.abs(np.diff(qdd, axis=0)) / DT <= limits.jerk * (1 + 1e-3))


def _continuous_at(motion, old, limits, t: float) -> None:
    """Position, velocity and acceleration on both sides of ``t`` within what the next
    derivative's limit allows over the gap, and equal to the old motion's there."""
    eps = 1e-7
    left = [x[0] for x in motion.evaluate(np.array([t - eps]))[:3]]
    right = [x[0] for x in motion.evaluate(np.array([t + eps]))[:3]]
    rates = (limits.velocity, limits.acceleration, limits.jerk)
    for a, b, c, rate in zip(left, right, state_at(old, t), rates, strict=True):
        assert np.all(np.abs(a - b) <= 2 * eps * rate * (1 + 1e-6) + 1e-12)
        assert np.all(np.abs(a - c) <= eps * rate * (1 + 1e-6) + 1e-12)


def _case(planned, name: str, *extra: dict, at: float):
    doc = read(planned[name])
    scenario = with_obstacles(doc, *extra)
    answer = replan(doc, parse_scenario(scenario), at)
    return doc, scenario, answer


def test_an_obstacle_across_the_rest_of_the_path_is_gone_around(planned):
    doc, scenario, answer = _case(planned, "default", ACROSS, at=0.2)
    old = read_result(doc).pieces[0].reference
    assert answer.outcome is Outcome.CONTINUED and answer.reached_goal
    assert answer.junction_s == pytest.approx(0.25)
    motion = answer.motion
    assert answer.certificate.ok
    _continuous_at(motion, old, read_result(doc).pieces[0].limits, answer.junction_s)
    # Until the junction, the old motion exactly.
    t = np.linspace(0.0, answer.junction_s, 50)
    assert np.array_equal(motion.evaluate(t)[0], old.evaluate(t)[0])
    assert _plane_clearance(scenario, motion, 0.2) >= -1e-6
    # The old motion went through it.
    assert _plane_clearance(scenario, old, 0.2) < -0.02
    # It ends at rest at the goal.
    q, qd, qdd = state_at(motion, motion.duration_s)
    assert np.allclose(_tool(q[None])[0], doc["scenario"]["goal"], atol=1e-6)
    assert np.abs(qd).max() < 1e-9 and np.abs(qdd).max() < 1e-9
    _rates_hold(motion, read_result(doc).pieces[0].limits, 0.0)


def test_an_obstacle_beside_the_path_changes_nothing(planned):
    doc, scenario, answer = _case(planned, "default", BESIDE, at=0.2)
    assert answer.outcome is Outcome.UNCHANGED and answer.reached_goal
    old = read_result(doc).pieces[0].reference
    assert answer.motion.duration_s == old.duration_s
    assert _plane_clearance(scenario, answer.motion, 0.2) >= -1e-6


def test_a_wall_just_ahead_of_the_moving_arm_is_a_certified_stop(planned):
    doc, scenario, answer = _case(planned, "default", *SHUT, at=0.5)
    old = read_result(doc).pieces[0]
    # Fast there: joint 2 over 80 % of its speed limit.
    assert abs(state_at(old.reference, 0.55)[1][1]) > 0.8 * old.limits.velocity[1]
    assert answer.outcome is Outcome.STOPPED and not answer.reached_goal
    assert "no path" in answer.reason
    motion = answer.motion
    assert answer.certificate.ok
    assert motion.duration_s == pytest.approx(answer.stop_s)
    _continuous_at(motion, old.reference, old.limits, answer.junction_s)
    assert _plane_clearance(scenario, motion, 0.5) >= -1e-6
    _rates_hold(motion, old.limits, 0.0)
    q, qd, qdd = state_at(motion, motion.duration_s)
    assert np.abs(qd).max() < 1e-9 and np.abs(qdd).max() < 1e-9
    # Stopped on the old path: the tool point there is on the old motion's tool path.
    path = _tool(old.reference.evaluate(np.arange(0.0, old.duration_s, 1e-4))[0])
    assert np.min(np.linalg.norm(path - _tool(q[None]), axis=1)) < 1e-4


def test_a_wall_too_close_to_stop_is_unavoidable_and_says_where(planned):
    doc, scenario, answer = _case(planned, "default", *SHUT, at=0.8)
    assert answer.outcome is Outcome.UNAVOIDABLE and answer.motion is None
    hit = answer.collision
    assert hit.body == "tool" and hit.obstacle.startswith("wall_")
    assert 0.8 < hit.t_s < read_result(doc).pieces[0].duration_s
    # The old motion itself is inside the margin there.
    old = read_result(doc).pieces[0].reference
    p = _tool(old.evaluate(np.array([hit.t_s]))[0])
    shape = next(_shape(o) for o in scenario["obstacles"] if o.get("id") == hit.obstacle)
    assert shapely.distance(shape, shapely.Point(p[0])) < scenario["safety_margin"] + 1e-3


@pytest.mark.parametrize(("height", "over"), [(0.4, False), (0.09, True)])
def test_the_whole_arm_goes_around_a_tall_solid_and_over_a_low_one(planned, height, over):
    solid = {"type": "circle", "center": POST_TIP, "radius": 0.03, "height": height, "id": "new"}
    doc, scenario, answer = _case(planned, "arm_post", solid, at=0.3)
    old = read_result(doc).pieces[0]
    assert answer.outcome is Outcome.CONTINUED and answer.reached_goal
    assert answer.certificate.ok
    _continuous_at(answer.motion, old.reference, old.limits, answer.junction_s)
    new = parse_scenario(scenario)
    assert isinstance(new, Scenario3D)
    assert independent_clearance(new, answer.motion, ROBOT) >= -1e-6
    assert independent_clearance(new, old.reference, ROBOT) < 0.0
    _rates_hold(answer.motion, old.limits, 0.0)
    tip = tip_points(ROBOT, answer.motion.evaluate(np.arange(0.3, answer.motion.duration_s, DT))[0])
    near = np.hypot(tip[:, 0] - POST_TIP[0], tip[:, 1] - POST_TIP[1]) < 0.03 + 0.005
    if over:  # it passes above the solid, higher than the old motion ever was
        assert near.any() and tip[near, 2].min() >= height + scenario["safety_margin"] - 1e-6
        assert tip[:, 2].max() > 0.1 + 1e-3
    else:  # a tall solid: around it in plan view
        assert not near.any()
