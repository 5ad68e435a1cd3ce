"""The ``"cycle"`` of version-2 scenario files (pick and place): reading, refusing, generating."""

import copy
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tpp.errors import ScenarioError
from tpp.generate.cycle import (
    LOW_HEIGHT_RANGE_M,
    MIN_STATION_DISTANCE_M,
    random_cycle_scenario,
    random_cycle_scenarios,
)
from tpp.load import dump_scenario, load_scenario, parse_scenario
from tpp.problem.cycle import Cycle, CycleScenario, Station
from tpp.problem.scenario3d import Scenario3D

#: A valid cycle: pick with 1 kg, an inspection that keeps it, place that puts it down.
GOOD: dict[str, Any] = {
    "version": 2,
    "name": "cell",
    "map": {"size": [0.7, 0.7], "resolution": 0.01},
    "safety_margin": 0.02,
    "obstacles": [
        {
            "type": "rectangle",
            "center": [0.45, 0.45],
            "size": [0.08, 0.05],
            "height": 0.04,
            "id": "block",
        }
    ],
    "cycle": {
        "stations": [
            {"id": "pick", "point": [0.30, 0.25, 0.05], "payload_after_kg": 1.0, "dwell_s": 0.1},
            {"id": "inspect", "point": [0.55, 0.25, 0.10], "dwell_s": 0.05},
            {"id": "place", "point": [0.30, 0.555, 0.05], "payload_after_kg": 0.0, "dwell_s": 0.2},
        ],
        "depart_m": 0.025,
        "approach_m": 0.02,
        "lift_m": 0.025,
    },
}

_DELETE = object()


def doc(changes: dict[tuple[str | int, ...], Any] | None = None) -> dict[str, Any]:
    """``GOOD`` with ``changes``: key path -> new value (``_DELETE`` drops the key)."""
    obj = copy.deepcopy(GOOD)
    for keys, value in (changes or {}).items():
        parent: Any = obj
        for key in keys[:-1]:
            parent = parent[key]
        if value is _DELETE:
            del parent[keys[-1]]
        else:
            parent[keys[-1]] = value
    return obj


def error_of(obj: Any) -> str:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(obj)
    message = str(info.value)
    assert "\n" not in message and "\r" not in message, message
    return message


def polar(r: float, deg: float, z: float) -> list[float]:
    a = math.radians(deg)
    return [round(r * math.cos(a), 6), round(r * math.sin(a), 6), z]


def post_cell(start_elbow: int | None = None, first: int = 0) -> dict[str, Any]:
    """A station at radius 0.5 m, 85 deg, whose elbow -1 puts link 1 over a tall post (0.42 m,
    above link 1's bottom); the station is ``stations[first]``."""
    stations = [{"id": "a", "point": polar(0.5, 85.0, 0.1)}, {"id": "b", "point": [0.5, 0.05, 0.1]}]
    if first:
        stations.reverse()
    out: dict[str, Any] = {
        "version": 2,
        "map": {"size": [0.7, 0.7], "resolution": 0.01},
        "safety_margin": 0.02,
        "obstacles": [
            {
                "type": "circle",
                "center": polar(0.25, 121.0, 0.0)[:2],
                "radius": 0.03,
                "height": 0.42,
                "id": "post",
            }
        ],
        "cycle": {"stations": stations},
    }
    if start_elbow is not None:
        out["start_elbow"] = start_elbow
    return out


# A good file ------------------------------------------------------------------------------------
def test_a_good_cycle_file_parses_to_its_values():
    s = parse_scenario(doc())
    assert isinstance(s, Scenario3D)
    assert s.cycle == Cycle(
        stations=(
            Station("pick", (0.30, 0.25, 0.05), dwell_s=0.1, payload_after_kg=1.0),
            Station("inspect", (0.55, 0.25, 0.10), dwell_s=0.05),
            Station("place", (0.30, 0.555, 0.05), dwell_s=0.2, payload_after_kg=0.0),
        ),
        depart_m=0.025,
        approach_m=0.02,
        closed=True,
        lift_m=0.025,
    )
    # With a cycle, start and goal are its first two stations and the payload is per leg.
    assert s.start == (0.30, 0.25, 0.05)
    assert s.goal == (0.55, 0.25, 0.10)
    assert s.payload_kg == 0.0
    assert s.start_elbow is None and s.goal_elbow is None
    assert s.obstacles[0].id == "block" and s.obstacles[0].height_m == 0.04


def test_each_leg_carries_the_payload_of_its_start_station():
    legs = parse_scenario(doc()).cycle.legs()
    assert [(leg.start.id, leg.end.id) for leg in legs] == [
        ("pick", "inspect"),
        ("inspect", "place"),
        ("place", "pick"),
    ]
    # inspect has no payload_after_kg: it keeps the 1 kg picked up; place puts it down.
    assert [leg.payload_kg for leg in legs] == [1.0, 1.0, 0.0]
    assert legs[0].label == "from pick to inspect"
    assert all((leg.depart_m, leg.approach_m, leg.lift_m) == (0.025, 0.02, 0.025) for leg in legs)


def test_a_closed_cycle_dwells_at_every_station_once_an_open_one_not_at_its_first():
    closed = parse_scenario(doc()).cycle
    np.testing.assert_allclose(closed.dwell_s(), 0.1 + 0.05 + 0.2, rtol=0, atol=1e-12)
    opened = parse_scenario(doc({("cycle", "closed"): False})).cycle
    assert not opened.closed
    assert [(leg.start.id, leg.end.id) for leg in opened.legs()] == [
        ("pick", "inspect"),
        ("inspect", "place"),
    ]
    np.testing.assert_allclose(opened.dwell_s(), 0.05 + 0.2, rtol=0, atol=1e-12)


def test_the_optional_keys_have_their_defaults():
    obj = doc()
    obj["cycle"] = {
        "stations": [{"id": "p", "point": [0.3, 0.25, 0.05]}, {"id": "q", "point": [0.5, 0.2, 0.1]}]
    }
    cycle = parse_scenario(obj).cycle
    assert (cycle.depart_m, cycle.approach_m, cycle.lift_m, cycle.closed) == (0.0, 0.0, 0.0, True)
    assert all(st.dwell_s == 0.0 and st.payload_after_kg is None for st in cycle.stations)
    assert [leg.payload_kg for leg in cycle.legs()] == [0.0, 0.0]  # nothing was ever picked


def test_the_input_is_not_modified():
    obj = doc()
    before = copy.deepcopy(obj)
    parse_scenario(obj)
    assert obj == before


def test_the_first_station_keeps_start_elbow_the_others_may_use_either_branch():
    assert parse_scenario(post_cell()).start_elbow is None
    assert parse_scenario(post_cell(start_elbow=1)).start_elbow == 1
    message = error_of(post_cell(start_elbow=-1))
    assert message.startswith('cycle.stations[0].point: station "a": ')
    assert "elbow -1: link1 collides with post" in message
    # The same station second: elbow +1 holds it, whatever start_elbow says of the first.
    assert parse_scenario(post_cell(start_elbow=-1, first=1)).cycle.stations[1].id == "a"


def test_an_open_cycle_may_end_where_it_started():
    obj = doc({("cycle", "closed"): False, ("cycle", "stations", 2, "point"): [0.30, 0.25, 0.05]})
    cycle = parse_scenario(obj).cycle
    assert cycle.stations[0].point == cycle.stations[-1].point


def test_a_station_at_the_top_of_the_stroke_without_rises_is_good():
    obj = doc({("cycle", "stations", 1, "point", 2): 0.22})
    for key in ("depart_m", "approach_m", "lift_m"):
        del obj["cycle"][key]
    assert parse_scenario(obj).cycle.stations[1].point[2] == 0.22


# Writing and reading back -------------------------------------------------------------------------
def test_to_json_writes_the_cycle_instead_of_start_goal_and_payload():
    out = parse_scenario(doc()).to_json()
    assert "cycle" in out
    assert not {"start", "goal", "payload_kg", "goal_elbow"} & out.keys()


@pytest.mark.parametrize(
    "changes",
    [{}, {("cycle", "closed"): False}, {("start_elbow",): 1}, {("cycle", "lift_m"): _DELETE}],
    ids=["closed", "open", "start_elbow", "no_lift"],
)
def test_a_cycle_scenario_round_trips_through_its_json(changes):
    s = parse_scenario(doc(changes))
    again = parse_scenario(json.loads(json.dumps(s.to_json())))
    assert again == s


def test_load_and_dump_scenario_keep_a_cycle(tmp_path):
    path = tmp_path / "cell.json"
    path.write_text(json.dumps(doc()), encoding="utf-8")
    s = load_scenario(path)
    assert isinstance(s, CycleScenario)
    dump_scenario(s, tmp_path / "again.json")
    assert load_scenario(tmp_path / "again.json") == s


def test_a_version_2_file_without_a_cycle_still_needs_start_and_goal():
    plain = doc({("cycle",): _DELETE})
    assert error_of(plain).startswith("goal: required key is missing")
    plain["goal"] = [0.3, 0.555, 0.05]
    assert error_of(plain).startswith("start: required key is missing")
    plain["start"] = [0.3, 0.25, 0.05]
    assert not isinstance(parse_scenario(plain), CycleScenario)


# Bad input --------------------------------------------------------------------------------------
_S = ("cycle", "stations")
_ONE_STATION = [{"id": "pick", "point": [0.3, 0.25, 0.05]}]

#: (case id, changes to GOOD, text the one-line message must start with, text it must contain).
BAD_CYCLES: list[tuple[str, dict[tuple[str | int, ...], Any], str, str]] = [
    # The cycle object.
    ("cycle_not_object", {("cycle",): [1, 2]}, "cycle: ", "expected an object"),
    ("cycle_null", {("cycle",): None}, "cycle: ", "null"),
    ("unknown_cycle_key", {("cycle", "speed"): 1.0}, "cycle.speed: ", "unknown key"),
    ("missing_stations", {_S: _DELETE}, "cycle.stations: ", "required"),
    ("stations_not_list", {_S: {"id": "pick"}}, "cycle.stations: ", "expected a list"),
    ("one_station", {_S: _ONE_STATION}, "cycle.stations: ", "at least 2"),
    ("closed_not_boolean", {("cycle", "closed"): 1}, "cycle.closed: ", "true or false"),
    ("negative_depart", {("cycle", "depart_m"): -0.01}, "cycle.depart_m: ", ">= 0"),
    ("approach_string", {("cycle", "approach_m"): "0.02"}, "cycle.approach_m: ", "a number"),
    ("negative_lift", {("cycle", "lift_m"): -0.025}, "cycle.lift_m: ", ">= 0"),
    ("infinite_lift", {("cycle", "lift_m"): math.inf}, "cycle.lift_m: ", "finite"),
    # A station's keys.
    ("station_not_object", {(*_S, 1): [0.55, 0.25, 0.1]}, "cycle.stations[1]: ", "an object"),
    ("unknown_station_key", {(*_S, 0, "speed"): 1}, "cycle.stations[0].speed: ", "unknown key"),
    ("missing_id", {(*_S, 1, "id"): _DELETE}, "cycle.stations[1].id: ", "required"),
    ("id_not_string", {(*_S, 0, "id"): 7}, "cycle.stations[0].id: ", "a string"),
    ("id_empty", {(*_S, 0, "id"): ""}, "cycle.stations[0].id: ", "non-empty"),
    ("id_spaces_around", {(*_S, 0, "id"): " pick"}, "cycle.stations[0].id: ", "spaces"),
    ("id_repeated", {(*_S, 2, "id"): "pick"}, "cycle.stations[2].id: ", "cycle.stations[0]"),
    ("missing_point", {(*_S, 0, "point"): _DELETE}, "cycle.stations[0].point: ", "required"),
    ("point_in_plane", {(*_S, 1, "point"): [0.55, 0.25]}, "cycle.stations[1].point: ", "3"),
    ("point_string", {(*_S, 1, "point", 0): "0.55"}, "cycle.stations[1].point[0]: ", "number"),
    ("point_nan", {(*_S, 0, "point", 1): math.nan}, "cycle.stations[0].point[1]: ", "finite"),
    ("point_null", {(*_S, 0, "point", 1): None}, "cycle.stations[0].point[1]: ", "number"),
    ("z_below_stroke", {(*_S, 1, "point", 2): 0.01}, "cycle.stations[1].point[2]: ", "0.02"),
    ("z_above_stroke", {(*_S, 1, "point", 2): 0.23}, "cycle.stations[1].point[2]: ", "0.22"),
    ("negative_dwell", {(*_S, 0, "dwell_s"): -0.1}, "cycle.stations[0].dwell_s: ", ">= 0"),
    ("dwell_boolean", {(*_S, 0, "dwell_s"): True}, "cycle.stations[0].dwell_s: ", "number"),
    ("infinite_dwell", {(*_S, 0, "dwell_s"): math.inf}, "cycle.stations[0].dwell_s: ", "finite"),
    (
        "negative_payload",
        {(*_S, 0, "payload_after_kg"): -1.0},
        "cycle.stations[0].payload_after_kg: ",
        ">= 0",
    ),
    (
        "payload_joint_3_cannot_hold",
        {(*_S, 0, "payload_after_kg"): 6.0},
        "cycle.stations[0].payload_after_kg: ",
        "joint 3",
    ),
    # Geometry of the stations.
    (
        "station_in_obstacle",
        {(*_S, 1, "point"): [0.45, 0.45, 0.03]},
        "cycle.stations[1].point: ",
        'station "inspect": (0.45, 0.45, 0.03) is not a free configuration',
    ),
    (
        "station_beyond_reach",
        {(*_S, 0, "point"): [0.68, 0.68, 0.05]},
        "cycle.stations[0].point: ",
        'station "pick"',
    ),
    (
        "station_off_map",
        {(*_S, 2, "point"): [0.30, -0.30, 0.05]},
        "cycle.stations[2].point: ",
        "outside the map",
    ),
    (
        "depart_above_stroke",
        {(*_S, 0, "point", 2): 0.21},
        "cycle.depart_m: ",
        'station "pick" at z = 0.21 m plus 0.025 m exceeds the top of the stroke 0.22 m',
    ),
    (
        "approach_above_stroke",
        {("cycle", "depart_m"): 0.0, (*_S, 1, "point", 2): 0.205},
        "cycle.approach_m: ",
        'station "inspect" at z = 0.205 m plus 0.02 m exceeds',
    ),
    (
        "lift_above_stroke",
        {("cycle", "lift_m"): 0.15},
        "cycle.lift_m: ",
        'station "inspect" at z = 0.1 m plus 0.15 m exceeds',
    ),
    (
        "consecutive_stations_equal",
        {(*_S, 1, "point"): [0.30, 0.25, 0.0500001]},
        "cycle.stations[1].point: ",
        'the point of the previous station "pick"',
    ),
    (
        "closed_cycle_returns_to_the_same_point",
        {(*_S, 2, "point"): [0.30, 0.25, 0.05]},
        "cycle.stations[2].point: ",
        'the point of the first station "pick"',
    ),
    (
        "vertical_only_leg",
        {(*_S, 1, "point"): [0.30, 0.25, 0.12]},
        "cycle.stations[1].point: ",
        'lies at, above or below the point of the previous station "pick"',
    ),
    (
        "dwell_of_a_lifetime",
        {(*_S, 0, "dwell_s"): 1e308},
        "cycle.stations[0].dwell_s: ",
        "1e+308 s is over the limit of 3600 s (an hour) per station",
    ),
    # Keys that a cycle replaces.
    ("cycle_and_start", {("start",): [0.3, 0.25, 0.05]}, "start: ", "not allowed with cycle"),
    ("cycle_and_goal", {("goal",): [0.3, 0.555, 0.05]}, "goal: ", "not allowed with cycle"),
    ("cycle_and_payload", {("payload_kg",): 1.0}, "payload_kg: ", "not allowed with cycle"),
    ("cycle_and_goal_elbow", {("goal_elbow",): 1}, "goal_elbow: ", "a cycle has no goal"),
    ("cycle_bad_start_elbow", {("start_elbow",): 2}, "start_elbow: ", ""),
    ("cycle_in_version_1", {("version",): 1}, "cycle: ", "unknown key"),
]


def test_there_are_many_distinct_bad_cycles():
    ids = [case[0] for case in BAD_CYCLES]
    assert len(ids) >= 12
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize(
    ("case_id", "changes", "prefix", "contains"), BAD_CYCLES, ids=[c[0] for c in BAD_CYCLES]
)
def test_a_bad_cycle_is_refused_with_one_line_naming_the_field(case_id, changes, prefix, contains):
    message = error_of(doc(changes))
    assert message.startswith(prefix), (case_id, message)
    assert contains in message, (case_id, message)


def test_a_raised_point_that_is_not_free_names_the_station_and_the_rise(monkeypatch):
    # No body of today's arm can fail this (raising the tip only shortens the quill), so a
    # checker that refuses every point above 6 cm stands in for one that could.
    import tpp.cspace.validate as cycle_file

    real = cycle_file.end_reason

    def refuses_high(checker, robot, point, elbow):
        return "too high" if point[2] > 0.06 + 1e-9 else real(checker, robot, point, elbow)

    monkeypatch.setattr(cycle_file, "end_reason", refuses_high)
    obj = doc({(*_S, 1, "point", 2): 0.05})
    with pytest.raises(ScenarioError, match=r'^cycle\.depart_m: station "pick": the quill rises'):
        parse_scenario(obj)


# The command line ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("case_id", "changes", "expect"),
    [
        ("one_station", {_S: _ONE_STATION}, "error: cycle.stations: "),
        ("z_above_stroke", {(*_S, 1, "point", 2): 0.23}, "error: cycle.stations[1].point[2]: "),
        ("in_obstacle", {(*_S, 1, "point"): [0.45, 0.45, 0.03]}, "error: cycle.stations[1].point"),
    ],
)
def test_the_command_exits_2_with_one_error_line_on_a_bad_cycle(tmp_path, case_id, changes, expect):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc(changes)), encoding="utf-8")
    exe = Path(sys.executable).with_name("scara-tpp")
    proc = subprocess.run(
        [str(exe), "plan", str(bad)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
        check=False,
    )
    assert proc.returncode == 2, (case_id, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(expect), proc.stderr
    assert "Traceback" not in proc.stderr


# Generated cycles ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def generated() -> list[Scenario3D]:
    return random_cycle_scenarios(12, 2023)


def test_generated_cycles_pass_the_file_format_and_round_trip(generated):
    for s in generated:
        assert isinstance(s, CycleScenario), s.name
        assert parse_scenario(json.loads(json.dumps(s.to_json()))) == s, s.name


def test_generated_cycles_follow_the_recipe(generated):
    counts = set()
    for s in generated:
        cycle = s.cycle
        assert cycle is not None
        counts.add(len(cycle.stations))
        assert 2 <= len(cycle.stations) <= 4, s.name
        assert 0.0 <= cycle.depart_m <= 0.03 and 0.0 <= cycle.approach_m <= 0.03, s.name
        assert cycle.lift_m == 0.0
        assert (s.start, s.goal) == (cycle.stations[0].point, cycle.stations[1].point)
        assert s.payload_kg == 0.0
        heights = s.heights
        assert np.all((heights >= LOW_HEIGHT_RANGE_M[0]) & (heights <= LOW_HEIGHT_RANGE_M[1]))
        for st in cycle.stations:
            assert st.dwell_s >= 0.0
            assert st.payload_after_kg is None or 0.0 <= st.payload_after_kg <= 2.0
    assert len(counts) > 1  # the count of stations varies


def test_generated_stations_are_at_least_15_cm_apart(generated):
    for s in generated:
        points = [st.point for st in s.cycle.stations]
        for i, a in enumerate(points):
            for b in points[i + 1 :]:
                assert math.dist(a[:2], b[:2]) >= MIN_STATION_DISTANCE_M, (s.name, a, b)
                assert math.dist(a, b) >= 0.15, (s.name, a, b)


def test_generated_cycles_are_deterministic_for_a_seed(generated):
    assert random_cycle_scenarios(4, 2023) == generated[:4]
    assert random_cycle_scenarios(4, 7) != generated[:4]
    assert random_cycle_scenario(5) == random_cycle_scenario(np.random.default_rng(5))


def test_generator_options():
    s = random_cycle_scenario(11, stations=(3, 3), lift_m=0.025, name="std")
    assert len(s.cycle.stations) == 3 and s.cycle.lift_m == 0.025 and s.name == "std"
    assert all(st.point[2] + 0.025 <= 0.22 + 1e-12 for st in s.cycle.stations)
    with pytest.raises(ValueError, match="stations"):
        random_cycle_scenario(0, stations=(1, 3))
    with pytest.raises(ValueError, match="stations"):
        random_cycle_scenario(0, stations=(4, 3))
    with pytest.raises(ValueError, match="count"):
        random_cycle_scenarios(-1, 0)
    assert random_cycle_scenarios(0, 0) == []
