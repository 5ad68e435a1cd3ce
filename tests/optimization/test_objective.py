"""The fastest motion over homotopy classes and elbow branches; motions keep their class."""

import dataclasses
import json

import numpy as np
import pytest

from optimization import optimize
from optimization.app.cli import main
from optimization.plane.objective import MAX_LENGTH_RATIO, fastest_motion
from scara import Scara
from tests.scenarios import spec_example
from tpp import load_scenario, plan, random_scenarios
from tpp.core.holes import holes_of

ROBOT = Scara()
DEFAULT = "examples/scenarios/default.json"


@pytest.fixture(scope="module")
def default_fastest():
    scenario = load_scenario(DEFAULT)
    return scenario, fastest_motion(scenario, plan(scenario, alternatives=5))


def test_the_fastest_motion_is_never_slower_than_the_length_objective(default_fastest):
    scenario, fastest = default_fastest
    length = optimize(scenario, plan(scenario).points)
    default = next(c for c in fastest.candidates if c.default)
    assert default.certified_s == length.duration_s  # the same run, bit for bit
    assert fastest.optimized.duration_s <= length.duration_s
    assert fastest.optimized.certificate.ok
    assert sum(c.chosen for c in fastest.candidates) == 1
    refined = [c for c in fastest.candidates if c.certified_s is not None]
    assert fastest.optimized.duration_s == min(c.certified_s for c in refined)
    # Every class short enough weighed on both branches (the map is reached on both).
    alts = plan(scenario, alternatives=5).alternatives
    short = [a for a in alts if a.length <= MAX_LENGTH_RATIO * alts[0].length]
    assert len(short) < len(alts)  # the example has long classes that are left out
    assert {(str(c.path.signature), c.elbows[0]) for c in fastest.candidates} == {
        (str(a.signature), e) for a in short for e in (1, -1)
    }


def test_the_chosen_motion_runs_on_its_branch_and_in_its_class(default_fastest):
    scenario, fastest = default_fastest
    chosen = fastest.chosen
    q2 = fastest.optimized.trajectory.q[:, 1]
    assert np.all(np.sign(q2) == chosen.elbows[0])
    executed = holes_of(scenario).signature(fastest.optimized.trajectory.ee)
    assert executed == chosen.path.signature
    assert fastest.planned.signature == chosen.path.signature
    np.testing.assert_array_equal(fastest.planned.points, chosen.path.points)


def test_an_elbow_is_kept_and_a_contradiction_refused():
    scenario = spec_example()
    path = plan(scenario).points
    for elbow in (1, -1):
        got = optimize(scenario, path, elbow=elbow)
        assert np.all(np.sign(got.trajectory.q[:, 1]) == elbow)
    fixed = dataclasses.replace(scenario, start_elbow=-1)
    assert np.all(optimize(fixed, path).trajectory.q[:, 1] < 0)
    with pytest.raises(ValueError, match="contradicts"):
        optimize(fixed, path, elbow=1)
    fastest = fastest_motion(fixed, plan(fixed, alternatives=3))
    assert {c.elbows[0] for c in fastest.candidates} == {-1}


@pytest.mark.slow
def test_refined_motions_of_every_class_keep_their_class():
    for scenario in random_scenarios(8, 7):
        planned = plan(scenario, alternatives=4)
        for alt in planned.alternatives:
            got = optimize(scenario, alt.points, raise_on_failure=False)
            if not got.ok or got.detour is not None:  # a detour re-plans: its own class
                continue
            executed = planned.holes.signature(got.trajectory.ee)
            assert executed == alt.signature, (scenario.name, str(alt.signature))


def _run(tmp_path, *args):
    out = tmp_path / "r.json"
    status = main(["plan", DEFAULT, "--out", str(out), "--quiet", *args])
    return status, (json.loads(out.read_text()) if status == 0 else None)


def _strip(doc):
    if isinstance(doc, dict):
        return {k: _strip(v) for k, v in doc.items() if k not in ("timing", "compute_time_s")}
    if isinstance(doc, list):
        return [_strip(v) for v in doc]
    return doc


def test_cli_lists_alternatives_and_the_objective_time_candidates(tmp_path):
    status, doc = _run(tmp_path, "--alternatives", "3", "--no-optimize")
    assert status == 0 and doc["parameters"]["alternatives"] == 3
    sigs = [a["signature"] for a in doc["alternatives"]]
    assert len(set(sigs)) == 3 and doc["path"]["signature"] == sigs[0]
    assert doc["alternatives"][0]["points"] == doc["path"]["points"]
    status, timed = _run(tmp_path, "--objective", "time", "--alternatives", "2")
    assert status == 0 and timed["parameters"]["objective"] == "time"
    chosen = [a for a in timed["alternatives"] if a["chosen"]]
    assert len(chosen) == 1 and chosen[0]["certified_duration"] == timed["trajectory"]["duration"]
    assert chosen[0]["points"] == timed["path"]["points"]
    default = next(a for a in timed["alternatives"] if a["default"])
    assert timed["trajectory"]["duration"] <= default["certified_duration"]
    again = _run(tmp_path, "--objective", "time", "--alternatives", "2")[1]
    assert _strip(again) == _strip(timed)


def test_cli_length_objective_is_unchanged_by_the_new_options(tmp_path):
    plain = _run(tmp_path)[1]
    explicit = _run(tmp_path, "--objective", "length", "--alternatives", "1")[1]
    assert _strip(plain) == _strip(explicit)
    assert "alternatives" not in plain and "signature" not in plain["path"]


@pytest.mark.parametrize(
    ("args", "status", "message"),
    [
        (["--objective", "time", "--no-optimize"], 2, "--objective"),
        (["--pass", "#0:up"], 2, "--pass: expected ID:left"),
        (["--pass", "#7:left"], 2, "--pass: no obstacle '#7'"),
        (["--class", "#0:L"], 2, "--class: the holes of this scenario"),
        (["--class", "#0:L2,#1:R,#2:L", "--no-optimize"], 3, "no path"),
        (["--alternatives", "0"], 2, "--alternatives"),
    ],
)
def test_cli_bad_class_options(tmp_path, capsys, args, status, message):
    assert main(["plan", DEFAULT, "--out", str(tmp_path / "r.json"), *args]) == status
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
    assert not (tmp_path / "r.json").exists()
