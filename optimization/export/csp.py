"""Set-points for a drive in cyclic synchronous position mode, and the motion it will execute.

One row per controller cycle: ``t = k period`` for ``k = 0 ... K``, ``K`` the first cycle at or
after the end of the stream (a cycle: every leg, then the rest after it, in order), so the last
row is at rest at the goal. Each row holds the certified trajectory's position, velocity,
acceleration and effort feed-forward at that time (a rest: the position held, no velocity, the
effort that holds the quill and what it carries).

The drive moves between two cycles' set-points on its own: it holds the last one until the next
(``hold``) or ramps to it linearly (``linear``). Either way the arm passes from one set-point to
the next along the straight joint-space segment between them, and the rates the drive is asked
for are the set-points' differences: the velocity ``(q[k+1] - q[k]) / P``, the acceleration the
second difference over ``P^2``, the jerk the third over ``P^3`` (rest before the first row and
after the last). :func:`check_csp` certifies that motion: the certificate of a planned motion on
the segments (the clearance of every body, the joint box, the map; the velocity), and every
difference and the effort they need against the limits. Hold and linear differ in what the arm
lags behind the certified trajectory: a hold runs up to one period late.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from optimization.core.limits import JointLimits, efforts
from optimization.export.executed import Interpolated
from optimization.export.source import Source, smallest_clearances
from tpp.tolerances import RATE_RTOL

__all__ = ["CspStream", "check_csp", "csp_stream", "csp_text"]

Array = NDArray[np.float64]
#: The units of the joints' columns, per joint index (joint 3 is a length).
_UNITS = (("rad", "rad/s", "rad/s^2", "N m"),) * 2 + (("m", "m/s", "m/s^2", "N"),)


@dataclass(frozen=True)
class CspStream:
    """The rows: ``t`` ``(K + 1,)``, ``q``, ``qd``, ``qdd``, ``effort`` ``(K + 1, n)``, the
    piece each row belongs to and whether it moves, and the rows' time of each piece's start."""

    period_s: float
    t: Array
    q: Array
    qd: Array
    qdd: Array
    effort: Array
    piece: NDArray[np.int64]
    moving: NDArray[np.bool_]
    starts_s: tuple[float, ...]


def _rest_limits(source: Source, i: int) -> JointLimits:
    """The limits whose payload is held while resting after piece ``i`` (the next leg's: it
    holds what it picked; an open cycle's end: its own)."""
    pieces = source.pieces
    if not source.is_cycle:
        return pieces[i].limits
    last = i + 1 == len(pieces)
    closed = np.allclose(pieces[-1].reference.q[-1], pieces[0].reference.q[0], atol=1e-9)
    if last and not closed:
        return pieces[i].limits
    return pieces[(i + 1) % len(pieces)].limits


def csp_stream(source: Source, period_s: float) -> CspStream:
    """The set-point rows at ``period_s`` (module docstring)."""
    starts, t0 = [], 0.0
    for p in source.pieces:
        starts.append(t0)
        t0 += p.duration_s + p.dwell_after_s
    total = t0
    count = max(1, math.ceil(total / period_s - 1e-9))
    t = np.round(np.arange(count + 1) * period_s, 12)
    which = np.clip(np.searchsorted(np.asarray(starts), t, side="right") - 1, 0, None)
    n = source.dof
    q, qd, qdd, effort = (np.zeros((t.size, n)) for _ in range(4))
    moving = np.zeros(t.size, dtype=bool)
    for i, p in enumerate(source.pieces):
        rows = np.flatnonzero(which == i)
        local = t[rows] - starts[i]
        on = local < p.duration_s
        moving[rows] = on
        if np.any(on):
            qq, vv, aa, _ = p.reference.evaluate(local[on])
            q[rows[on]], qd[rows[on]], qdd[rows[on]] = qq, vv, aa
            effort[rows[on]] = efforts(source.robot, p.limits, qq, vv, aa)
        rest = rows[~on]
        if rest.size:
            end = p.reference.q[-1]
            q[rest] = end
            zero = np.zeros((1, n))
            effort[rest] = efforts(source.robot, _rest_limits(source, i), end[None], zero, zero)
    return CspStream(
        period_s,
        t,
        q,
        qd,
        qdd,
        effort,
        which.astype(np.int64),
        moving,
        tuple(starts),
    )


def _columns(source: Source) -> list[str]:
    names = source.joint_names
    out = ["t [s]"]
    for k, (kind, symbol) in enumerate(
        (("position", ""), ("velocity", "_d"), ("acceleration", "_dd"), ("effort", "_effort"))
    ):
        del kind
        out += [f"{name}{symbol} [{_UNITS[j][k]}]" for j, name in enumerate(names)]
    if source.is_cycle:
        out += ["leg", "segment"]
    return out


def csp_text(source: Source, stream: CspStream) -> str:
    """The CSV text: a header row with units, then one row per cycle (module docstring);
    numbers in Python's shortest round-trip form."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(_columns(source))
    for k in range(stream.t.size):
        row: list[object] = [repr(float(stream.t[k]))]
        for block in (stream.q, stream.qd, stream.qdd, stream.effort):
            row += [repr(float(v)) for v in block[k]]
        if source.is_cycle:
            row += [int(stream.piece[k]), "move" if stream.moving[k] else "dwell"]
        writer.writerow(row)
    return text.getvalue()


@dataclass(frozen=True)
class Checked:
    """What an export's executed-motion check found: ``failure`` None when it is certified."""

    failure: str | None
    checks: dict[str, object]
    max_position_error: float
    max_velocity_error: float


def _differences(q: Array, period_s: float) -> tuple[Array, Array, Array]:
    """The velocity, acceleration and jerk the rows ask for, rest before and after."""
    padded = np.vstack([q[:1], q[:1], q, q[-1:], q[-1:]])
    v = np.diff(padded, axis=0) / period_s
    a = np.diff(padded, 2, axis=0) / period_s**2
    j = np.diff(padded, 3, axis=0) / period_s**3
    return v, a, j


def check_csp(source: Source, stream: CspStream, interpolation: str) -> Checked:
    """Certify the motion the drive executes from ``stream`` (module docstring)."""
    period = stream.period_s
    checks: dict[str, object] = {}
    worst: dict[str, float] = {}
    failure: str | None = None
    # The segments: each piece's from the last row at or before its start to the first at or
    # after its end (a leg with no rest after it shares a segment with the next).
    certs = []
    ignored = {"rest", "endpoint"} if source.is_cycle else {"rest"}
    for i, p in enumerate(source.pieces):
        t0 = stream.starts_s[i]
        a = int(np.searchsorted(stream.t, t0 + 1e-12, side="right")) - 1
        b = int(np.searchsorted(stream.t, t0 + p.duration_s - 1e-12, side="left"))
        seg = np.arange(max(a, 0), min(b, stream.t.size - 1) + 1)
        zero = np.zeros((seg.size, source.dof))
        chords = Interpolated.through(stream.t[seg], stream.q[seg], zero, zero, 1)
        cert = source.certificate(p, chords)
        bad = [
            f for f, c in zip(cert.failures, cert.failed_checks, strict=True) if c not in ignored
        ]
        if bad and failure is None:
            failure = f"{p.label}: {bad[0]}" if source.is_cycle else bad[0]
        certs.append(cert)
    # The rates the set-points ask for, and the effort they need.
    v, acc, jerk = _differences(stream.q, period)
    # v[m] joins rows m - 2 and m - 1, acc[m] is centred on row m - 1, jerk[m] on rows m - 1
    # and m (the rows before the first and after the last are the rest).
    rates = {"velocity": v, "acceleration": acc, "jerk": jerk}
    limits = source.pieces[0].limits  # the rate limits do not depend on the payload
    for name, values in rates.items():
        limit = getattr(limits, name)
        ratio = np.abs(values) / limit
        worst[name] = float(ratio.max())
        k, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        if ratio[k, joint] > 1.0 + RATE_RTOL and failure is None:
            at = stream.t[min(max(int(k) - 1, 0), stream.t.size - 1)]  # row m - 1
            failure = (
                f"{name} of joint {joint + 1} between set-points is "
                f"{abs(values[k, joint]):.6g}, over its limit {limit[joint]:.6g}, at t = "
                f"{at:.4f} s"
            )
    for i, p in enumerate(source.pieces):
        rows = np.flatnonzero(stream.piece == i)
        central = 0.5 * (v[rows + 1] + v[rows + 2])
        need = efforts(source.robot, p.limits, stream.q[rows], central, acc[rows + 1])
        ratio = np.abs(need) / p.limits.effort
        worst["effort"] = max(worst.get("effort", 0.0), float(ratio.max(initial=0.0)))
        if ratio.size and ratio.max() > 1.0 + RATE_RTOL and failure is None:
            k, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            failure = (
                f"effort of joint {joint + 1} between set-points is {abs(need[k, joint]):.6g}, "
                f"over its limit {p.limits.effort[joint]:.6g}, at t = {stream.t[rows[k]]:.4f} s"
            )
    checks["limit_ratios"] = worst
    checks["clearance_m"] = smallest_clearances(certs)
    pos, vel = _errors(source, stream, interpolation)
    return Checked(failure, checks, pos, vel)


def _errors(source: Source, stream: CspStream, interpolation: str) -> tuple[float, float]:
    """The largest difference between the executed and the certified position and velocity,
    on a grid ten times finer than the period."""
    fine = np.linspace(0.0, float(stream.t[-1]), 10 * (stream.t.size - 1) + 1)
    k = np.clip(np.searchsorted(stream.t, fine, side="right") - 1, 0, stream.t.size - 2)
    if interpolation == "hold":
        q_exec, v_exec = stream.q[k], stream.qd[k]
    else:
        s = ((fine - stream.t[k]) / stream.period_s)[:, None]
        q_exec = stream.q[k] + s * (stream.q[k + 1] - stream.q[k])
        v_exec = (stream.q[k + 1] - stream.q[k]) / stream.period_s
    q_ref, v_ref = _reference(source, stream, fine)
    return float(np.abs(q_exec - q_ref).max()), float(np.abs(v_exec - v_ref).max())


def _reference(source: Source, stream: CspStream, t: Array) -> tuple[Array, Array]:
    """The certified trajectory's position and velocity at stream times ``t``."""
    starts = np.asarray(stream.starts_s)
    which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, None)
    q = np.zeros((t.size, source.dof))
    v = np.zeros_like(q)
    for i, p in enumerate(source.pieces):
        rows = np.flatnonzero(which == i)
        local = np.minimum(t[rows] - starts[i], p.duration_s)
        qq, vv, _, _ = p.reference.evaluate(local)
        q[rows], v[rows] = qq, vv
    return q, v
