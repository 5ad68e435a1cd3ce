"""The benchmark's figures as PNG bytes (matplotlib's object API and Agg; no pyplot state).

Each function takes the derived rows of ``results.csv`` (and the summary where it needs fitted
values) and returns one PNG. :data:`FIGURES` lists them with their file names and captions.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from optimization.app.bench.config import OMPL_PLANNERS
from optimization.app.bench.results import Row
from optimization.app.bench.summary import METHOD_ORDER, TABLE4_METRICS, TABLE5_METRICS
from tpp.paper import TABLE4

__all__ = ["FIGURES", "render_all"]

_LABEL = {"prm": "PRM", "tpp-star": "TPP*", "tpp": "TPP", "naive": "polyline"}
_COLOUR = {"prm": "tab:blue", "tpp-star": "tab:green", "tpp": "tab:purple", "naive": "tab:gray"}
_DPI = 90


def _figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=_DPI, layout="constrained")


def _png(fig: Any) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=_DPI)
    return buffer.getvalue()


def _of(
    rows: Sequence[Row], experiment: str, method: str, get: Callable[[Row], Any]
) -> list[float]:
    return [
        float(v)
        for r in rows
        if r["experiment"] == experiment and r["method"] == method
        for v in [get(r)]
        if v is not None
    ]


def _boxes(
    rows: Sequence[Row],
    panels: Sequence[tuple[str, str]],
    groups: Sequence[tuple[str, str]],
    metrics: dict[str, Callable[[Row], Any]],
    *,
    paper: bool,
    title: str,
    log: frozenset[str] = frozenset(),
) -> bytes:
    """Box plots, one panel per metric, one box per (experiment, method) group."""
    fig = _figure(12, 6.5)
    axes = fig.subplots(2, (len(panels) + 1) // 2).ravel()
    for ax, (key, label) in zip(axes, panels, strict=False):
        data = [_of(rows, exp, m, metrics[key]) for exp, m in groups]
        names = [_LABEL["naive" if exp == "naive" else m] for exp, m in groups]
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=names, widths=0.5)
        if paper and key in _PAPER:
            for i, (_, m) in enumerate(groups):
                p = getattr(TABLE4[m], _PAPER[key])
                ax.errorbar(i + 1.35, p.mean, yerr=p.std, fmt="s", color="tab:red", ms=4)
        if key in log:
            ax.set_yscale("log")
        ax.set_title(label + (" (log)" if key in log else ""), fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=11)
    return _png(fig)


_PAPER = {
    "distance_cm": "distance_cm",
    "points": "points",
    "max_jerk_deg_s3": "max_jerk_deg_s3",
    "accel_std_deg_s2": "accel_std_deg_s2",
    "compute_time_s": "compute_time_s",
    "paper_energy_kwh": "energy_kwh",
}


def fig9(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """The paper's Fig. 9: box plots of the table 4 metrics per method (paper in red)."""
    panels = [
        ("distance_cm", "distance [cm]"),
        ("points", "path points"),
        ("max_jerk_deg_s3", "max jerk [deg/s^3] (1 s/point)"),
        ("accel_std_deg_s2", "accel. std [deg/s^2] (1 s/point)"),
        ("compute_time_s", "computing time [s]"),
        ("paper_energy_kwh", "energy [kWh] (Eq. 6-7)"),
    ]
    groups = [("paper", m) for m in METHOD_ORDER]
    title = "Planned paths like the paper's Fig. 9 (red: the paper's mean ± std)"
    log = frozenset({"compute_time_s", "paper_energy_kwh"})  # ours and the paper's far apart
    return _boxes(rows, panels, groups, TABLE4_METRICS, paper=True, title=title, log=log)


def trajectory_boxes(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """Box plots of the certified trajectories' metrics per method and the naive polyline."""
    panels = [
        ("duration_s", "duration [s]"),
        ("duration_over_bound", "duration / ruckig lower bound"),
        ("max_jerk_deg_s3", "max jerk [deg/s^3] (limit 500)"),
        ("accel_std_deg_s2", "accel. std [deg/s^2]"),
        ("energy_j", "energy [J] (consistent model)"),
        ("compute_time_s", "plan + optimise [s]"),
    ]
    groups = [("trajectory", m) for m in METHOD_ORDER] + [("naive", "tpp")]
    title = "Certified trajectories at the arm's limits"
    return _boxes(rows, panels, groups, TABLE5_METRICS, paper=False, title=title)


def alpha_figure(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """Median length / optimum against alpha, plan time on a second axis."""
    fig = _figure(7, 4.2)
    ax = fig.subplots()
    alphas = sorted({r["alpha"] for r in rows if r["experiment"] == "alpha"})
    ratio = [_where(rows, "alpha", "tpp", "alpha", a, "length_ratio") for a in alphas]
    times = [_where(rows, "alpha", "tpp", "alpha", a, "plan_time_s") for a in alphas]
    x = np.arange(len(alphas))
    ax.plot(x, [np.median(v) for v in ratio], "o-", color="tab:purple", label="median")
    ax.fill_between(
        x,
        [np.percentile(v, 25) for v in ratio],
        [np.percentile(v, 75) for v in ratio],
        color="tab:purple",
        alpha=0.2,
        label="25-75 %",
    )
    ax.set_xticks(x, [f"{a:g}" for a in alphas])
    ax.set_xlabel("alpha [1 cm units] (0 = TPP*)")
    ax.set_ylabel("path length / exact optimum")
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(x, [1e3 * np.median(v) for v in times], "s--", color="tab:orange", label="plan time")
    twin.set_ylabel("median plan time [ms]", color="tab:orange")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("TPP: the single parameter alpha", fontsize=11)
    return _png(fig)


def _where(
    rows: Sequence[Row], experiment: str, method: str, column: str, value: Any, key: str
) -> list[float]:
    """``key`` of the successful rows of ``experiment`` and ``method`` whose ``column`` is
    ``value``."""
    return [
        float(r[key])
        for r in rows
        if r["experiment"] == experiment
        and r["method"] == method
        and r[column] == value
        and r["status"] == "ok"
        and r[key] is not None
    ]


def scaling_figure(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """Plan time against the number of cells, log-log, with the fitted slopes."""
    fig = _figure(7, 4.2)
    ax = fig.subplots()
    for m in ("tpp-star", "tpp"):
        s = summary["scaling"][m]
        if not s["cells"]:
            continue
        for c in s["cells"]:
            pts = _where(rows, "scaling", m, "cells", c, "plan_time_s")
            ax.scatter([c] * len(pts), pts, s=8, color=_COLOUR[m], alpha=0.35)
        slope = f", slope {s['slope']:.2f}" if s["slope"] is not None else ""
        ax.loglog(
            s["cells"],
            s["plan_time_median_s"],
            "o-",
            color=_COLOUR[m],
            label=f"{_LABEL[m]} median{slope}",
        )
    ax.set_xlabel("grid cells (60 x 60 to 600 x 600)")
    ax.set_ylabel("plan time [s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("Plan time against grid size, same scenes", fontsize=11)
    return _png(fig)


def bound_figure(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """Each certified trajectory's duration against its ruckig lower bound."""
    fig = _figure(7, 4.6)
    ax = fig.subplots()
    top = 0.0
    for exp, m in [("trajectory", "tpp"), ("naive", "tpp"), ("trajectory", "prm")]:
        pick = [
            r
            for r in rows
            if r["experiment"] == exp
            and r["method"] == m
            and r["certified"]
            and r["lower_bound_s"] is not None
        ]
        if not pick:
            continue
        x = [r["lower_bound_s"] for r in pick]
        y = [r["duration_s"] for r in pick]
        top = max(top, *x, *y)
        name = "TPP polyline, stop at vertices" if exp == "naive" else f"{_LABEL[m]} optimised"
        ratio = np.median(np.divide(y, x))
        ax.scatter(
            x,
            y,
            s=12,
            color=_COLOUR["naive" if exp == "naive" else m],
            alpha=0.7,
            label=f"{name} (median ratio {ratio:.3f})",
        )
    ax.plot([0, top], [0, top], "k--", lw=1, label="duration = lower bound")
    ax.set_xlabel("ruckig lower bound [s] (each joint alone, rest to rest, v/a/j limits)")
    ax.set_ylabel("certified duration [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Duration against a strict lower bound, per scenario", fontsize=11)
    return _png(fig)


def prm_figure(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """PRM's success rate against samples, and the spread of length over seeds per method."""
    fig = _figure(11, 4.2)
    left, right = fig.subplots(1, 2)
    samples = sorted(int(k) for k in summary["prm_samples"])
    rate = [100 * summary["prm_samples"][str(n)]["success_rate"] for n in samples]
    left.semilogx(samples, rate, "o-", color=_COLOUR["prm"])
    left.set_xlabel("PRM samples (radius 10 cm)")
    left.set_ylabel("success rate [%] (scenarios x seeds)")
    left.set_ylim(0, 105)
    left.grid(alpha=0.3, which="both")
    left.set_title("PRM: success against samples", fontsize=11)
    seeds = summary["spread"]["prm"]["seeds"]
    for m in METHOD_ORDER:
        by: dict[str, list[float]] = {}
        for r in rows:
            if r["experiment"] == "seeds" and r["method"] == m and r["length_ratio"] is not None:
                by.setdefault(r["scenario"], []).append(r["length_ratio"])
        span = sorted((float(np.ptp(v)) for v in by.values()), reverse=True)
        right.plot(
            np.arange(1, len(span) + 1),
            span,
            "-",
            color=_COLOUR[m],
            lw=2,
            label=f"{_LABEL[m]} (max {max(span, default=0.0):.3g})",
        )
    right.set_yscale("symlog", linthresh=1e-3)
    right.set_xlabel("scenario, by decreasing spread")
    right.set_ylabel(f"range of length / optimum over {seeds} seeds")
    right.grid(alpha=0.3)
    right.legend(fontsize=8)
    right.set_title(f"Spread over {seeds} seeds (TPP, TPP*: reruns)", fontsize=11)
    return _png(fig)


def ompl_figure(rows: Sequence[Row], summary: dict[str, Any]) -> bytes:
    """Median length / optimum against median wall time on the blocked scenarios: OMPL per
    budget (labelled with its success rate), TPP, TPP*, PRM."""
    blocked = summary["blocked"]
    fig = _figure(7.5, 4.6)
    ax = fig.subplots()
    colours = dict(
        zip(OMPL_PLANNERS, ("tab:red", "tab:orange", "tab:olive", "tab:cyan"), strict=True)
    )
    for planner, budgets in blocked["ompl"].items():
        pts = [
            (f["wall_time_s"]["median"], f["length_ratio"]["median"], f["success_rate"])
            for f in budgets.values()
            if f["length_ratio"]["median"] is not None
        ]
        if not pts:
            continue
        xs, ys, _ = zip(*pts, strict=True)
        ax.plot(xs, ys, "o-", color=colours[planner], label=f"OMPL {planner}")
        for x, y, r in pts:
            ax.annotate(
                f"{100 * r:.0f} %",
                (x, y),
                fontsize=7,
                xytext=(4, 3),
                textcoords="offset points",
                color=colours[planner],
            )
    for m in METHOD_ORDER:
        ratio, seconds = blocked["length_ratio"][m]["median"], blocked["plan_time_s"][m]["median"]
        if ratio is not None:
            ax.plot(seconds, ratio, "*", ms=12, color=_COLOUR[m], label=_LABEL[m])
    ax.set_xscale("log")
    ax.set_xlabel("median wall time [s] (OMPL budgets 5, 50, 500 ms; % = solved runs)")
    ax.set_ylabel("median length / exact optimum (solved runs)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(
        f"Length against time, the {blocked['scenarios']} scenarios whose straight line is blocked",
        fontsize=10,
    )
    return _png(fig)


#: ``(file name, caption, function)`` of every figure.
FIGURES: tuple[tuple[str, str, Callable[[Sequence[Row], dict[str, Any]], bytes]], ...] = (
    ("fig9_boxplots.png", "Planned paths: the paper's metrics per method (cf. its Fig. 9)", fig9),
    (
        "trajectories.png",
        "Certified trajectories per method and the naive polyline",
        trajectory_boxes,
    ),
    ("alpha.png", "TPP: length / optimum and plan time against alpha", alpha_figure),
    ("scaling.png", "Plan time against grid cells (log-log, fitted slope)", scaling_figure),
    ("duration_bound.png", "Trajectory duration against its ruckig lower bound", bound_figure),
    ("prm.png", "PRM: success against samples; spread over seeds", prm_figure),
    (
        "ompl.png",
        "Length / optimum against time (blocked scenarios): OMPL, TPP, TPP*, PRM",
        ompl_figure,
    ),
)


def render_all(rows: Sequence[Row], summary: dict[str, Any]) -> dict[str, bytes]:
    """Every figure of :data:`FIGURES` as ``{file name: PNG bytes}``."""
    return {name: fn(rows, summary) for name, _, fn in FIGURES}
