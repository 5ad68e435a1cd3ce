"""``scara-tpp replan``: the file it writes, the unavoidable answer, and bad input (exit 2, one
line, nothing written)."""

from __future__ import annotations

import json

import pytest

from optimization.app.cli import main
from tests.replan.conftest import read, ring, with_obstacles
from tests.replan.test_replan import ACROSS, SHUT


def _write(path, doc) -> str:
    path.write_text(json.dumps(doc))
    return str(path)


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["replan", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_the_replanned_file_is_a_result_the_export_certifies(planned, tmp_path, capsys):
    doc = read(planned["default"])
    cell = _write(tmp_path / "cell.json", with_obstacles(doc, ACROSS))
    out = tmp_path / "new.json"
    code, stdout, err = _run(
        capsys, str(planned["default"]), cell, "--at", "0.2", "--out", str(out)
    )
    assert code == 0, err
    summary = json.loads(stdout)
    new = json.loads(out.read_text())
    assert new["version"] == 1 and new["status"] == "ok"
    block = new["replan"]
    assert block == {k: summary[k] for k in block}
    assert block["outcome"] == "continued" and block["reached_goal"] is True
    assert block["at"] == 0.2 and block["junction_t"] == pytest.approx(0.25)
    assert new["trajectory"]["t"][-1] == pytest.approx(summary["duration"])
    assert new["optimization"]["certificate"]["ok"] is True
    assert new["scenario"]["obstacles"][-1]["id"] == "box_new"
    # The old motion up to the junction: the same samples.
    old_t = doc["trajectory"]["t"]
    k = sum(1 for t in old_t if t <= 0.25)
    assert new["trajectory"]["q"][:k] == doc["trajectory"]["q"][:k]
    # What a controller reads back is certified against the new cell, from t = 0.
    csp = tmp_path / "sp.csv"
    assert main(["export", str(out), "--to", "csp", "--out", str(csp), "--quiet"]) == 0
    # Deterministic: the same files give the same document, timings aside.
    again = tmp_path / "again.json"
    assert _run(capsys, str(planned["default"]), cell, "--at", "0.2", "--out", str(again))[0] == 0
    first, second = json.loads(out.read_text()), json.loads(again.read_text())
    for d in (first, second):
        d["replan"].pop("plan_time_s")
        d.pop("timing", None)
        d["trajectory"]["metrics"].pop("compute_time_s", None)
        d["metrics"].pop("compute_time_s", None)
    assert first == second


def test_unavoidable_exits_1_naming_body_obstacle_and_time(planned, tmp_path, capsys):
    doc = read(planned["default"])
    cell = _write(tmp_path / "cell.json", with_obstacles(doc, *SHUT))
    out = tmp_path / "new.json"
    code, stdout, err = _run(
        capsys, str(planned["default"]), cell, "--at", "0.8", "--out", str(out)
    )
    assert code == 1 and stdout == ""
    assert err.startswith("error: unavoidable: tool meets wall_") and " at t = " in err
    assert err.count("\n") == 1
    assert not out.exists()


def _cases(doc: dict, v2: dict) -> list[tuple[str, dict, list[str], str]]:
    other_goal = json.loads(json.dumps(doc["scenario"]))
    other_goal["goal"] = [0.45, 0.2]
    other_robot = json.loads(json.dumps(doc))
    other_robot["limits"]["velocity"] = [1.0, 1.0]
    return [
        ("another goal", other_goal, [], "goal:"),
        ("another version", v2["scenario"], [], "version:"),
        ("another robot", doc["scenario"], ["robot"], "limits.velocity:"),
        ("at past the end", doc["scenario"], ["--at", "99"], "at: 99"),
        ("negative at", doc["scenario"], ["--at", "-1"], "--at"),
        ("negative commit", doc["scenario"], ["--commit", "-0.1"], "--commit"),
    ]


@pytest.mark.parametrize(
    "case",
    [
        "another goal",
        "another version",
        "another robot",
        "at past the end",
        "negative at",
        "negative commit",
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(planned, tmp_path, capsys, case):
    doc, v2 = read(planned["default"]), read(planned["arm_post"])
    name, scenario, extra, needle = next(c for c in _cases(doc, v2) if c[0] == case)
    result = str(planned["default"])
    if extra == ["robot"]:
        broken = json.loads(json.dumps(doc))
        broken["limits"]["velocity"] = [1.0, 1.0]
        result, extra = _write(tmp_path / "other_robot.json", broken), []
    at = [] if any(a == "--at" for a in extra) else ["--at", "0.2"]
    cell = _write(tmp_path / "cell.json", scenario)
    out = tmp_path / "new.json"
    code, stdout, err = _run(capsys, result, cell, *at, *extra, "--out", str(out))
    assert code == 2, (name, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err, err
    assert "Traceback" not in err and stdout == ""
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "needle"), [("{", "not JSON"), ('{"version": 1}', "status"), ("[]", "result")]
)
def test_a_file_that_is_not_a_result_exits_2(planned, tmp_path, capsys, text, needle):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    doc = read(planned["default"])
    cell = _write(tmp_path / "cell.json", with_obstacles(doc, *ring(0.1, 0.5, 0.02)))
    out = tmp_path / "new.json"
    code, _, err = _run(capsys, str(bad), cell, "--at", "0.2", "--out", str(out))
    assert code == 2 and needle in err and err.count("\n") == 1
    assert not out.exists()
