"""None needlessly slow (issue 22, third point): TPP's relaxed roadmap can keep a connection only
the long way round, another elbow pair or a detour with more corners, that its skeleton has short.
On ``bench arm`` (200 scenes, seed 2023) four certified motions of TPP took more than 1.5 times
the best of TPP, TPP* and PRM on the same file (the worst 10.05 s against 2.84 s). Where the
skeleton's path is estimated clearly faster (``SKELETON_GAIN``), TPP now takes it. The scenes are
two of those four."""

import json
from pathlib import Path

import pytest

from optimization.arm.pipeline import optimize_arm
from scara import Scara
from tpp.core.plan import PlanStatus
from tpp.cspace import planner
from tpp.cspace.estimate import estimated_time_s
from tpp.cspace.planner import plan_arm_path
from tpp.load import parse_scenario

ROBOT = Scara()
SCENES = sorted((Path(__file__).parent / "scenes").glob("long_way_*.json"))


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_tpp_takes_its_skeletons_short_way_when_clearly_faster(path, monkeypatch):
    scenario = parse_scenario(json.loads(path.read_text()), robot=ROBOT)
    tpp = plan_arm_path(scenario, "tpp", robot=ROBOT)
    star = plan_arm_path(scenario, "tpp-star", robot=ROBOT)
    assert tpp.status is PlanStatus.OK and star.status is PlanStatus.OK
    fast = optimize_arm(scenario, tpp, robot=ROBOT)
    best_peer = optimize_arm(scenario, star, robot=ROBOT)
    assert fast.certificate.ok
    assert fast.duration_s <= 1.5 * best_peer.duration_s
    # The precondition: the roadmap's own path, as before, is the long way round.
    gain = planner.SKELETON_GAIN
    monkeypatch.setattr(planner, "SKELETON_GAIN", float("inf"))
    long_way = plan_arm_path(scenario, "tpp", robot=ROBOT)
    assert estimated_time_s(ROBOT, long_way.q) > gain * estimated_time_s(ROBOT, tpp.q)
    slow = optimize_arm(scenario, long_way, robot=ROBOT)
    assert slow.duration_s > 1.5 * best_peer.duration_s
