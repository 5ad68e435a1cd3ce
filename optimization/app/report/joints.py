"""The joints against time, their limits dashed: one figure for every problem.

A figure is a stack of :class:`JointRow` s sharing the time axis, one curve per joint in the
joint's colour (:data:`.shapes.JOINT_RGB`) and, where a row has bounds, the symmetric limits
``+-bound`` dashed in the same colour. :func:`plane_rows` gives the plane's rows (angles,
velocities, accelerations, jerks, torques of joints 1-2, paper Fig. 13-14), :func:`arm_rows` the
whole arm's (theta1 and theta2, then d3). :func:`plot_rows` draws rows on given axes, so that a
figure with more panels (a cycle leg's timeline) shows the joints the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.limits import JointLimits
from optimization.core.motion import Motion, sample_times
from optimization.core.samples import SampledTrajectory

from .shapes import JOINT_RGB

__all__ = [
    "JointRow",
    "arm_rows",
    "joint_figure",
    "motion_joint_figure",
    "plane_rows",
    "plot_rows",
]

Array = NDArray[np.float64]

_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class JointRow:
    """One panel: some joints' values against time.

    Attributes
    ----------
    ylabel : str
        The axis label, with its unit.
    values : (T, k) ndarray
        The joints' values at the figure's times, in the unit of ``ylabel``.
    joints : tuple of int
        Which joint (0, 1, 2) each column is: its colour and its name.
    names : tuple of str
        The curves' legend labels.
    bounds : (k,) ndarray or None
        Symmetric limits per column (dashed at ``+-bound``); None: no limits drawn.
    legend : bool
        Whether the panel has a legend.
    inverted : bool
        Whether the value axis points down (d3: +d3 lowers the quill).
    """

    ylabel: str
    values: Array
    joints: tuple[int, ...]
    names: tuple[str, ...]
    bounds: Array | None = None
    legend: bool = True
    inverted: bool = False


def plane_rows(traj: SampledTrajectory, limits: JointLimits) -> list[JointRow]:
    """Angle [deg], velocity [deg/s], acceleration [deg/s²], jerk [deg/s³] and torque [N m] of
    joints 1-2 with their limits (legends on the first two panels)."""
    names = ("joint 1", "joint 2")
    rows = [JointRow("angle [deg]", traj.q * _DEG, (0, 1), names)]
    for label, values, bound, legend in (
        ("velocity [deg/s]", traj.qd * _DEG, limits.velocity * _DEG, True),
        ("acceleration [deg/s²]", traj.qdd * _DEG, limits.acceleration * _DEG, False),
        ("jerk [deg/s³]", traj.qddd * _DEG, limits.jerk * _DEG, False),
        ("torque [N m]", traj.tau, limits.effort, False),
    ):
        rows.append(JointRow(label, values, (0, 1), names, np.asarray(bound), legend))
    return rows


def arm_rows(q: Array) -> list[JointRow]:
    """theta1 and theta2 [deg] on one panel, d3 [m] (down) on the next, from ``q`` ``(T, 3)``."""
    return [
        JointRow("angle [deg]", q[:, :2] * _DEG, (0, 1), ("theta1", "theta2")),
        JointRow("d3 [m] (down)", q[:, 2:3], (2,), ("d3 (down from the top)",), inverted=True),
    ]


def plot_rows(axes: Sequence[Any], t: Array, rows: Sequence[JointRow], *, fontsize: int) -> None:
    """Draw each row on its axes: the curves, the dashed limits, the label and the grid."""
    for ax, row in zip(axes, rows, strict=True):
        for col, (j, name) in enumerate(zip(row.joints, row.names, strict=True)):
            ax.plot(t, row.values[:, col], color=JOINT_RGB[j], lw=1.3, label=name)
            if row.bounds is not None:
                for sign in (1.0, -1.0):
                    ax.axhline(
                        sign * row.bounds[col],
                        color=JOINT_RGB[j],
                        lw=0.9,
                        ls="--",
                        label=f"limit {j + 1}" if sign > 0 else None,
                    )
        ax.set_ylabel(row.ylabel)
        if row.inverted:
            ax.invert_yaxis()
        ax.grid(True, lw=0.3, alpha=0.5)
        if row.legend:
            ax.legend(loc="best", fontsize=fontsize, ncols=2 if row.bounds is not None else 1)


def joint_figure(
    t: Array,
    rows: Sequence[JointRow],
    *,
    title: str,
    height_in: float,
    fontsize: int = 8,
) -> Any:
    """The rows stacked over a shared time axis [s].

    Parameters
    ----------
    t : (T,) ndarray
        Times [s], from 0.
    rows : sequence of JointRow
    title : str
    height_in : float
        The figure's height [in] (7.2 in wide).
    fontsize : int
        The legends' font size [pt].

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.2, height_in), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(rows), 1, sharex=True))
    plot_rows(list(axes), t, rows, fontsize=fontsize)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    return fig


def motion_joint_figure(motion: Motion, *, dt_s: float = 0.005) -> Any:
    """The whole arm's joints (:func:`arm_rows`) along ``motion`` ``[theta1, theta2, d3]``,
    sampled every ``dt_s`` [s]."""
    t = sample_times(motion.duration_s, dt_s)
    title = f"Joints along the trajectory ({motion.duration_s:.3f} s)"
    return joint_figure(t, arm_rows(motion.evaluate(t)[0]), title=title, height_in=5.6)
