"""Each example runs as a user would run it, so none of them rots."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scara import Scara

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name: str, *args: str, cwd: Path) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_plan_and_optimize_writes_a_certified_result_and_a_report(tmp_path):
    out = run_example("plan_and_optimize.py", "--out-dir", "res", cwd=tmp_path)
    assert "certified" in out
    doc = json.loads((tmp_path / "res" / "result.json").read_text())
    traj = doc["trajectory"]
    assert traj["ee"][0] == pytest.approx([0.15, 0.15], abs=1e-9)
    assert traj["ee"][-1] == pytest.approx([0.42, 0.33], abs=1e-9)
    html = (tmp_path / "res" / "report.html").read_text()
    assert html.startswith("<!DOCTYPE html>") and "<img" in html


def test_compare_planners_prints_all_three(tmp_path):
    out = run_example("compare_planners.py", "--seeds", "2", cwd=tmp_path)
    for method in ("tpp ", "tpp-star", "prm"):
        assert method in out
    assert "exact shortest path" in out


def test_export_setpoints_writes_the_controller_period_with_units(tmp_path):
    run_example("export_setpoints.py", "--period", "0.004", "--out", "sp.csv", cwd=tmp_path)
    with (tmp_path / "sp.csv").open() as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    assert header[:3] == ["t [s]", "joint1 [rad]", "joint2 [rad]"]
    assert header[-1] == "joint2_effort [N m]"
    # One row per controller cycle, the last one at or after the end, at rest.
    np.testing.assert_allclose(np.diff(data[:, 0]), 0.004, atol=1e-9)
    robot = Scara()
    assert np.all(np.abs(data[:, 3:5]) <= np.array(robot.velocity) * (1 + 1e-9))
    assert np.all(np.abs(data[:, 7:9]) <= np.array(robot.torque) * (1 + 1e-9))
    np.testing.assert_allclose(data[0, 3:7], 0.0, atol=1e-12)
    np.testing.assert_allclose(data[-1, 3:7], 0.0, atol=1e-9)


def test_export_rejects_a_bad_period(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "export_setpoints.py"), "--period", "-1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "--period" in proc.stderr
    assert not (tmp_path / "setpoints.csv").exists()


def test_export_setpoints_of_a_cycle_marks_legs_and_dwells(tmp_path):
    scene = EXAMPLES / "scenarios" / "cycle_standard.json"
    run_example("export_setpoints.py", str(scene), "--out", "cycle.csv", cwd=tmp_path)
    with (tmp_path / "cycle.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {"joint3 [m]", "joint3_effort [N]", "leg", "segment"} <= set(rows[0])
    t = np.array([float(r["t [s]"]) for r in rows])
    np.testing.assert_allclose(np.diff(t), 0.004, atol=1e-9)
    kinds = [(r["leg"], r["segment"]) for r in rows]
    # Each leg moves, then dwells (0.1 s at each station), in this order.
    firsts = [k for i, k in enumerate(kinds) if i == 0 or kinds[i - 1] != k]
    assert firsts == [("0", "move"), ("0", "dwell"), ("1", "move"), ("1", "dwell")]
    # Leaving pick it carries 1 kg; resting at pick at the end it holds what it picks there.
    g, m3 = 9.81, Scara().m3_kg
    assert abs(float(rows[0]["joint3_effort [N]"]) + (m3 + 1.0) * g) < 1e-9
    assert abs(float(rows[-1]["joint3_effort [N]"]) + (m3 + 1.0) * g) < 1e-9


def test_plan_arm_writes_a_version_2_result_with_each_bodys_clearance(tmp_path):
    out = run_example("plan_arm.py", "--out", "arm.json", cwd=tmp_path)
    doc = json.loads((tmp_path / "arm.json").read_text())
    assert doc["version"] == 2 and doc["optimization"]["certificate"]["ok"]
    clearance = doc["optimization"]["certificate"]["clearance_m"]
    assert set(clearance) == {"link1", "link2", "quill"}
    for body, value in clearance.items():
        assert f"{body}: {value * 1e3:.1f} mm" in out
    assert np.asarray(doc["trajectory"]["q"]).shape[1] == 3


def test_plan_cycle_prints_every_leg_and_writes_the_cycle(tmp_path):
    out = run_example("plan_cycle.py", "--out", "cycle.json", cwd=tmp_path)
    doc = json.loads((tmp_path / "cycle.json").read_text())
    legs = [(leg["from"], leg["to"]) for leg in doc["legs"]]
    assert legs == [("pick", "place"), ("place", "pick")]
    assert f"cycle time {doc['cycle_time_s']:.3f} s" in out
    assert "from pick to place" in out and "from place to pick" in out


def test_replan_motion_goes_around_the_dropped_box_and_writes_a_result(tmp_path):
    out = run_example("replan_motion.py", "--out", "replanned.json", cwd=tmp_path)
    assert out.startswith("continued: ")
    doc = json.loads((tmp_path / "replanned.json").read_text())
    assert doc["replan"]["outcome"] == "continued" and doc["replan"]["reached_goal"]
    assert doc["scenario"]["obstacles"][-1]["id"] == "box"
    assert doc["optimization"]["certificate"]["ok"]
