"""Replanning a pick-and-place cycle under way: the current leg from the arm's state (its
vertical approach kept), the later legs the change touches planned again, and a change known
while the arm rests at a station. Checked without the planner's code, as in test_replan."""

from __future__ import annotations

import numpy as np
import pytest

from optimization.app.bench.arm import independent_clearance
from optimization.core.motion import Window
from optimization.export.source import read_result
from optimization.replan import Outcome, replan
from optimization.replan.document import replan_document
from optimization.replan.motions import state_at
from scara import Scara
from scara.kinematics import tip_points
from tests.replan.conftest import read, with_obstacles
from tests.replan.test_replan import _continuous_at, _rates_hold
from tpp.load import parse_scenario

ROBOT = Scara()
#: A tall post where both legs of the standard cycle pass (their traverse near its end).
POST = {"type": "circle", "center": [0.334, 0.496], "radius": 0.01, "height": 0.3, "id": "post"}


def _leg_scenario(new, index):
    return new.leg_scenario(new.cycle.legs()[index], None, None)


def test_the_current_leg_goes_around_and_the_next_leg_is_planned_again(cycle):
    doc = read(cycle)
    new = parse_scenario(with_obstacles(doc, POST))
    answer = replan(doc, new, 0.3)
    old = read_result(doc)
    assert answer.outcome is Outcome.CONTINUED and answer.reached_goal
    assert answer.leg == 0 and [a.index for a in answer.legs] == [0, 1]
    first, second = answer.legs
    leg = new.cycle.legs()[0]
    _continuous_at(first.motion, old.pieces[0].reference, old.pieces[0].limits, 0.35)
    # From t = 0.3 on, clear of the post and every limit held; it ends at rest on the station.
    for motion, start, index in ((first.motion, 0.3, 0), (second.motion, 0.0, 1)):
        rest = Window(motion, start, motion.duration_s)
        assert independent_clearance(_leg_scenario(new, index), rest, ROBOT) >= -1e-6
        _rates_hold(motion, old.pieces[index].limits, start)
    q, qd, qdd = state_at(first.motion, first.motion.duration_s)
    assert np.allclose(tip_points(ROBOT, q[None])[0], leg.end.point, atol=1e-6)
    assert np.abs(qd).max() < 1e-9 and np.abs(qdd).max() < 1e-9
    # Straight down over the last approach_m.
    t = np.arange(0.0, first.motion.duration_s, 5e-4)
    tip = tip_points(ROBOT, first.motion.evaluate(t)[0])
    low = tip[:, 2] <= leg.end.point[2] + leg.approach_m
    tail = np.nonzero(~low)[0][-1] + 1
    assert np.max(np.hypot(*(tip[tail:, :2] - np.array(leg.end.point[:2])).T)) < 1e-6
    # The next leg starts where this one ends.
    assert np.allclose(state_at(second.motion, 0.0)[0], q, atol=1e-9)
    # The written cycle: its time is its legs and rests, and the export's reading certifies it.
    written = replan_document(answer, doc)
    moving = sum(leg["trajectory"]["duration"] for leg in written["legs"])
    rests = sum(leg["dwell_s"] for leg in written["legs"])
    assert written["cycle_time_s"] == pytest.approx(moving + rests)
    assert written["replan"]["leg"] == 0 and written["replan"]["legs_replanned"] == [0, 1]
    source = read_result(written)
    assert all(source.certificate(p, p.reference).ok for p in source.pieces)


#: A post that only the way back (place to pick) meets.
BACK = {"type": "circle", "center": [0.34, 0.42], "radius": 0.015, "height": 0.3, "id": "back"}


def test_a_change_known_at_rest_replans_the_legs_it_touches_only(cycle):
    doc = read(cycle)
    new = parse_scenario(with_obstacles(doc, BACK))
    old = read_result(doc)
    at = old.pieces[0].duration_s + 0.05  # resting at "place"
    answer = replan(doc, new, at)
    assert answer.leg is None and answer.motion is None
    assert answer.outcome is Outcome.CONTINUED and answer.reached_goal
    assert [a.index for a in answer.legs] == [1]
    (second,) = answer.legs
    assert independent_clearance(_leg_scenario(new, 1), second.motion, ROBOT) >= -1e-6
    assert np.allclose(state_at(second.motion, 0.0)[0], old.pieces[1].reference.q[0], atol=1e-9)


def test_at_rest_with_no_way_on_from_the_station_it_stays_stopped(cycle):
    """The post blocks "place" on the branch the arm rests on there: the next leg has no path
    on it, and the arm stays at rest (an honest answer, not a crash)."""
    doc = read(cycle)
    new = parse_scenario(with_obstacles(doc, POST))
    at = read_result(doc).pieces[0].duration_s + 0.05
    answer = replan(doc, new, at)
    assert answer.outcome is Outcome.STOPPED and not answer.reached_goal
    assert "from place to pick: no path" in answer.reason


def test_the_command_line_replans_a_cycle_at_rest(cycle, tmp_path, capsys):
    import json

    from optimization.app.cli import main

    doc = read(cycle)
    cell = tmp_path / "cell.json"
    cell.write_text(json.dumps(with_obstacles(doc, BACK)))
    out = tmp_path / "new.json"
    at = str(read_result(doc).pieces[0].duration_s + 0.05)
    assert main(["replan", str(cycle), str(cell), "--at", at, "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    written = json.loads(out.read_text())
    assert summary["outcome"] == "continued" and summary["leg"] is None
    assert summary["legs_replanned"] == [1]
    assert summary["duration"] == pytest.approx(written["cycle_time_s"])
