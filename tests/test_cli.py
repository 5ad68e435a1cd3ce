"""The scara-tpp command: exit codes, one-line errors, atomic outputs, determinism."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from optimization.app.cli import main
from tests.tpp.bad_scenarios import BAD_CASES, IMAGE_CASES, write_image_case

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "examples" / "scenarios" / "default.json"


def run(argv, capsys):
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def assert_one_error_line(err: str) -> None:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in err


@pytest.mark.parametrize(("case", "text", "expect"), BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_scenarios_exit_2_with_one_line_and_write_nothing(case, text, expect, tmp_path, capsys):
    scenario = tmp_path / "s.json"
    scenario.write_text(text, encoding="utf-8")
    out = tmp_path / "r.json"
    status, _, err = run(["plan", scenario, "--no-optimize", "--out", out], capsys)
    assert status == 2, (case, err)
    assert_one_error_line(err)
    assert expect in err
    assert not out.exists()


@pytest.mark.parametrize(("case", "expect"), IMAGE_CASES, ids=[c[0] for c in IMAGE_CASES])
def test_bad_images_exit_2(case, expect, tmp_path, capsys):
    scenario = write_image_case(case, tmp_path / case)
    out = tmp_path / "r.json"
    status, _, err = run(["plan", scenario, "--no-optimize", "--out", out], capsys)
    assert status == 2
    assert_one_error_line(err)
    assert expect in err
    assert not out.exists()


def walled_scenario(path: Path) -> Path:
    doc = json.loads(DEFAULT.read_text())
    import math

    doc["obstacles"] = [
        {
            "type": "circle",
            "center": [
                0.42 + 0.1 * math.cos(a * math.pi / 12),
                0.33 + 0.1 * math.sin(a * math.pi / 12),
            ],
            "radius": 0.02,
        }
        for a in range(24)
    ]
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("method", ["tpp", "tpp-star", "prm"])
def test_walled_off_goal_exits_3_and_keeps_an_existing_file(method, tmp_path, capsys):
    out = tmp_path / "r.json"
    out.write_text("previous\n")
    status, _, err = run(
        [
            "plan",
            walled_scenario(tmp_path / "w.json"),
            "--method",
            method,
            "--no-optimize",
            "--out",
            out,
        ],
        capsys,
    )
    assert status == 3
    assert_one_error_line(err)
    assert err.startswith("error: no path")
    assert out.read_text() == "previous\n"


@pytest.mark.parametrize(
    ("argv", "expect"),
    [
        (["plan", DEFAULT, "--alpha", "-1"], "--alpha"),
        (["plan", DEFAULT, "--alpha", "nan"], "--alpha"),
        (["plan", DEFAULT, "--alpha", "x"], "--alpha"),
        (["plan", DEFAULT, "--method", "rrt"], "--method"),
        (["plan", DEFAULT, "--dt", "0"], "--dt"),
        # Limits a user would accept: a finer sample or a larger relaxation takes minutes or
        # terabytes (1e-12 s asked for 16 TiB; alpha 1e308 overflowed).
        (["plan", DEFAULT, "--dt", "1e-7"], "--dt: must be >= 0.0001"),
        (["plan", DEFAULT, "--dt", "1e-12"], "--dt: must be >= 0.0001"),
        (["plan", DEFAULT, "--dt", "2"], "--dt: must be <= 1"),
        (["plan", DEFAULT, "--alpha", "1e308"], "--alpha: must be <= 2000"),
        (["plan", DEFAULT, "--seed", "-3"], "--seed"),
        (["plan", DEFAULT, "--method", "prm", "--alpha", "2"], "--alpha"),
        (["plan", DEFAULT, "--out", "/nonexistent-dir/r.json"], "--out"),
        (["plan", DEFAULT, "--html", "/nonexistent-dir/r.html"], "--html"),
        (["plan", "/no/such/file.json", "--no-optimize"], "file.json"),
        (["plan"], "SCENARIO"),
        (["frobnicate"], "invalid choice"),
        ([], "required"),
        (["scenarios", "--count", "-1", "--seed", "1", "--out", "x"], "--count"),
        (["scenarios", "--count", "2", "--seed", "1"], "--out"),
    ],
)
def test_usage_errors_exit_2_with_one_line(argv, expect, capsys):
    status, _, err = run(argv, capsys)
    assert status == 2
    assert_one_error_line(err)
    assert expect in err


def test_out_that_is_a_directory_exits_2(tmp_path, capsys):
    status, _, err = run(["plan", DEFAULT, "--no-optimize", "--out", tmp_path], capsys)
    assert status == 2
    assert_one_error_line(err)


def strip_timing(doc):
    doc = json.loads(json.dumps(doc))
    doc.pop("timing", None)
    doc["metrics"].pop("compute_time_s", None)
    if "trajectory" in doc and "metrics" in doc["trajectory"]:
        doc["trajectory"]["metrics"].pop("compute_time_s", None)
    return doc


@pytest.mark.parametrize("method", ["tpp", "tpp-star", "prm"])
def test_plan_no_optimize_writes_the_result_file_deterministically(method, tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        status, stdout, err = run(
            ["plan", DEFAULT, "--method", method, "--no-optimize", "--out", out, "--seed", "5"],
            capsys,
        )
        assert status == 0, err
        assert err == ""
        assert str(out) in stdout
    doc = json.loads(a.read_text())
    assert doc["version"] == 1 and doc["status"] == "ok" and doc["method"] == method
    points = doc["path"]["points"]
    assert points[0] == [0.15, 0.15] and points[-1] == [0.42, 0.33]
    assert "trajectory" not in doc
    for key in (
        "distance_m",
        "points",
        "max_jerk_deg_s3",
        "accel_std_deg_s2",
        "compute_time_s",
        "energy_j",
    ):
        assert key in doc["metrics"]
    assert set(doc["timing"]) >= {"plan", "total"}
    assert strip_timing(doc) == strip_timing(json.loads(b.read_text()))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_quiet_prints_nothing(tmp_path, capsys):
    status, stdout, err = run(
        ["plan", DEFAULT, "--no-optimize", "--quiet", "--out", tmp_path / "r.json"], capsys
    )
    assert status == 0 and stdout == "" and err == ""


def test_scenarios_command_writes_files_that_plan_reads_back(tmp_path, capsys):
    out = tmp_path / "scen"
    status, _, err = run(
        ["scenarios", "--count", "4", "--seed", "11", "--out", out, "--quiet"], capsys
    )
    assert status == 0, err
    files = sorted(out.glob("*.json"))
    assert len(files) == 4
    again = tmp_path / "again"
    run(["scenarios", "--count", "4", "--seed", "11", "--out", again, "--quiet"], capsys)
    for f in files:
        assert f.read_text() == (again / f.name).read_text()
        status, _, err = run(["plan", f, "--no-optimize", "--quiet"], capsys)
        assert status == 0, (f, err)


@pytest.mark.parametrize("command", [[], ["plan"], ["scenarios"], ["bench"]])
def test_help_exits_0_and_shows_examples(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([*command, "--help"])
    assert info.value.code == 0
    assert "examples:" in capsys.readouterr().out


def test_console_script_prints_no_traceback(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1, "map": ')
    exe = Path(sys.executable).with_name("scara-tpp")
    proc = subprocess.run(
        [str(exe), "plan", str(bad), "--no-optimize"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
        check=False,
    )
    assert proc.returncode == 2
    assert_one_error_line(proc.stderr)


def test_a_path_no_elbow_branch_reaches_is_written_path_only_with_null_joint_metrics(
    tmp_path, capsys
):
    """Round the back of joint 1's +-150 degree limit each branch reaches only part of the path:
    path-only results and reports have no joint motion to measure (it crashed with
    UnreachableError); with the trajectory the run exits 1 (no certified trajectory)."""
    import math

    def polar(r, deg):
        return [
            round(r * math.cos(math.radians(deg)), 6),
            round(r * math.sin(math.radians(deg)), 6),
        ]

    scenario = {
        "version": 1,
        "map": {"size": [1.4, 1.4], "resolution": 0.01, "origin": [-0.7, -0.7]},
        "safety_margin": 0.02,
        "start": polar(0.5, 150.0),
        "goal": polar(0.5, -150.0),
        "obstacles": [],
    }
    path = tmp_path / "sector.json"
    path.write_text(json.dumps(scenario))
    out, html = tmp_path / "r.json", tmp_path / "r.html"
    status, _, err = run(["plan", path, "--no-optimize", "--out", out, "--html", html], capsys)
    assert status == 0, err
    metrics = json.loads(out.read_text())["metrics"]
    assert metrics["max_jerk_deg_s3"] is None and metrics["energy_j"] is None
    assert metrics["distance_m"] > 0 and html.exists()
    status, _, err = run(["plan", path, "--out", tmp_path / "t.json"], capsys)
    assert status == 1 and "no elbow branch reaches the whole path" in err
    assert not (tmp_path / "t.json").exists()
