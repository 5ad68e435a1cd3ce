import json
import math

import numpy as np
import pytest

from optimization.app.bench.optimize import report, run, summarise
from tests.optimization.cases import EXAMPLE_PATHS, example_scenario, gap_scenario


def test_bench_rows_and_summary():
    gap, gap_path = gap_scenario(6e-4)
    rows = run([example_scenario(), gap], [EXAMPLE_PATHS["roomy"], gap_path])
    assert [r.status for r in rows] == ["optimized", "fallback_toppra"]
    assert all(r.certified for r in rows)
    s = summarise(rows)
    assert s["cases"] == 2 and s["certified_rate"] == 1.0 and s["optimized_rate"] == 0.5
    assert 1.0 <= s["ratio_max"] < 2.0
    assert 0.8 < rows[0].same_path_ratio < 1.6
    assert s["energy_kwh_mean"] == s["energy_j_mean"] / 3.6e6
    assert not any(math.isnan(v) for v in s.values())
    text = report(rows)
    assert "certified 100 %" in text and "[deg/s^3]" in text and "[kWh]" in text
    assert np.isfinite(rows[0].max_jerk_deg_s3) and rows[0].max_jerk_deg_s3 <= 500 * (1 + 1e-9)


def test_golden_records_every_run_and_finds_a_changed_result(tmp_path, capsys):
    from optimization.app.bench.golden import RUNS, compare, main
    from optimization.app.cli import main as cli

    plane = {"parts": ("plane",), "setpoints": False}
    assert main(cli, out=tmp_path / "a", count=2, seed=5, **plane) == 0
    assert main(cli, out=tmp_path / "b", count=2, seed=5, against=tmp_path / "a", **plane) == 0
    recorded = json.loads((tmp_path / "a" / "golden.json").read_text())
    assert len(recorded) == 3 * len(RUNS)  # two generated scenarios and the default one
    assert all(r["rc"] == 0 and "timing" not in r["doc"] for r in recorded.values())
    key = next(iter(recorded))
    recorded[key]["doc"]["path"]["length"] += 1e-12
    (tmp_path / "a" / "golden.json").write_text(json.dumps(recorded))
    assert compare(tmp_path / "b", tmp_path / "a") == [key]
    capsys.readouterr()


@pytest.mark.slow
def test_golden_records_the_arm_cycles_and_set_points(tmp_path, capsys):
    from optimization.app.bench.golden import ARM_RUNS, CYCLE_RUNS, main
    from optimization.app.cli import main as cli

    assert main(cli, out=tmp_path, count=5, seed=3, parts=("arm", "cycle")) == 0
    recorded = json.loads((tmp_path / "golden.json").read_text())
    arm = [k for k in recorded if k.startswith("arm:")]
    cycles = [k for k in recorded if k.startswith("cycle:")]
    # One generated version-2 scenario and the four example scenes; one generated cycle and the
    # two example cycles (those also with the thermal check enforced).
    assert len(arm) == 5 * len(ARM_RUNS)
    assert len(cycles) == 3 * len(CYCLE_RUNS) + 2
    examples = [recorded[k] for k in arm if "arm_" in k] + [
        recorded[k] for k in cycles if "cycle_" in k
    ]
    assert all(r["rc"] == 0 and r["doc"]["version"] == 2 for r in examples)
    assert all("timing" not in (r["doc"] or {}) for r in recorded.values() if "doc" in r)
    setpoints = {k: v for k, v in recorded.items() if k.startswith("setpoints:")}
    assert set(setpoints) == {
        "setpoints:default",
        "setpoints:cycle_low_block",
        "setpoints:cycle_standard",
    }
    assert all(v["rc"] == 0 and len(v["sha256"]) == 64 for v in setpoints.values())
    assert sorted(p.name for p in (tmp_path / "scenarios3d").glob("*.json")) == [
        "arm3d-seed3-000.json"
    ]
    capsys.readouterr()


@pytest.mark.slow
def test_report_bench_prints_time_and_size(capsys):
    from optimization.app.bench.report import main

    assert main(runs=1, duration_s=1.0) == 0
    out = capsys.readouterr().out
    assert "median of 1" in out and "[MB]" in out
