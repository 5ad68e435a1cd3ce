"""One public API for every problem: load any scenario, plan it, optimise it, write its result.

The same calls serve the plane (version 1), the whole arm (version 2) and pick-and-place cycles;
the file they write is the command line's, byte for byte (timings aside).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from optimization import (
    CertificationError,
    Outcome,
    Solution,
    Status,
    optimize,
    result_document,
    solve,
    write_result,
)
from optimization.app.cli import main
from scara import Scara
from tpp import ArmPlan, CycleScenario, PlanResult, Scenario, Scenario3D, load_scenario, plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"
ROBOT = Scara()
VOLATILE = {"timing", "compute_time_s"}


def strip(value):
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items() if k not in VOLATILE}
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value


@pytest.fixture(scope="module")
def solved():
    """The default scenario of the plane, the low block of the arm, the standard cycle."""
    files = {
        "plane": EXAMPLES / "default.json",
        "arm": EXAMPLES / "arm_low_block.json",
        "cycle": EXAMPLES / "cycle_standard.json",
    }
    return {kind: (file, solve(load_scenario(file), robot=ROBOT)) for kind, file in files.items()}


def test_load_scenario_reads_every_version_into_its_type():
    assert type(load_scenario(EXAMPLES / "default.json")) is Scenario
    assert type(load_scenario(EXAMPLES / "arm_low_block.json")) is Scenario3D
    assert type(load_scenario(EXAMPLES / "cycle_standard.json")) is CycleScenario


def test_solve_returns_the_plan_and_its_certified_motion_for_every_problem(solved):
    _, plane = solved["plane"]
    assert type(plane.planned) is PlanResult and isinstance(plane.outcome, Outcome)
    assert plane.planned.points.shape[1] == 2 and plane.outcome.trajectory.q.shape[1] == 2
    _, arm = solved["arm"]
    assert isinstance(arm.planned, ArmPlan) and arm.planned.points.shape[1] == 3
    assert arm.outcome.certificate.ok and arm.outcome.trajectory.q.shape[1] == 3
    _, cycle = solved["cycle"]
    assert cycle.planned is None and cycle.outcome is None
    legs = cycle.cycle.legs
    assert len(legs) == 2 and all(lm.optimized.certificate.ok for lm in legs)
    assert cycle.duration_s == cycle.cycle.cycle_time_s > sum(lm.duration_s for lm in legs)
    for kind in ("plane", "arm"):
        _, s = solved[kind]
        assert s.duration_s == s.outcome.duration_s > 0.0


@pytest.mark.parametrize("kind", ["plane", "arm", "cycle"])
def test_the_api_writes_the_command_lines_result_file(kind, solved, tmp_path, capsys):
    file, solution = solved[kind]
    ours = tmp_path / "api.json"
    write_result(ours, result_document(solution, robot=ROBOT))
    theirs = tmp_path / "cli.json"
    assert main(["plan", str(file), "--out", str(theirs), "--quiet"]) == 0
    a, b = json.loads(ours.read_text()), json.loads(theirs.read_text())
    assert a["version"] == (1 if kind == "plane" else 2)
    assert strip(a) == strip(b)
    capsys.readouterr()


def test_the_stages_apart_give_the_same_motion(solved):
    _, arm = solved["arm"]
    scenario = arm.scenario
    planned = plan(scenario)
    assert isinstance(planned, ArmPlan)
    np.testing.assert_array_equal(planned.q, arm.planned.q)
    outcome = optimize(scenario, planned, robot=ROBOT)
    assert outcome.duration_s == arm.outcome.duration_s
    _, plane = solved["plane"]
    by_points = optimize(plane.scenario, plane.planned.points, robot=ROBOT)
    by_plan = optimize(plane.scenario, plane.planned, robot=ROBOT)
    assert by_points.duration_s == by_plan.duration_s == plane.outcome.duration_s


def test_options_a_problem_does_not_take_are_refused_by_name(solved):
    _, arm = solved["arm"]
    with pytest.raises(ValueError, match=r"^waypoints must be shortcut or raw for the whole arm"):
        plan(arm.scenario, waypoints="paper")
    _, cycle = solved["cycle"]
    with pytest.raises(ValueError, match=r"^class: not available for cycles"):
        solve(cycle.scenario, required="#0:L")
    with pytest.raises(ValueError, match=r"^pass: not available for cycles"):
        solve(cycle.scenario, sides={"#0": "left"})
    with pytest.raises(ValueError, match=r"^a cycle is planned and timed leg by leg"):
        plan(cycle.scenario)
    with pytest.raises(ValueError, match=r"^optimize_motion: a cycle"):
        solve(cycle.scenario, optimize_motion=False)
    _, plane = solved["plane"]
    with pytest.raises(ValueError, match="ArmPlan"):
        optimize(arm.scenario, plane.planned)


def test_a_path_only_solution_has_no_trajectory_block(solved):
    _, plane = solved["plane"]
    path_only = solve(plane.scenario, optimize_motion=False)
    assert isinstance(path_only, Solution) and path_only.outcome is None
    doc = result_document(path_only)
    assert "trajectory" not in doc and "optimization" not in doc
    assert doc["path"]["points"] == plane.planned.points.tolist()


def test_an_outcome_without_a_motion_refuses_to_sample():
    failed = Outcome(
        status=Status.FAILED,
        route=None,
        motion=None,
        limits=None,  # type: ignore[arg-type]
        certificate=None,
        robot=ROBOT,
    )
    assert failed.trajectory is None and not failed.ok
    with pytest.raises(CertificationError):
        failed.sampled(0.01)
