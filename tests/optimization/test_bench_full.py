"""The full benchmark on three scenarios: files, tables against the CSV, reruns, resume, Dask.

One module-scoped set of runs (trimmed settings: short OMPL budgets, one scaling scene) is shared
by the tests: a process pool, a serial rerun, a resume of the first, and a Dask ``LocalCluster``.
"""

from __future__ import annotations

import csv
import html.parser
import io
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from optimization.app.bench.config import BenchConfig
from optimization.app.bench.figures import FIGURES
from optimization.app.bench.full import OUTPUTS, run_bench
from optimization.app.bench.results import TIMING_COLUMNS, read_rows
from optimization.app.bench.summary import METHOD_ORDER
from optimization.app.bench.tables import FORMATS

pytestmark = pytest.mark.slow

CONFIG = BenchConfig(
    count=3,
    seed=2023,
    repeats=2,
    alphas=(0.0, 4.0),
    prm_seeds=3,
    prm_samples=(100, 500),
    ompl_budgets_s=(0.005, 0.05),
    ompl_seeds=2,
    scale_resolutions_m=(0.01, 0.005),
    scale_count=1,
)
#: Columns that identify an OMPL row (its results depend on wall time and are exempt).
OMPL_KEY = ("task", "scenario", "experiment", "method", "budget_s", "seed")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Pool, serial rerun, resumed and Dask runs of the same settings."""
    import distributed  # the cluster extra (installed with the test extra)

    root = tmp_path_factory.mktemp("bench")
    out: dict[str, Any] = {"root": root}
    out["pool"] = run_bench(CONFIG, root / "pool", workers=2, progress=False)
    out["serial"] = run_bench(CONFIG, root / "serial", workers=1, progress=False)
    before = (root / "pool" / "results.csv").read_bytes()
    out["resumed"] = run_bench(CONFIG, root / "pool", resume=True, progress=False)
    out["csv_unchanged"] = before == (root / "pool" / "results.csv").read_bytes()
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        out["dask"] = run_bench(
            CONFIG, root / "dask", scheduler=cluster.scheduler_address, progress=False
        )
    return out


def _rows(runs: dict[str, Any], name: str) -> list[dict[str, Any]]:
    return read_rows(runs["root"] / name / "results.csv")


def _comparable(rows: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """Rows without wall-clock columns; OMPL rows reduced to what identifies them."""
    out = []
    for r in rows:
        if r["experiment"] == "ompl":
            out.append(tuple(r[k] for k in OMPL_KEY))
        else:
            out.append(tuple(v for k, v in r.items() if k not in TIMING_COLUMNS))
    return out


def test_every_file_is_written_and_parses(runs):
    d = runs["root"] / "pool"
    for name in OUTPUTS:
        assert (d / name).is_file(), name
    rows = _rows(runs, "pool")
    assert {r["experiment"] for r in rows} == {
        "optimum",
        "plan",
        "paper",
        "trajectory",
        "naive",
        "seeds",
        "prm_samples",
        "alpha",
        "scaling",
        "ompl",
    }
    summary = json.loads((d / "summary.json").read_text())  # rewritten by the resumed run
    assert summary["run"]["tasks"] == runs["resumed"]["run"]["tasks"]
    assert runs["pool"]["run"]["tasks"] == {"planned": 3 * 5 + 2, "run": 3 * 5 + 2, "resumed": 0}
    assert summary["run"]["skipped_peers"] == {}
    for name, _, _ in FIGURES:
        data = (d / name).read_bytes()
        assert 0 < len(data) < 200_000, name
        with Image.open(io.BytesIO(data)) as image:
            assert image.format == "PNG"
    page = (d / "index.html").read_text()
    html.parser.HTMLParser().feed(page)  # parses
    assert page.count("src='data:image/png;base64,") == len(FIGURES)
    assert "http://" not in page and "https://" not in page  # self-contained
    for table in ("table4.md", "table5.md"):
        text = (d / table).read_text()
        assert text.startswith("# Table") and "paper" in text and "Timing convention" in text


def _csv_mean(d: Path, experiment: str, method: str, column: str, scale: float = 1.0) -> float:
    """The mean of a column over the matching rows, read with the csv module alone."""
    with (d / "results.csv").open(newline="") as handle:
        values = [
            scale * float(r[column])
            for r in csv.DictReader(handle)
            if r["experiment"] == experiment
            and r["method"] == method
            and r[column] != ""
            and (experiment != "trajectory" or r["certified"] == "true")
        ]
    return float(np.mean(values))


@pytest.mark.parametrize(
    "table, experiment, column, key, scale",
    [
        ("table4.md", "paper", "distance_m", "distance_cm", 100.0),
        ("table4.md", "paper", "points", "points", 1.0),
        ("table4.md", "paper", "max_jerk_deg_s3", "max_jerk_deg_s3", 1.0),
        ("table4.md", "paper", "accel_std_deg_s2", "accel_std_deg_s2", 1.0),
        ("table4.md", "paper", "paper_energy_kwh", "paper_energy_kwh", 1.0),
        ("table5.md", "trajectory", "distance_m", "distance_cm", 100.0),
        ("table5.md", "trajectory", "energy_j", "energy_j", 1.0),
        ("table5.md", "trajectory", "duration_s", "duration_s", 1.0),
        ("table5.md", "trajectory", "duration_over_bound", "duration_over_bound", 1.0),
    ],
)
def test_the_tables_means_are_the_csvs(runs, table, experiment, column, key, scale):
    d = runs["root"] / "pool"
    summary = json.loads((d / "summary.json").read_text())["results"]
    lines = (d / table).read_text().splitlines()
    names = {"prm": "| PRM |", "tpp-star": "| TPP* |", "tpp": "| TPP |"}
    for method in METHOD_ORDER:
        mean = _csv_mean(d, experiment, method, column, scale)
        figure = summary["table4" if table == "table4.md" else "table5"][method][key]
        np.testing.assert_allclose(figure["mean"], mean, rtol=1e-12)
        line = next(x for x in lines if x.startswith(names[method]))
        assert f"| {mean:{FORMATS[key]}} ± " in line, (method, key, line)


def test_a_rerun_with_the_same_seed_gives_the_same_numbers(runs):
    assert _comparable(_rows(runs, "pool")) == _comparable(_rows(runs, "serial"))


def test_resume_does_no_new_work(runs):
    assert runs["resumed"]["run"]["tasks"] == {"planned": 17, "run": 0, "resumed": 17}
    assert runs["csv_unchanged"]


def test_resume_runs_only_what_is_missing(runs, tmp_path):
    d = tmp_path / "partial"
    shutil.copytree(runs["root"] / "pool", d)
    rows = (d / "results.csv").read_text().splitlines()
    kept = [rows[0]] + [x for x in rows[1:] if not x.startswith("alpha:table3-seed2023-001,")]
    assert len(kept) < len(rows)
    (d / "results.csv").write_text("\n".join(kept) + "\n")
    summary = run_bench(CONFIG, d, resume=True, progress=False)
    assert summary["run"]["tasks"]["run"] == 1
    assert _comparable(read_rows(d / "results.csv")) == _comparable(_rows(runs, "pool"))


def test_the_dask_cluster_gives_what_the_process_pool_gives(runs):
    assert _comparable(_rows(runs, "dask")) == _comparable(_rows(runs, "pool"))


def test_the_lower_bound_is_never_above_a_certified_duration(runs):
    checked = 0
    for name in ("pool", "serial", "dask"):
        for r in _rows(runs, name):
            if r["experiment"] in ("trajectory", "naive") and r["certified"]:
                assert r["lower_bound_s"] is not None and r["lower_bound_s"] > 0
                assert r["duration_s"] >= r["lower_bound_s"] * (1 - 1e-9), r
                checked += 1
    assert checked >= 3 * 4 * 3 - 3  # every scenario x (three methods + naive) x three runs


def test_ompl_rows_are_seeded_budgeted_and_never_invalid(runs):
    ompl = [r for r in _rows(runs, "pool") if r["experiment"] == "ompl"]
    assert len(ompl) == 3 * 4 * len(CONFIG.ompl_budgets_s) * CONFIG.ompl_seeds
    assert {r["status"] for r in ompl} <= {"solved", "failed"}
    solved = [r for r in ompl if r["status"] == "solved"]
    assert solved and all(r["length_ratio"] >= 1 - 1e-3 for r in solved)


def test_tpp_has_zero_spread_over_reruns(runs):
    spread = runs["pool"]["results"]["spread"]
    assert spread["tpp"]["ratio_range"]["max"] == 0.0
    assert spread["tpp-star"]["ratio_range"]["max"] == 0.0
    assert spread["prm"]["seeds"] == CONFIG.prm_seeds
