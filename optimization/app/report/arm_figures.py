"""The whole arm's figures besides the joints: the configuration-space map and each body's
clearance against time.

:func:`configuration_figure` draws the chosen layer's free configurations over (theta1, theta2)
with the planned joint path and the trajectory; :func:`clearance_figure` each moving body's
clearance (from :func:`clearance_samples`) with its certified bound dashed. Made with
:class:`matplotlib.figure.Figure` directly (no pyplot, no global state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.certificate import Certificate
from optimization.core.motion import sample_times
from optimization.core.outcome import Outcome
from scara import Scara
from scara.bodies import MOVING_BODIES, Prism, body_distances
from tpp.cspace.planner import ArmPlan

from .content import ReportError
from .shapes import BODY_RGB, GOAL_RGB, START_RGB, TRACE_RGB, path_color

__all__ = [
    "ClearanceSamples",
    "certificate_of",
    "clearance_figure",
    "clearance_samples",
    "configuration_figure",
]

Array = NDArray[np.float64]

_DEG = 180.0 / math.pi
_MM = 1000.0


@dataclass(frozen=True)
class ClearanceSamples:
    """Each moving body's clearance along a trajectory, sampled.

    Attributes
    ----------
    t : (N,) ndarray
        Sample times [s].
    clearance_m : dict
        Per body (``"link1"``, ``"link2"``, ``"quill"``), ``(N,)``: the exact distance to the
        nearest obstacle solid minus the safety margin [m] (``+inf`` without obstacles).
    """

    t: Array
    clearance_m: dict[str, Array]


def clearance_samples(
    optimized: Outcome,
    robot: Scara,
    prisms: tuple[Prism, ...],
    margin_m: float,
    *,
    dt_s: float | None = None,
) -> ClearanceSamples:
    """Sample each body's clearance along the certified trajectory.

    Parameters
    ----------
    optimized : Outcome
    robot : Scara
    prisms : tuple of Prism
        The obstacle solids (:func:`tpp.cspace.checker.prisms_of`).
    margin_m : float
        The scenario's safety margin [m].
    dt_s : float or None
        Sampling step [s]; default the certificate's own step.

    Returns
    -------
    ClearanceSamples
    """
    step = certificate_of(optimized).dt_s if dt_s is None else dt_s
    t = sample_times(optimized.duration_s, step)
    q = optimized.certified_motion.evaluate(t)[0]
    dist = body_distances(robot, q, prisms)
    clear = {name: np.min(dist[name], axis=1, initial=math.inf) - margin_m for name in dist}
    return ClearanceSamples(t=t, clearance_m=clear)


def configuration_figure(plan: ArmPlan, optimized: Outcome | None) -> Any:
    """The chosen layer's configuration-space map over (theta1, theta2) in degrees, with the
    planned joint path and the trajectory's (theta1, theta2) curve."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    space = plan.space
    assert space is not None  # the caller checks
    grid = space.grid
    rows, cols = grid.shape
    t1_lo, t2_lo = grid.origin
    res = grid.cell  # radians on a configuration-space grid
    extent = (
        t1_lo * _DEG,
        (t1_lo + cols * res) * _DEG,
        t2_lo * _DEG,
        (t2_lo + rows * res) * _DEG,
    )
    fig = Figure(figsize=(7.2, 5.6), layout="constrained")
    ax = fig.add_subplot()
    cmap = ListedColormap([(0.55, 0.57, 0.62), (1.0, 1.0, 1.0)])
    # Rows run along theta2 from its lower limit: row 0 at the bottom.
    ax.imshow(
        space.free.astype(np.uint8),
        origin="lower",
        extent=extent,
        cmap=cmap,
        vmin=0,
        vmax=1,
        interpolation="nearest",
        aspect="auto",
    )
    q = plan.q[:, :2] * _DEG
    ax.plot(
        q[:, 0],
        q[:, 1],
        color=path_color(plan.method.value, 0),
        lw=2.0,
        marker="o",
        ms=4,
        label=f"planned joint path ({plan.method.value})",
    )
    if optimized is not None:
        t = sample_times(optimized.duration_s, 0.01)
        qt = optimized.certified_motion.evaluate(t)[0][:, :2] * _DEG
        ax.plot(qt[:, 0], qt[:, 1], color=TRACE_RGB, lw=1.0, ls="--", label="trajectory")
    ax.plot(*q[0], "o", color=START_RGB, ms=9, mec="k", label="start")
    ax.plot(*q[-1], "o", color=GOAL_RGB, ms=9, mec="k", label="goal")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("theta1 [deg]")
    ax.set_ylabel("theta2 [deg]")
    ax.set_title(
        f"Configuration space at the traverse height z = {plan.tip_z_m:.3f} m "
        f"(cell {res * _DEG:.3g} deg; grey: not free)",
        fontsize=10,
    )
    ax.legend(loc="best", fontsize=8)
    return fig


def clearance_figure(samples: ClearanceSamples, optimized: Outcome) -> Any:
    """Each body's clearance against time [mm], the certificate's bound per body dashed."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.4, 4.4), layout="constrained")
    ax = fig.add_subplot()
    bound = certificate_of(optimized).group("clearance_m")
    for name in MOVING_BODIES:
        c = samples.clearance_m[name]
        if not np.all(np.isfinite(c)):
            continue
        rgb = BODY_RGB[name]
        ax.plot(samples.t, c * _MM, color=rgb, lw=1.4, label=name)
        if math.isfinite(bound[name]):
            ax.axhline(
                bound[name] * _MM,
                color=rgb,
                lw=0.9,
                ls="--",
                label=f"{name} certified bound {bound[name] * _MM:.1f} mm",
            )
    ax.axhline(0.0, color="k", lw=0.8, label="safety margin")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("clearance beyond the margin [mm]")
    ax.set_title("Distance to the nearest obstacle minus the safety margin", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False)
    return fig


def certificate_of(optimized: Outcome) -> Certificate:
    """The outcome's certificate.

    Raises
    ------
    ReportError
        If it has none.
    """
    if optimized.certificate is None:
        raise ReportError("outcome: the outcome has no certificate")
    return optimized.certificate
