"""Issue 21's defects from the command line: every one exits 2 with one ``error:`` line and
writes nothing, or plans; none gives a traceback, a warning or a half-written file.

The version-1 cases are ``tests/tpp/bad_scenarios.py``'s, run by ``tests/test_cli.py``; here are
the version-2, cycle and output cases."""

import copy
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import optimization.app.plan_command as plan_command
from tests.test_cli import assert_one_error_line, run
from tests.tpp.test_large_files import SPIKE

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "examples" / "scenarios"
DEFAULT = SCENARIOS / "default.json"


def _doc(name):
    return json.loads((SCENARIOS / name).read_text())


def _write(tmp_path, doc, name="s.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def _refused(tmp_path, capsys, doc, expect, *options):
    """Plan ``doc`` with an existing --out: exit 2, one line holding ``expect``, file kept."""
    out = tmp_path / "r.json"
    out.write_text("kept")
    status, _, err = run(["plan", _write(tmp_path, doc), *options, "--out", out], capsys)
    assert status == 2, err
    assert_one_error_line(err)
    assert expect in err, err
    assert out.read_text() == "kept"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def _spike_arm():
    doc = _doc("arm_column.json")
    doc["obstacles"] = [
        {
            "type": "polygon",
            "vertices": SPIKE,
            "height": 0.05,
        }
    ]
    return doc


VERSION_2_CASES = [
    # Defect 2: a polygon that passed the file check crashed in the prism code.
    ("spike", _spike_arm, "obstacles[0].vertices[3]: (0.35, 0.2) is the tip of a zero-width"),
    # Defect 3: 1e154 m squared overflowed; near 1e300 numpy warned before the error line.
    (
        "huge_shape",
        lambda: _with(_doc("arm_column.json"), ("obstacles", 0, "radius"), 1e154),
        "obstacles[0].radius: must be within 1000 m",
    ),
    ("huge_start", lambda: _with(_doc("arm_column.json"), ("start", 0), 1e300), "start[0]:"),
    ("huge_station", lambda: _with(_doc("cycle_standard.json"), _STATION_X, -1e300), "point[0]:"),
    # Defect 5: a vertical-only leg raised IndexError.
    ("vertical_leg", lambda: _with(_doc("cycle_standard.json"), _PLACE, [0.3, 0.25, 0.1]), "x, y"),
    # Defect 6: an infinite cycle time.
    ("dwell", lambda: _with(_doc("cycle_standard.json"), _DWELL, 1e308), "dwell_s"),
    # Limits: obstacles and stations.
    ("obstacles", lambda: _many(_doc("arm_column.json"), 10_001), "over the limit of 10,000"),
    ("stations", lambda: _stations(257), "257 stations, over the limit of 256"),
]
_STATION_X = ("cycle", "stations", 1, "point", 0)
_PLACE = ("cycle", "stations", 1, "point")  # cycle_standard's pick is at (0.3, 0.25, 0.05)
_DWELL = ("cycle", "stations", 0, "dwell_s")


def _with(doc, keys, value):
    parent = doc
    for key in keys[:-1]:
        parent = parent[key]
    parent[keys[-1]] = value
    return doc


def _many(doc, count):
    item = {"type": "circle", "center": [0.5, -0.5], "radius": 0.001, "height": 0.01}
    doc["obstacles"] = [dict(item) for _ in range(count)]
    return doc


def _stations(count):
    doc = _doc("cycle_standard.json")
    first = doc["cycle"]["stations"][0]
    doc["cycle"]["stations"] = [
        {**copy.deepcopy(first), "id": f"s{i}", "point": [0.3, 0.25 + 0.001 * (i % 2), 0.05]}
        for i in range(count)
    ]
    return doc


@pytest.mark.parametrize(
    ("case", "make", "expect"), VERSION_2_CASES, ids=[c[0] for c in VERSION_2_CASES]
)
def test_version_2_and_cycle_defects_exit_2_and_keep_the_output(
    case, make, expect, tmp_path, capsys
):
    _refused(tmp_path, capsys, make(), expect, "--no-optimize")


def test_a_version_2_image_with_a_hole_plans_from_the_command_line(tmp_path, capsys):
    """Defect 1: a hollow square crashed the loader (the plane took it)."""
    occ = np.zeros((60, 60), dtype=bool)
    occ[10:20, 40:50] = True
    occ[12:18, 42:48] = False  # the hole
    Image.fromarray(np.where(occ, 0, 255).astype(np.uint8)).save(tmp_path / "ring.png")
    doc = {
        "version": 2,
        "map": {"size": [0.6, 0.6], "resolution": 0.01, "origin": [0.0, 0.0]},
        "safety_margin": 0.02,
        "map_image": "ring.png",
        "map_image_height": 0.3,
        "start": [0.5, 0.15, 0.1],
        "goal": [0.15, 0.5, 0.1],
    }
    out = tmp_path / "r.json"
    status, _, err = run(["plan", _write(tmp_path, doc), "--no-optimize", "--out", out], capsys)
    assert status == 0, err
    assert json.loads(out.read_text())["path"]["points"]


def test_a_version_2_start_just_outside_the_map_plans_at_once(tmp_path, capsys):
    """Defect 10: within the map's 1e-6 m tolerance it loaded, then said "no path" after 10 s."""
    doc = {
        "version": 2,
        "map": {"origin": [-0.5, -0.5], "size": [1.0, 0.8], "resolution": 0.01},
        "safety_margin": 0.01,
        "obstacles": [{"type": "circle", "center": [-0.25, -0.1], "radius": 0.05, "height": 0.3}],
        "start": [0.5 + 9e-7, 0.1, 0.1],
        "goal": [0.0, -0.3, 0.05],
    }
    out = tmp_path / "r.json"
    status, _, err = run(["plan", _write(tmp_path, doc), "--no-optimize", "--out", out], capsys)
    assert status == 0, err


@pytest.mark.parametrize("kind", ["symlink", "dangling", "fifo", "directory"])
def test_out_onto_anything_but_a_regular_file_is_refused(kind, tmp_path, capsys):
    """--out replaced a link or a FIFO by a regular file (as root, /dev/null too)."""
    target = tmp_path / "target"
    real = tmp_path / "real.json"
    real.write_text("kept")
    if kind == "symlink":
        target.symlink_to(real)
    elif kind == "dangling":
        target.symlink_to(tmp_path / "missing.json")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    status, _, err = run(["plan", DEFAULT, "--no-optimize", "--out", target], capsys)
    assert status == 2, err
    assert_one_error_line(err)
    assert "--out:" in err
    assert real.read_text() == "kept"
    assert target.is_symlink() or target.is_dir() or target.is_fifo()


def test_out_onto_a_device_is_refused(capsys):
    status, _, err = run(["plan", DEFAULT, "--no-optimize", "--out", "/dev/null"], capsys)
    assert status == 2 and "not a regular file" in err
    assert Path("/dev/null").is_char_device()


def test_an_out_name_of_255_bytes_is_written(tmp_path, capsys):
    """The temporary name beside it was longer than the file system allows."""
    for name in ("a" * 250 + ".json", "é" * 124 + "a.json"):
        assert len(os.fsencode(name)) in (254, 255)
        out = tmp_path / name
        status, _, err = run(["plan", DEFAULT, "--no-optimize", "--out", out], capsys)
        assert status == 0, err
        assert json.loads(out.read_text())["version"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["a" * 250 + ".json", "é" * 124 + "a.json"]
    )


def test_an_empty_class_is_reported_as_the_class_option(capsys):
    status, _, err = run(["plan", DEFAULT, "--no-optimize", "--class", ""], capsys)
    assert status == 2
    assert err.startswith("error: --class: the holes of this scenario are #0, #1, #2")


def test_a_sample_period_that_gives_too_many_samples_is_refused_before_writing(
    tmp_path, capsys, monkeypatch
):
    """The result's samples are limited (1 000 000 by default; here 100, so that the default
    scenario's motion of about a second at 1 ms passes it)."""
    monkeypatch.setattr(plan_command, "MAX_SAMPLES", 100)
    out = tmp_path / "r.json"
    status, _, err = run(["plan", DEFAULT, "--dt", "0.001", "--out", out], capsys)
    assert status == 2, err
    assert_one_error_line(err)
    assert "--dt: 0.001 s gives" in err and "over the limit of 100" in err
    assert not out.exists()
    status, _, err = run(["plan", DEFAULT, "--dt", "0.1", "--out", out], capsys)
    assert status == 0, err


def test_a_start_within_the_reach_tolerance_is_planned_as_one_on_the_reach(tmp_path, capsys):
    """Defect 4: a start 5e-7 m outside the reach annulus (inside its documented 1e-6 m) loaded,
    then the path-only result had no joint motion; it is the start on the annulus now, the same
    verdict for the trajectory as the start exactly on it (the straight arm is singular)."""
    outcomes = []
    for radius in (0.65, 0.65 + 5e-7):
        doc = {
            "version": 1,
            "map": {"size": [1.4, 1.4], "resolution": 0.01, "origin": [-0.7, -0.7]},
            "safety_margin": 0.02,
            "start": [radius * math.cos(0.3), radius * math.sin(0.3)],
            "goal": [0.3, -0.3],
            "obstacles": [],
        }
        path = _write(tmp_path, doc, f"reach{len(outcomes)}.json")
        out = tmp_path / "r.json"
        status, _, err = run(["plan", path, "--no-optimize", "--out", out], capsys)
        assert status == 0, err
        metrics = json.loads(out.read_text())["metrics"]
        assert metrics["energy_j"] > 0 and metrics["max_jerk_deg_s3"] is not None
        status, _, err = run(["plan", path, "--out", tmp_path / "t.json"], capsys)
        outcomes.append((status, err.split(":")[1]))
    assert outcomes[0] == outcomes[1]
