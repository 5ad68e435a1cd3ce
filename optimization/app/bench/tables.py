"""The benchmark's tables, from :func:`~optimization.app.bench.summary.summarise`'s figures.

One :class:`Table` value renders to Markdown (``table4.md``, ``table5.md``, the docs) and to HTML
(``index.html``). Cells show ``mean ± std`` with the digits of :data:`FORMATS`; the paper's
numbers (:data:`tpp.paper.TABLE4`) sit in the column after ours. Each table carries a line on the
timing convention behind its numbers.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from optimization.app.bench.config import OMPL_PLANNERS, BenchConfig
from optimization.app.bench.summary import METHOD_ORDER
from scara import Scara
from tpp.paper import SECONDS_PER_POINT, TABLE4, PaperFigure

__all__ = [
    "FORMATS",
    "Table",
    "cell",
    "limits_text",
    "ompl_table",
    "planner_table",
    "table4",
    "table5",
]

#: Format of each metric's numbers in the tables.
FORMATS = {
    "distance_cm": ".2f",
    "points": ".2f",
    "max_jerk_deg_s3": ".2f",
    "accel_std_deg_s2": ".2f",
    "compute_time_s": ".4f",
    "paper_energy_kwh": ".3g",
    "energy_j": ".3f",
    "duration_s": ".3f",
    "duration_over_bound": ".3f",
}
_HEAD = {
    "distance_cm": "distance [cm]",
    "points": "points",
    "max_jerk_deg_s3": "max jerk [deg/s^3]",
    "accel_std_deg_s2": "accel. std [deg/s^2]",
    "compute_time_s": "computing time [s]",
    "paper_energy_kwh": "energy [kWh] (Eq. 6-7)",
    "energy_j": "energy [J] (consistent)",
    "duration_s": "duration [s]",
    "duration_over_bound": "duration / lower bound",
}
_PAPER_FIELD = {
    "distance_cm": "distance_cm",
    "points": "points",
    "max_jerk_deg_s3": "max_jerk_deg_s3",
    "accel_std_deg_s2": "accel_std_deg_s2",
    "compute_time_s": "compute_time_s",
    "paper_energy_kwh": "energy_kwh",
}
_NAMES = {"prm": "PRM", "tpp-star": "TPP*", "tpp": "TPP", "naive": "TPP polyline, stop at vertices"}


@dataclass(frozen=True)
class Table:
    """A titled table with notes below it."""

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    notes: tuple[str, ...] = ()

    def markdown(self, level: int = 2) -> str:
        """GitHub-flavoured Markdown, with the title as a heading of ``level``."""
        lines = [f"{'#' * level} {self.title}", ""]
        lines.append("| " + " | ".join(self.header) + " |")
        lines.append("|" + "|".join(" --- " for _ in self.header) + "|")
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        if self.notes:
            lines.append("")
            lines += [f"{note}" if note.startswith("- ") else f"- {note}" for note in self.notes]
        return "\n".join(lines) + "\n"

    def html(self) -> str:
        """An HTML ``<section>`` with the title, the table and the notes."""
        esc = html.escape
        head = "".join(f"<th>{esc(h)}</th>" for h in self.header)
        body = "".join(
            "<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in self.rows
        )
        notes = "".join(f"<li>{esc(n.removeprefix('- '))}</li>" for n in self.notes)
        return (
            f"<section><h2>{esc(self.title)}</h2><table><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table><ul class='notes'>{notes}</ul></section>"
        )


def cell(figure: Mapping[str, Any] | None, key: str) -> str:
    """``mean ± std`` of a summary figure in the metric's format, ``-`` when empty."""
    if not figure or figure.get("mean") is None:
        return "-"
    fmt = FORMATS[key]
    return f"{figure['mean']:{fmt}} ± {figure['std']:{fmt}}"


def _paper(figure: PaperFigure, key: str) -> str:
    fmt = FORMATS[key]
    return f"{figure.mean:{fmt}} ± {figure.std:{fmt}}"


def _columns(keys: Sequence[str], with_paper: bool) -> list[str]:
    out = []
    for key in keys:
        out.append(_HEAD[key])
        if with_paper and key in _PAPER_FIELD:
            out.append("paper")
    return out


def _cells(figures: Mapping[str, Any], method: str, keys: Sequence[str]) -> list[str]:
    out = []
    for key in keys:
        out.append(cell(figures.get(key), key))
        if key in _PAPER_FIELD:
            row = TABLE4.get(method)
            out.append(_paper(getattr(row, _PAPER_FIELD[key]), key) if row else "-")
    return out


_TABLE4_KEYS = (
    "distance_cm",
    "points",
    "max_jerk_deg_s3",
    "accel_std_deg_s2",
    "compute_time_s",
    "paper_energy_kwh",
    "energy_j",
)


def table4(results: Mapping[str, Any], config: BenchConfig) -> Table:
    """The paper's table 4 (and table 5's energy) for the planners' paths."""
    rows = []
    for m in METHOD_ORDER:
        t = results["table4"][m]
        rows.append((_NAMES[m], f"{t['solved']}/{t['cases']}", *_cells(t, m, _TABLE4_KEYS)))
    optimum = results["optimum"]["length_m"]
    if optimum.get("mean") is not None:
        opt = {"mean": 100 * optimum["mean"], "std": 100 * optimum["std"]}
        rows.append(("exact optimum", "-", cell(opt, "distance_cm"), *["-"] * 12))
    return Table(
        title="Table 4: planned paths, mean ± std over the scenarios (ours | the paper)",
        header=("method", "solved", *_columns(_TABLE4_KEYS, True)),
        rows=tuple(rows),
        notes=(
            f"Timing convention: the paper's path points (waypoints='paper', roadmap nodes "
            f"within 3.5 cm) read as joint set-points {SECONDS_PER_POINT:g} s apart "
            "(tpp.paper.SECONDS_PER_POINT), derivatives by finite differences; the paper "
            "does not state its own.",
            f"Computing time: median of {config.repeats} runs of plan_path (free space "
            "included) after one untimed run, one process, this machine; the paper's is its "
            "own machine's.",
            "Energy: sum over joints of the integral of |tau qd| dt; [kWh] with the paper's "
            "Eq. 6-7 torques (its gravity terms included, like its table 5), [J] with the "
            "consistent model (no gravity torque about vertical axes).",
            "PRM: seed 0, 500 samples, 10 cm radius; TPP: alpha "
            f"{config.alpha:g}. std is the population std (ddof 0).",
        ),
    )


_TABLE5_KEYS = (*_TABLE4_KEYS, "duration_s", "duration_over_bound")


def limits_text(robot: Scara | None = None) -> str:
    """The arm's motion limits as the tables state them (joint 1's; both joints share them)."""
    arm = robot or Scara()
    deg = 180.0 / math.pi
    return (
        f"{arm.velocity[0] * deg:g} deg/s, {arm.acceleration[0] * deg:g} deg/s^2, "
        f"{arm.jerk[0] * deg:g} deg/s^3, torque {arm.torque[0]:g}/{arm.torque[1]:g} N m"
    )


def table5(results: Mapping[str, Any], robot_limits: str | None = None) -> Table:
    """The certified trajectories of the optimisation stage, per method, and the naive peer."""
    robot_limits = robot_limits or limits_text()
    rows = []
    for m in (*METHOD_ORDER, "naive"):
        t = results["table5"][m]
        paper_row = "tpp" if m == "naive" else m
        rows.append(
            (
                _NAMES[m],
                f"{t['certified']}/{t['cases']}",
                *_cells(t, paper_row, _TABLE5_KEYS),
            )
        )
    return Table(
        title="Table 5: certified trajectories, mean ± std over the scenarios (ours | the paper)",
        header=("method", "certified", *_columns(_TABLE5_KEYS, True)),
        rows=tuple(rows),
        notes=(
            "Timing convention: each planner's shortcut path turned into a certified "
            f"rest-to-rest trajectory at the arm's limits ({robot_limits}), sampled every 10 ms "
            "with analytic derivatives; 'points' counts the path's waypoints. The paper's "
            "columns are its tables 4 and 5 (its untimed path points; see table4.md).",
            "Computing time: plan (median of the timed runs) + optimisation stage (one run after "
            "the process's warm-up), this machine.",
            "Lower bound: ruckig's time-optimal jerk-limited rest-to-rest motion of each joint "
            "between the trajectory's own first and last joint positions, same velocity, "
            "acceleration and jerk limits, no obstacles, no torque limit.",
            "Last row (a peer): the TPP polyline followed exactly, stopping at each vertex "
            "(optimization.plane.pipeline.follow_polyline); the paper's columns repeat TPP's.",
        ),
    )


def planner_table(results: Mapping[str, Any]) -> Table:
    """Length against the exact optimum and plan time, per planner."""
    rows = []
    blocked = results["blocked"]
    for m in METHOD_ORDER:
        p = results["planners"][m]
        r, t = p["length_ratio"], p["plan_time_s"]
        b = _ratio(blocked["length_ratio"][m])
        rows.append((_NAMES[m], f"{p['solved']}/{p['cases']}", *_ratio(r), b[0], b[2], *_ms(t)))
    return Table(
        title="Path length / exact Euclidean optimum (shortcut waypoints) and plan time",
        header=(
            "method",
            "solved",
            "median",
            "p95",
            "max",
            "median, blocked",
            "max, blocked",
            "time median [ms]",
            "time p95 [ms]",
        ),
        rows=tuple(rows),
        notes=(
            "Optimum: tpp.plane.visibility.shortest_path (exact on 64-gon arcs, a hair short).",
            f"blocked: the {blocked['scenarios']} scenarios whose straight start-goal segment "
            "is not free (elsewhere every method finds the segment itself, ratio 1).",
        ),
    )


def _ratio(figure: Mapping[str, Any]) -> tuple[str, str, str]:
    if figure.get("median") is None:
        return ("-", "-", "-")
    return tuple(f"{figure[k]:.4f}" for k in ("median", "p95", "max"))  # type: ignore[return-value]


def _ms(figure: Mapping[str, Any]) -> tuple[str, str]:
    if figure.get("median") is None:
        return ("-", "-")
    return (f"{1e3 * figure['median']:.2f}", f"{1e3 * figure['p95']:.2f}")


def ompl_table(results: Mapping[str, Any], config: BenchConfig) -> Table:
    """OMPL's planners against the budget: success, length / optimum, wall time."""
    rows = []
    blocked = results["blocked"]["ompl"]
    for planner in OMPL_PLANNERS:
        for budget, f in results["ompl"].get(planner, {}).items():
            b = blocked.get(planner, {}).get(budget)
            rows.append(
                (
                    planner,
                    f"{1e3 * float(budget):g}",
                    f"{100 * f['success_rate']:.1f} %",
                    *_ratio(f["length_ratio"]),
                    f"{100 * b['success_rate']:.1f} %" if b else "-",
                    _ratio(b["length_ratio"])[0] if b else "-",
                    *_ms(f["wall_time_s"]),
                )
            )
    return Table(
        title="OMPL with this toolkit's exact validity checker and motion validator",
        header=(
            "planner",
            "budget [ms]",
            "success",
            "ratio median",
            "ratio p95",
            "ratio max",
            "success, blocked",
            "ratio median, blocked",
            "wall median [ms]",
            "wall p95 [ms]",
        ),
        rows=tuple(rows),
        notes=(
            f"Success: an exact solution within the budget ({config.ompl_seeds} seeds per "
            "scenario); ratios over "
            "the solved runs; rrtconnect is simplified (PathSimplifier.simplifyMax) and stops "
            "at its first solution; wall time includes set-up and simplification.",
        ),
    )
