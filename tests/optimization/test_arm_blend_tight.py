"""The rest-to-rest fallback made rare (issue 22, third point): the planner's polyline with a
corner that can be blended only within a tiny spacing (a 10 mm rise at the start, a 1.6 mm
descent at the goal, beside segments of a radian) gave a path whose speed q'(u) varied a
thousandfold at that corner, toppra's controllable sets broke down there (a NaN bound, then "not
controllable") on every grid, no seed was made, and the motion fell back to the polyline route
that stops at every vertex (15 of the 185 certified motions of ``bench arm``). The same control
points with knots spaced as the control polygon blend; the scenes are two of those 15."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from optimization.arm import blend
from optimization.arm.pipeline import optimize_arm
from optimization.core.limits import JointLimits
from optimization.core.outcome import Route
from scara import Scara
from scara.bodies import body_distances
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.planner import plan_arm_path
from tpp.load import parse_scenario

ROBOT = Scara()
SCENES = sorted((Path(__file__).parent / "scenes").glob("tight_corner_*.json"))


def _planned(path):
    scenario = parse_scenario(json.loads(path.read_text()), robot=ROBOT)
    return scenario, plan_arm_path(scenario, robot=ROBOT)


@pytest.fixture(params=SCENES, ids=[p.stem for p in SCENES])
def scene(request):
    return _planned(request.param)


def test_a_tight_corner_blends_and_the_motion_no_longer_stops_at_it(scene):
    scenario, plan = scene
    got = optimize_arm(scenario, plan, robot=ROBOT)
    assert got.certificate.ok
    assert got.route is Route.KTO_SAMPLED
    stop_at_vertices = optimize_arm(scenario, plan, robot=ROBOT, refine=False)
    assert stop_at_vertices.route is Route.POLYLINE_TOPPRA
    assert got.duration_s < 0.95 * stop_at_vertices.duration_s


def test_without_the_arc_length_knots_it_was_the_polyline_route(scene, monkeypatch):
    # The precondition: the uniform knots alone give no seed here, whatever the grid.
    scenario, plan = scene
    monkeypatch.setattr(
        blend,
        "_chord_knots",
        lambda cp: blend.clamped_uniform_knots(cp.shape[0], blend._RUN, 0.0, cp.shape[0] - 5.0),
    )
    checker = ArmChecker.from_scenario(scenario, ROBOT, 0.0)
    limits = JointLimits.arm(ROBOT, scenario.payload_kg)
    assert blend.blended_seed(checker, ROBOT, limits, plan.q) is None
    assert optimize_arm(scenario, plan, robot=ROBOT).route is Route.POLYLINE_TOPPRA


def test_the_blended_seed_is_free_and_follows_the_polyline_ends(scene):
    # Checked without the planner's bounds: every body's exact distance to every solid along
    # the seed sampled every millisecond, and the seed's ends on the first and last segments.
    scenario, plan = scene
    checker = ArmChecker.from_scenario(scenario, ROBOT, 0.0)
    limits = JointLimits.arm(ROBOT, scenario.payload_kg)
    seed = blend.blended_seed(checker, ROBOT, limits, plan.q)
    assert seed is not None
    t = np.linspace(0.0, seed.duration_s, math.ceil(seed.duration_s / 1e-3) + 1)
    q = seed.evaluate(t)[0]
    dist = body_distances(ROBOT, q, list(prisms_of(scenario)))
    assert min(float(d.min()) for d in dist.values()) >= scenario.safety_margin_m - 1e-9
    np.testing.assert_allclose(q[0], plan.q[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], plan.q[-1], atol=1e-12)
    for end, (a, b) in ((q[1:40], plan.q[:2]), (q[-40:-1], plan.q[-2:][::-1])):
        # Near each end the seed lies on the polyline's end segment.
        u = (b - a) / np.linalg.norm(b - a)
        off = (end - a) - ((end - a) @ u)[:, None] * u
        assert np.abs(off).max() < 1e-9


def test_the_arc_length_knots_and_grid():
    rng = np.random.default_rng(5)
    cp = np.cumsum(rng.uniform(1e-5, 0.3, size=(20, 3)), axis=0)
    knots = blend._chord_knots(cp)
    assert knots.size == cp.shape[0] + blend._RUN
    assert np.all(np.diff(knots) >= 0.0)
    assert np.all(knots[: blend._RUN] == 0.0) and np.all(knots[-blend._RUN :] == knots[-1])
    chords = np.linalg.norm(np.diff(cp, axis=0), axis=1)
    assert knots[-1] == pytest.approx(chords.sum())
    grid = blend._span_grid(knots, 400)
    assert grid[0] == 0.0 and grid[-1] == knots[-1] and np.all(np.diff(grid) > 0.0)
    edges = np.unique(knots)
    counts = np.histogram(grid[:-1], bins=edges)[0]
    assert counts.min() == counts.max() >= 2
