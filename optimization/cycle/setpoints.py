"""Joint set-points of a whole pick-and-place cycle on one clock, as CSV (for a PLC or drive).

A cycle is a sequence of legs (:class:`SetpointLeg`), each a motion from rest to rest followed by
a dwell at rest at its end station. The file has one row per controller period on **one global
clock** from ``t = 0`` to the cycle time (the sum of the leg durations and the dwells), with
``t = k period`` (rounded to 1e-12 s) for ``k = 0, 1, ...`` while ``t <`` the cycle time, and
in addition:

- the exact **start instant of every leg and every dwell**, whether or not it lies on the period
  grid (so a controller sees each boundary; a grid instant within ``BOUNDARY_TOL_S`` of a
  boundary is replaced by it, so the steps are at most ``period + BOUNDARY_TOL_S``);
- the **last instant**, the cycle time itself.

A row at a boundary belongs to the segment that starts there (segments are half-open, ``[start,
end)``, the last one closed); a dwell of zero length has no rows of its own.

During a **move** row the values are the leg's motion at the leg's own time ``t - t_leg``
(analytic derivatives), the efforts ``[tau1, tau2, f3]`` of
:func:`optimization.core.limits.efforts` with the leg's payload, and the tool tip
:func:`tpp.cspace.planner.tip_points`. During a **dwell** the arm rests at the leg's end: velocities
and accelerations are 0, ``tau1 = tau2 = 0`` (no gravity in the plane) and joint 3 holds the quill
and what it carries, ``f3 = -(m3 + payload) g``, where the payload is the one the *next* leg
carries (the station's pick or place has happened: it holds what it picked). After the last
leg the next leg is the first when the cycle is closed (the last leg ends where the first
starts), otherwise ``final_payload_kg`` (default: the last leg's own payload).

Columns (units in the header, :data:`COLUMNS`): ``t [s]``, ``leg`` (index from 0), ``segment``
(``move`` | ``dwell``), ``from``, ``to`` (station ids), the joints ``theta1 [rad]``, ``theta2
[rad]``, ``d3 [m]``, their velocities ``omega1 [rad/s]``, ``omega2 [rad/s]``, ``d3_d [m/s]`` and
accelerations ``alpha1 [rad/s^2]``, ``alpha2 [rad/s^2]``, ``d3_dd [m/s^2]``, the efforts ``tau1 [N
m]``, ``tau2 [N m]``, ``f3 [N]`` and the tool tip ``x [m]``, ``y [m]``, ``z [m]``. Numbers are
written with Python's shortest round-trip representation (read back, they are the same floats).
"""

from __future__ import annotations

import csv
import enum
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import Motion
from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2
from scara.kinematics import tip_points

__all__ = [
    "BOUNDARY_TOL_S",
    "COLUMNS",
    "Segment",
    "SetpointLeg",
    "cycle_setpoints_csv",
    "cycle_times",
]

Array = NDArray[np.float64]

#: A grid instant closer than this to a leg or dwell boundary gives way to it [s].
BOUNDARY_TOL_S = 1e-9

COLUMNS = (
    "t [s]",
    "leg",
    "segment",
    "from",
    "to",
    "theta1 [rad]",
    "theta2 [rad]",
    "d3 [m]",
    "omega1 [rad/s]",
    "omega2 [rad/s]",
    "d3_d [m/s]",
    "alpha1 [rad/s^2]",
    "alpha2 [rad/s^2]",
    "d3_dd [m/s^2]",
    "tau1 [N m]",
    "tau2 [N m]",
    "f3 [N]",
    "x [m]",
    "y [m]",
    "z [m]",
)


class Segment(enum.StrEnum):
    """What the arm does during a row: follows the leg's motion or rests at its end."""

    MOVE = "move"
    DWELL = "dwell"


@dataclass(frozen=True)
class SetpointLeg:
    """One leg of a cycle: a motion from station ``start_id`` to ``end_id``, then a dwell.

    Attributes
    ----------
    start_id, end_id : str
        Station ids, written in the ``from`` and ``to`` columns.
    motion : Motion
        ``q = [theta1, theta2, d3]`` on ``[0, duration_s]``, from rest to rest.
    limits : JointLimits
        Its limits; ``payload_kg`` is what the leg carries (the efforts of its rows).
    dwell_s : float
        Time at rest at ``end_id`` after the motion [s], ``>= 0``.
    """

    start_id: str
    end_id: str
    motion: Motion
    limits: JointLimits
    dwell_s: float


def cycle_times(legs: Sequence[SetpointLeg]) -> Array:
    """The boundaries of the cycle on its clock, ``(2 K + 1,)`` [s]: leg 0's start, its dwell's
    start, leg 1's start, ..., the last dwell's start, the cycle time."""
    steps = [x for leg in legs for x in (float(leg.motion.duration_s), float(leg.dwell_s))]
    return np.concatenate([[0.0], np.cumsum(steps)])


def _check(legs: Sequence[SetpointLeg], period_s: float) -> None:
    if not (math.isfinite(period_s) and period_s > 0):
        raise ValueError(f"period_s: must be a finite number of seconds > 0, got {period_s!r}")
    if not legs:
        raise ValueError("legs: a cycle needs at least one leg, got none")
    for i, leg in enumerate(legs):
        duration = float(leg.motion.duration_s)
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError(
                f"legs[{i}].motion.duration_s: must be finite and >= 0, got {duration!r}"
            )
        if not (math.isfinite(leg.dwell_s) and leg.dwell_s >= 0):
            raise ValueError(f"legs[{i}].dwell_s: must be finite and >= 0, got {leg.dwell_s!r}")


def _row_times(bounds: Array, period_s: float) -> Array:
    """The period grid up to the cycle time, with every boundary in it (module docstring)."""
    end = float(bounds[-1])
    # Rounded to 1e-12 s so that 3 x 0.05 prints as 0.15 (the shift is far below any period).
    grid = np.round(np.arange(math.ceil(end / period_s) + 1, dtype=float) * period_s, 12)
    grid = grid[grid < end]
    near = np.min(np.abs(grid[:, None] - bounds[None, :]), axis=1) <= BOUNDARY_TOL_S
    grid = grid[~near]
    return np.asarray(np.unique(np.concatenate([grid, bounds])))


def _dwell_payloads(legs: Sequence[SetpointLeg], final_payload_kg: float | None) -> list[float]:
    """The payload held during each leg's dwell: the next leg's (module docstring)."""
    out = [float(legs[k + 1].limits.payload_kg) for k in range(len(legs) - 1)]
    closed = len(legs) > 1 and legs[-1].end_id == legs[0].start_id
    if closed:
        out.append(float(legs[0].limits.payload_kg))
    elif final_payload_kg is not None:
        out.append(float(final_payload_kg))
    else:
        out.append(float(legs[-1].limits.payload_kg))
    return out


def _fmt(x: float) -> str:
    return repr(float(x) + 0.0)  # + 0.0: no "-0.0"


def cycle_setpoints_csv(
    legs: Sequence[SetpointLeg],
    robot: Scara,
    period_s: float,
    *,
    final_payload_kg: float | None = None,
) -> str:
    """Write the set-points of a cycle, one row per period on one clock (module docstring).

    Parameters
    ----------
    legs : sequence of SetpointLeg
        In the order the arm runs them; at least one.
    robot : Scara
        Its masses (``m3_kg``) and kinematics.
    period_s : float
        Controller period [s], finite and ``> 0``.
    final_payload_kg : float or None, keyword-only
        The payload held during the last leg's dwell when the cycle is not closed; ``None``:
        the last leg's own.

    Returns
    -------
    str
        The CSV text, header :data:`COLUMNS`, rows ending in ``"\\n"``.

    Raises
    ------
    ValueError
        ``period_s: ...`` for a non-positive or non-finite period; ``legs...`` for no legs, a
        negative or non-finite dwell or duration.
    """
    _check(legs, period_s)
    bounds = cycle_times(legs)
    t = _row_times(bounds, float(period_s))
    # Segment j covers [bounds[j], bounds[j + 1]); the cycle's last instant goes to the last
    # segment of positive length.
    seg = np.searchsorted(bounds, t, side="right") - 1
    seg[t >= bounds[-1]] = int(np.nonzero(np.diff(bounds) > 0)[0].max(initial=0))
    payloads = _dwell_payloads(legs, final_payload_kg)
    n = t.size
    q, qd, qdd, tau = (np.zeros((n, 3)) for _ in range(4))
    for j in np.unique(seg):
        k, is_dwell = divmod(int(j), 2)
        leg = legs[k]
        rows = seg == j
        if is_dwell:
            end = np.array([leg.motion.duration_s])
            q[rows] = leg.motion.evaluate(end)[0][0]
            mass = robot.m3_kg + payloads[k]
            tau[rows, 2] = -mass * STANDARD_GRAVITY_M_S2
        else:
            local = np.clip(t[rows] - bounds[j], 0.0, leg.motion.duration_s)
            q_k, qd_k, qdd_k, _ = leg.motion.evaluate(local)
            q[rows], qd[rows], qdd[rows] = q_k, qd_k, qdd_k
            tau[rows] = efforts(robot, leg.limits, q_k, qd_k, qdd_k)
    tip = tip_points(robot, q)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(COLUMNS)
    for i in range(n):
        k, is_dwell = divmod(int(seg[i]), 2)
        leg = legs[k]
        numbers = (*q[i], *qd[i], *qdd[i], *tau[i], *tip[i])
        writer.writerow(
            [
                _fmt(t[i]),
                k,
                (Segment.DWELL if is_dwell else Segment.MOVE).value,
                leg.start_id,
                leg.end_id,
                *(_fmt(v) for v in numbers),
            ]
        )
    return text.getvalue()
