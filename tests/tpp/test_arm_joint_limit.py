"""No false "no path" with the start near joint 1's limit (issue 22, first point): crowded
version-2 scenes (8 to 11 tall solids) whose start configuration is 1 to 8 degrees from joint 1's
limit, where the grid's cells at the limit are cut off and the roadmap must leave along it. TPP
must find a path wherever TPP* does, and where it says "no path", the bench's optimistic search
(a finer grid that errs the other way) must agree."""

import math

import numpy as np
import pytest

from optimization.app.bench.arm import no_path_confirmed
from scara import Scara, fk
from tpp.core.plan import PlanStatus
from tpp.cspace.planner import plan_arm_path
from tpp.errors import ScenarioError
from tpp.generate.arm import random_layout3d
from tpp.load import parse_scenario
from tpp.paper import TABLE3_MAP, TABLE3_MARGIN_M
from tpp.problem.scenario3d import Scenario3D

ROBOT = Scara()


def _scenes(seed: int, count: int) -> list[Scenario3D]:
    rng = np.random.default_rng(seed)
    w, h = TABLE3_MAP.size
    out: list[Scenario3D] = []
    while len(out) < count:
        two = random_layout3d(rng, ROBOT, (0.25, 0.5)) + random_layout3d(rng, ROBOT, (0.25, 0.5))
        obstacles = two[: int(rng.integers(8, 12))]
        sign, away = float(rng.choice([-1.0, 1.0])), float(rng.uniform(1.0, 8.0))
        q = np.radians([sign * (150.0 - away), rng.uniform(-140.0, 140.0)])
        x, y = (float(v) for v in fk(ROBOT, q))
        goal = (float(rng.uniform(0, w)), float(rng.uniform(0, h)))
        if not (0 <= x <= w and 0 <= y <= h) or math.dist(goal, (x, y)) < 0.2:
            continue
        z = round(float(rng.uniform(0.05, 0.22)), 4)
        scene = Scenario3D(
            map=TABLE3_MAP,
            safety_margin_m=TABLE3_MARGIN_M,
            start=(round(x, 4), round(y, 4), z),
            goal=(round(goal[0], 4), round(goal[1], 4), z),
            obstacles=obstacles,
            start_elbow=1 if q[1] >= 0 else -1,
        )
        try:
            parsed = parse_scenario(scene.to_json(), robot=ROBOT)
        except ScenarioError:
            continue
        assert isinstance(parsed, Scenario3D)
        out.append(parsed)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("scene", _scenes(22, 24), ids=lambda s: f"start-{s.start}")
def test_no_false_no_path_with_the_start_near_joint_1s_limit(scene):
    tpp = plan_arm_path(scene, "tpp", robot=ROBOT)
    if tpp.status is PlanStatus.OK:
        return
    star = plan_arm_path(scene, "tpp-star", robot=ROBOT)
    assert star.status is not PlanStatus.OK, "TPP* found a path TPP missed"
    assert no_path_confirmed(scene, ROBOT)
