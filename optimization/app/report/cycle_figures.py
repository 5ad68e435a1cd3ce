"""A cycle's figures: each leg's timeline and the whole cycle's strip.

Per leg a timeline (:func:`leg_timeline_figure`): the joints against time as every report shows
them (:func:`.joints.plot_rows`), the vertical depart and approach shaded (:func:`vertical_ends`),
and a strip of which limit is active when (:func:`optimization.cycle.activity.active_limits`);
and the whole cycle's strip (:func:`cycle_strip_figure`): the legs and the dwells one after
another, with the limits active along each leg. Made with :class:`matplotlib.figure.Figure`
directly (no pyplot, no global state).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.motion import Motion
from optimization.cycle.activity import Activity, LimitKind
from optimization.cycle.legs import LegMotion
from optimization.cycle.plan import CycleResult
from scara.bodies import MOVING_BODIES

from .joints import arm_rows, plot_rows
from .shapes import JOINT_RGB

__all__ = ["KIND_RGB", "VerticalEnds", "cycle_strip_figure", "leg_timeline_figure", "vertical_ends"]

Array = NDArray[np.float64]

#: The colour of each kind of limit in the strips.
KIND_RGB: dict[LimitKind, tuple[float, float, float]] = {
    LimitKind.VELOCITY: (0.12, 0.47, 0.71),
    LimitKind.ACCELERATION: (1.0, 0.5, 0.05),
    LimitKind.JERK: (0.58, 0.4, 0.74),
    LimitKind.TORQUE: (0.84, 0.15, 0.16),
    LimitKind.CLEARANCE: (0.17, 0.63, 0.17),
}
_JOINTS = ("theta1", "theta2", "d3")
_DEPART_RGBA = (0.3, 0.6, 0.95, 0.18)
_APPROACH_RGBA = (0.95, 0.6, 0.2, 0.2)
_DWELL_RGB = (0.75, 0.75, 0.75)
#: Joints 1-2 rest while within this of their end values [rad] and this fast [rad/s].
_REST_RAD = 1e-9
_REST_RAD_S = 1e-12


@dataclass(frozen=True)
class VerticalEnds:
    """When a leg's joints 1-2 start and stop: before ``depart_s`` and after ``approach_s``
    only joint 3 moves (the vertical depart and approach) [s]."""

    depart_s: float
    approach_s: float
    duration_s: float


def vertical_ends(motion: Motion) -> VerticalEnds:
    """Find the instants joints 1-2 leave their start and reach their end.

    Joints 1-2 rest while both are within ``1e-9`` rad of the end value and their speeds
    within ``1e-12`` rad/s of 0; each edge is bisected to 1e-9 s inside a grid of 2000 steps.
    A jerk-limited start from rest is seen about ``sqrt(2e-12 / jerk)`` late (under 1 us).

    Parameters
    ----------
    motion : Motion
        A leg's motion, ``q = [theta1, theta2, d3]``, from rest to rest.

    Returns
    -------
    VerticalEnds
        ``depart_s == duration_s`` (and ``approach_s == 0``) when joints 1-2 never move.
    """
    duration = float(motion.duration_s)
    q0 = motion.evaluate([0.0])[0][0, :2]
    q1 = motion.evaluate([duration])[0][0, :2]

    def away(t: ArrayLike, ref: Array) -> NDArray[np.bool_]:
        q, qd = motion.evaluate(t)[:2]
        off = np.max(np.abs(q[:, :2] - ref), axis=1) > _REST_RAD
        return np.asarray(off | (np.max(np.abs(qd[:, :2]), axis=1) > _REST_RAD_S))

    def edge(lo: float, hi: float, ref: Array, leaving: bool) -> float:
        """The instant in ``[lo, hi]`` where resting at ``ref`` ends (``leaving``) or begins."""
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            if bool(away([mid], ref)[0]) == leaving:
                hi = mid
            else:
                lo = mid
        return lo if leaving else hi

    t = np.linspace(0.0, duration, 2001)
    moved = np.flatnonzero(away(t, q0))
    if moved.size == 0:
        return VerticalEnds(duration, 0.0, duration)
    unsettled = np.flatnonzero(away(t, q1))
    depart = edge(float(t[max(moved[0] - 1, 0)]), float(t[moved[0]]), q0, True)
    last = unsettled[-1]
    approach = edge(float(t[last]), float(t[min(last + 1, t.size - 1)]), q1, False)
    return VerticalEnds(depart, approach, duration)


def _runs(t: Array, mask: NDArray[np.bool_]) -> list[tuple[float, float]]:
    """``(start, width)`` of the time spans the ``True`` samples stand for (each sample half of
    each interval next to it, as :mod:`optimization.cycle.activity` weighs them) [s]."""
    if t.size == 0 or not mask.any():
        return []
    edges = np.concatenate([[t[0]], 0.5 * (t[1:] + t[:-1]), [t[-1]]])
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    change = np.diff(padded)
    starts, ends = np.flatnonzero(change == 1), np.flatnonzero(change == -1)
    return [
        (float(edges[a]), float(edges[b] - edges[a])) for a, b in zip(starts, ends, strict=True)
    ]


def _shade_ends(ax: Any, ends: VerticalEnds) -> None:
    ax.axvspan(0.0, ends.depart_s, color=_DEPART_RGBA, lw=0)
    ax.axvspan(ends.approach_s, ends.duration_s, color=_APPROACH_RGBA, lw=0)


def leg_timeline_figure(index: int, lm: LegMotion, activity: Activity) -> Any:
    """A leg's joints against time, its vertical ends shaded, and which limit is active when.

    Parameters
    ----------
    index : int
        The leg's place in the cycle, from 0 (the title counts from 1).
    lm : LegMotion
    activity : Activity
        :func:`optimization.cycle.activity.active_limits` of ``lm.optimized.certified_motion``.

    Returns
    -------
    matplotlib.figure.Figure
        Three rows: theta1 and theta2 [deg]; d3 [m] (down); per kind of limit three thin bars,
        one per joint (per body for clearance), filled where it is active.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    motion = lm.optimized.certified_motion
    ends = vertical_ends(motion)
    t = activity.t_s
    q = motion.evaluate(t)[0]
    summary = activity.summary()
    fig = Figure(figsize=(8.4, 7.0), layout="constrained")
    top, mid, strip = fig.subplots(3, 1, sharex=True, height_ratios=(3.0, 2.0, 3.2))
    rows = [dataclasses.replace(row, legend=False) for row in arm_rows(q)]
    plot_rows((top, mid), t, rows, fontsize=7)
    for ax in (top, mid):
        _shade_ends(ax, ends)
    handles, _ = top.get_legend_handles_labels()
    handles += [
        Patch(color=_DEPART_RGBA, label=f"vertical depart ({ends.depart_s:.3f} s)"),
        Patch(
            color=_APPROACH_RGBA,
            label=f"vertical approach ({ends.duration_s - ends.approach_s:.3f} s)",
        ),
    ]
    top.legend(handles=handles, loc="best", fontsize=7)
    mid.legend(loc="best", fontsize=7)

    kinds = list(LimitKind)
    for row, kind in enumerate(kinds):
        y0 = len(kinds) - 1 - row
        mask = activity.active[kind]
        for j in range(mask.shape[1]):
            bars = _runs(t, mask[:, j])
            if bars:
                strip.broken_barh(bars, (y0 + 0.1 + 0.27 * j, 0.24), color=JOINT_RGB[j], lw=0)
    strip.set_yticks(
        [len(kinds) - 1 - r + 0.5 for r in range(len(kinds))],
        [f"{k.value} {100.0 * summary.kinds[k].share:.0f}%" for k in kinds],
        fontsize=8,
    )
    strip.set_ylim(0.0, len(kinds))
    _shade_ends(strip, ends)
    strip.grid(True, axis="x", lw=0.3, alpha=0.5)
    strip.legend(
        handles=[
            *(
                Patch(color=JOINT_RGB[j], label=f"{_JOINTS[j]} / {b}")
                for j, b in enumerate(MOVING_BODIES)
            )
        ],
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        fontsize=7,
        frameon=False,
        title="joint / body",
        title_fontsize=7,
    )
    strip.set_xlabel("time in the leg [s]")
    strip.set_xlim(0.0, max(ends.duration_s, 1e-9))
    first = summary.first_to_relax
    strip.set_title(
        f"Active limits (>= {100 * activity.ratio:.0f}% of a bound; clearance within "
        f"{1e3 * activity.clearance_band_m:.0f} mm of the margin); first to relax: "
        f"{first.value if first is not None else 'none'}",
        fontsize=8,
    )
    blend = f"arch, blend {lm.blend:g}" if lm.blend is not None else lm.optimized.route_name
    fig.suptitle(
        f"Leg {index + 1}: {lm.leg.start.id} to {lm.leg.end.id}, {lm.duration_s:.3f} s, "
        f"payload {lm.leg.payload_kg:g} kg, traverse at z = {lm.plan.tip_z_m:.3f} m ({blend})",
        fontsize=10,
    )
    return fig


def cycle_strip_figure(
    result: CycleResult, activities: Sequence[Activity], dwells_s: Sequence[float]
) -> Any:
    """The whole cycle on one clock: legs and dwells, and which limit is active when.

    Parameters
    ----------
    result : CycleResult
    activities : sequence of Activity
        One per leg, in order.
    dwells_s : sequence of float
        The rest after each leg [s] (:func:`optimization.app.report.cycle.cycle_dwells_s`).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 3.4), layout="constrained")
    ax = fig.add_subplot()
    kinds = list(LimitKind)
    top = len(kinds)
    start = 0.0
    for k, (lm, act, dwell) in enumerate(zip(result.legs, activities, dwells_s, strict=True)):
        duration = lm.duration_s
        ax.broken_barh([(start, duration)], (top + 0.15, 0.7), color=(0.55, 0.7, 0.9), lw=0)
        ax.text(
            start + duration / 2,
            top + 0.5,
            f"{k + 1}: {lm.leg.start.id} to {lm.leg.end.id}",
            ha="center",
            va="center",
            fontsize=8,
        )
        for row, kind in enumerate(kinds):
            bars = _runs(act.t_s, np.asarray(act.active[kind].any(axis=1)))
            shifted = [(start + a, w) for a, w in bars]
            ax.broken_barh(shifted, (top - 1 - row + 0.15, 0.7), color=KIND_RGB[kind], lw=0)
        start += duration
        if dwell > 0:
            ax.broken_barh([(start, dwell)], (0.0, top + 1.0), color=_DWELL_RGB, alpha=0.5, lw=0)
        start += dwell
    ax.set_yticks(
        [top - 1 - r + 0.5 for r in range(top)] + [top + 0.5],
        [k.value for k in kinds] + ["legs"],
        fontsize=8,
    )
    ax.set_ylim(0.0, top + 1.0)
    ax.set_xlim(0.0, max(start, 1e-9))
    ax.set_xlabel("time in the cycle [s]")
    ax.grid(True, axis="x", lw=0.3, alpha=0.5)
    ax.set_title(
        f"Where the cycle time goes: {result.cycle_time_s:.3f} s, the legs and the dwells "
        "(grey), the limits active along each leg",
        fontsize=10,
    )
    return fig
