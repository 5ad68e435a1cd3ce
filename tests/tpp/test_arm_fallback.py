"""TPP's "no path" must mean no path (issue 22, first point): in crowded version-2 scenes (tall
solids, 4 and 7 of them, drawn by a sweep where TPP alone said "no path" in about 5 % of them)
the relaxed roadmap loses a connection that the skeleton it was made from has. When its roadmap
joins no pair of end configurations on any grid, TPP now searches the skeletons of the last
grid's layers before it says "no path", and the message says what was tried."""

import json
from pathlib import Path

import pytest

from tpp.core.plan import PlanStatus
from tpp.cspace.layer import RoadmapLayer
from tpp.cspace.planner import plan_arm_path
from tpp.load import parse_scenario

SCENES = sorted((Path(__file__).parent / "scenes").glob("tpp_lost_connection_*.json"))


def _scene(path):
    return parse_scenario(json.loads(path.read_text()))


class _NoPath:
    def path(self):
        return None


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_tpp_finds_the_connection_its_relaxed_roadmap_lost(path, monkeypatch):
    scenario = _scene(path)
    star = plan_arm_path(scenario, "tpp-star")
    found = plan_arm_path(scenario, "tpp")
    assert star.status is PlanStatus.OK and found.status is PlanStatus.OK
    # The precondition: without the skeleton, TPP's roadmap alone finds nothing on any grid.
    monkeypatch.setattr(RoadmapLayer, "_skeleton_graph", lambda self, qs, qg: _NoPath())
    lost = plan_arm_path(scenario, "tpp")
    assert lost.status is PlanStatus.NO_PATH


def test_no_path_says_what_was_tried(monkeypatch):
    scenario = _scene(SCENES[0])
    monkeypatch.setattr(RoadmapLayer, "_skeleton_graph", lambda self, qs, qg: _NoPath())
    got = plan_arm_path(scenario, "tpp")
    assert got.message == (
        "start and goal are not connected in the arm's free space (tried TPP's roadmap on grids "
        "of 2 and 1 degrees, then again with every edge near an obstacle proven, then its "
        "skeleton on the last)"
    )
