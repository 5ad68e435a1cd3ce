"""Reduce the rows of ``results.csv`` to the figures of ``summary.json``.

Every number here is a plain statistic of the CSV's rows (mean and population standard deviation
``ddof=0``, median, percentiles), so anyone can recompute it from the file; the tables
(:mod:`~optimization.app.bench.tables`) print these numbers and nothing else.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from optimization.app.bench.config import OMPL_PLANNERS
from optimization.app.bench.results import Row

__all__ = ["METHOD_ORDER", "TABLE4_METRICS", "TABLE5_METRICS", "stats", "summarise"]

#: Methods in the order of the paper's tables.
METHOD_ORDER = ("prm", "tpp-star", "tpp")
#: Table 4 columns: summary key, how to read it off a row.
TABLE4_METRICS: dict[str, Callable[[Row], Any]] = {
    "distance_cm": lambda r: None if r["distance_m"] is None else 100.0 * r["distance_m"],
    "points": lambda r: r["points"],
    "max_jerk_deg_s3": lambda r: r["max_jerk_deg_s3"],
    "accel_std_deg_s2": lambda r: r["accel_std_deg_s2"],
    "compute_time_s": lambda r: r["compute_time_s"],
    "paper_energy_kwh": lambda r: r["paper_energy_kwh"],
    "energy_j": lambda r: r["energy_j"],
}
#: Table 5 columns (certified trajectories): those of table 4 and the duration against the bound.
TABLE5_METRICS: dict[str, Callable[[Row], Any]] = {
    **TABLE4_METRICS,
    "duration_s": lambda r: r["duration_s"],
    "duration_over_bound": lambda r: r["duration_over_bound"],
}
#: Relative slack of the "never below the lower bound" check (the certificate's own tolerance).
BOUND_RTOL = 1e-9


def _values(rows: Iterable[Row], get: Callable[[Row], Any]) -> np.ndarray:
    return np.array([v for v in (get(r) for r in rows) if v is not None], dtype=float)


def stats(values: Sequence[float] | np.ndarray) -> dict[str, float | int | None]:
    """``n``, ``mean``, ``std`` (ddof 0), ``median``, ``p95``, ``min``, ``max`` (None if empty)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return dict.fromkeys(("mean", "std", "median", "p95", "min", "max"), None) | {"n": 0}
    return {
        "n": int(x.size),
        "mean": float(np.mean(x)),
        "std": float(np.std(x)),
        "median": float(np.median(x)),
        "p95": float(np.percentile(x, 95)),
        "min": float(np.min(x)),
        "max": float(np.max(x)),
    }


def _select(rows: Sequence[Row], experiment: str, method: str | None = None) -> list[Row]:
    return [
        r
        for r in rows
        if r["experiment"] == experiment and (method is None or r["method"] == method)
    ]


def _table(rows: Sequence[Row], metrics: dict[str, Callable[[Row], Any]]) -> dict[str, Any]:
    return {key: stats(_values(rows, get)) for key, get in metrics.items()}


def summarise(rows: Sequence[Row]) -> dict[str, Any]:
    """Every figure of the run (``summary.json``'s ``results``), from derived rows."""
    out: dict[str, Any] = {}
    ok = [r for r in rows if r["status"] == "ok"]
    out["optimum"] = {
        "length_m": stats(_values(_select(rows, "optimum"), lambda r: r["length_m"])),
        "time_s": stats(_values(_select(rows, "optimum"), lambda r: r["plan_time_s"])),
    }
    out["planners"] = {}
    out["table4"] = {}
    out["table5"] = {}
    for m in METHOD_ORDER:
        plans = _select(rows, "plan", m)
        solved = [r for r in plans if r["status"] == "ok"]
        out["planners"][m] = {
            "cases": len(plans),
            "solved": len(solved),
            "length_ratio": stats(_values(solved, lambda r: r["length_ratio"])),
            "plan_time_s": stats(_values(solved, lambda r: r["plan_time_s"])),
        }
        paper = [r for r in _select(ok, "paper", m)]
        out["table4"][m] = {"cases": len(_select(rows, "paper", m)), "solved": len(paper)}
        out["table4"][m] |= _table(paper, TABLE4_METRICS)
        out["table5"][m] = _trajectories(_select(rows, "trajectory", m))
    out["table5"]["naive"] = _trajectories(_select(rows, "naive"))
    out["ompl"] = _ompl(_select(rows, "ompl"))
    out["spread"] = _spread(_select(rows, "seeds"))
    out["prm_samples"] = {
        str(n): _success(_select(rows, "prm_samples"), "samples", n)
        for n in sorted({r["samples"] for r in _select(rows, "prm_samples")})
    }
    out["alpha"] = {
        repr(a): _success(_select(rows, "alpha"), "alpha", a)
        for a in sorted({r["alpha"] for r in _select(rows, "alpha")})
    }
    out["scaling"] = _scaling(_select(rows, "scaling"))
    out["blocked"] = _blocked(rows)
    return out


def _blocked(rows: Sequence[Row]) -> dict[str, Any]:
    """The figures again on the scenarios whose straight start-goal segment is not free (the
    optimum has a bend): on the others every sensible method finds the segment itself."""
    bent = {r["scenario"] for r in _select(rows, "optimum") if (r["points"] or 0) > 2}
    mine = [r for r in rows if r["scenario"] in bent]
    ratio = {
        m: stats(_values(_select(mine, "plan", m), lambda r: r["length_ratio"]))
        for m in METHOD_ORDER
    }
    plan_time = {
        m: stats(_values(_select(mine, "plan", m), lambda r: r["plan_time_s"]))
        for m in METHOD_ORDER
    }
    bound = {
        m: stats(_values(_select(mine, exp, m), lambda r: r["duration_over_bound"]))
        for exp, m in (("trajectory", "prm"), ("trajectory", "tpp-star"), ("trajectory", "tpp"))
    }
    bound["naive"] = stats(_values(_select(mine, "naive"), lambda r: r["duration_over_bound"]))
    return {
        "scenarios": len(bent),
        "length_ratio": ratio,
        "plan_time_s": plan_time,
        "ompl": _ompl(_select(mine, "ompl")),
        "duration_over_bound": bound,
    }


def _trajectories(rows: Sequence[Row]) -> dict[str, Any]:
    certified = [r for r in rows if r["certified"]]
    below = [
        r["scenario"]
        for r in certified
        if r["lower_bound_s"] is not None
        and r["duration_s"] < r["lower_bound_s"] * (1 - BOUND_RTOL)
    ]
    return {
        "cases": len(rows),
        "certified": len(certified),
        "optimized": sum(r["status"] == "optimized" for r in rows),
        "detours": sum(bool(r["detour"]) for r in rows),
        "below_bound": below,
        "duration_ratio": stats(_values(certified, lambda r: r["duration_ratio"])),
        "optimize_time_s": stats(_values(certified, lambda r: r["optimize_time_s"])),
        **_table(certified, TABLE5_METRICS),
    }


def _ompl(rows: Sequence[Row]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for planner in OMPL_PLANNERS:
        mine = [r for r in rows if r["method"] == planner]
        out[planner] = {}
        for budget in sorted({r["budget_s"] for r in mine}):
            runs = [r for r in mine if r["budget_s"] == budget]
            solved = [r for r in runs if r["status"] == "solved"]
            out[planner][repr(budget)] = {
                "runs": len(runs),
                "success_rate": len(solved) / len(runs),
                "invalid": sum(r["status"] == "invalid" for r in runs),
                "length_ratio": stats(_values(solved, lambda r: r["length_ratio"])),
                "wall_time_s": stats(_values(runs, lambda r: r["wall_time_s"])),
            }
    return out


def _spread(rows: Sequence[Row]) -> dict[str, Any]:
    """Per method, statistics over scenarios of the spread of length over the seeds."""
    out: dict[str, Any] = {}
    for m in METHOD_ORDER:
        by_scenario: dict[str, list[Row]] = {}
        for r in rows:
            if r["method"] == m:
                by_scenario.setdefault(r["scenario"], []).append(r)
        std, span, rate = [], [], []
        for runs in by_scenario.values():
            ratio = _values(runs, lambda r: r["length_ratio"] if r["status"] == "ok" else None)
            rate.append(ratio.size / len(runs))
            if ratio.size:
                std.append(float(np.std(ratio)))
                span.append(float(np.ptp(ratio)))
        out[m] = {
            "scenarios": len(by_scenario),
            "seeds": max((len(v) for v in by_scenario.values()), default=0),
            "success_rate": stats(rate),
            "ratio_std": stats(std),
            "ratio_range": stats(span),
        }
    return out


def _success(rows: Sequence[Row], column: str, value: Any) -> dict[str, Any]:
    runs = [r for r in rows if r[column] == value]
    solved = [r for r in runs if r["status"] == "ok"]
    return {
        "runs": len(runs),
        "success_rate": len(solved) / len(runs) if runs else math.nan,
        "length_ratio": stats(_values(solved, lambda r: r["length_ratio"])),
        "plan_time_s": stats(_values(runs, lambda r: r["plan_time_s"])),
    }


def _scaling(rows: Sequence[Row]) -> dict[str, Any]:
    """Median plan time per grid size and the fitted log-log slope, per method."""
    out: dict[str, Any] = {}
    for m in ("tpp-star", "tpp"):
        mine = [r for r in rows if r["method"] == m and r["status"] == "ok"]
        cells = sorted({r["cells"] for r in mine})
        med = [float(np.median([r["plan_time_s"] for r in mine if r["cells"] == c])) for c in cells]
        slope = float(np.polyfit(np.log(cells), np.log(med), 1)[0]) if len(cells) >= 2 else None
        out[m] = {"cells": cells, "plan_time_median_s": med, "slope": slope}
    return out
