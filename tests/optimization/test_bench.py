import math

import numpy as np

from optimization.bench import report, run, summarise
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
