"""Where the time of a motion goes: which limit is active, when, on which joint or body.

For a commissioning engineer who wants to know what to relax first (a stronger motor, a faster
axis, more room around an obstacle). The motion is sampled at ``t = k dt`` while ``t <
duration``, plus ``t = duration`` (:func:`optimization.core.motion.sample_times`), and at each
sample:

- a **joint kind** (velocity, acceleration, jerk, torque) is *active on joint i* when
  ``|value_i| >= ratio * bound_i``, with ``value`` the analytic ``qd``, ``qdd``, ``qddd`` of the
  motion, or the efforts ``[tau1, tau2, f3]`` of :func:`optimization.core.limits.efforts` (with
  the limits' payload; joint 3's force includes gravity, ``f3 = (m3 + payload) (d3_dd - g)``)
  for ``"torque"``, and ``bound`` the matching field of
  :class:`~optimization.core.limits.JointLimits` (``effort`` for ``"torque"``);
- ``"clearance"`` is *active on body b* (``link1``, ``link2``, ``quill``) when ``b``'s clearance,
  its signed distance to the nearest obstacle solid (:func:`scara.bodies.clearance`) minus
  ``margin_m``, is ``<= clearance_band_m``;
- a kind is *active* when it is active on any joint (body); "none" is the samples at which no
  kind is active.

**Time shares.** Each sample stands for half of each interval next to it (the trapezoidal rule:
weights ``(t_{k+1} - t_{k-1}) / 2``, half steps at the two ends), so the weights add up to the
duration exactly; a kind's *share* is the weight of its active samples over the duration, in
``[0, 1]``, and its *seconds* are ``share * duration``. A motion of zero duration has one sample,
which then carries the whole (zero) time. The shares of different kinds may overlap (a joint at
its velocity limit next to an obstacle counts for both), so they need not add up to 1 with
"none". ``first_to_relax`` is the kind of the largest share (the first in
:class:`LimitKind`'s order on a tie), ``None`` when nothing is ever active.

Samples are instants: a limit touched only between two samples is not seen (the certificate,
:mod:`optimization.arm.checks`, is what bounds a motion between its samples).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import Motion, sample_times
from scara import Scara
from scara.bodies import MOVING_BODIES, Prism, clearance

__all__ = ["Activity", "ActivitySummary", "KindShare", "LimitKind", "active_limits"]

Array = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class LimitKind(enum.StrEnum):
    """The kinds of limit a motion can run against; the values are the JSON keys."""

    VELOCITY = "velocity"
    ACCELERATION = "acceleration"
    JERK = "jerk"
    TORQUE = "torque"
    CLEARANCE = "clearance"


#: The kinds bounded joint by joint (``[theta1, theta2, d3]``); clearance is per body.
JOINT_KINDS = (LimitKind.VELOCITY, LimitKind.ACCELERATION, LimitKind.JERK, LimitKind.TORQUE)


@dataclass(frozen=True)
class KindShare:
    """How long one kind of limit is active.

    Attributes
    ----------
    share : float
        Fraction of the duration during which the kind is active on some joint (body), in
        ``[0, 1]``.
    seconds : float
        ``share * duration`` [s].
    parts : tuple of float
        The same fraction per joint ``(theta1, theta2, d3)``, or per body ``(link1, link2,
        quill)`` for clearance.
    """

    share: float
    seconds: float
    parts: tuple[float, ...]


@dataclass(frozen=True)
class ActivitySummary:
    """The time shares of every kind (module docstring)."""

    duration_s: float
    kinds: Mapping[LimitKind, KindShare]
    none_share: float
    first_to_relax: LimitKind | None

    def to_json(self) -> dict[str, Any]:
        """``{kind: {"share", "seconds", "joints" | "bodies"}, "none": share,
        "first_to_relax": kind or None, "duration_s": ...}``."""
        out: dict[str, Any] = {"duration_s": self.duration_s}
        for kind, part in self.kinds.items():
            entry: dict[str, Any] = {"share": part.share, "seconds": part.seconds}
            if kind is LimitKind.CLEARANCE:
                entry["bodies"] = dict(zip(MOVING_BODIES, part.parts, strict=True))
            else:
                entry["joints"] = list(part.parts)
            out[kind.value] = entry
        out["none"] = self.none_share
        out["first_to_relax"] = None if self.first_to_relax is None else self.first_to_relax.value
        return out


@dataclass(frozen=True)
class Activity:
    """Which limit is active at each sample of a motion (module docstring).

    Attributes
    ----------
    t_s : (N,) ndarray
        Sample times [s], increasing, from 0 to the duration.
    weights_s : (N,) ndarray
        The time each sample stands for [s]; they add up to the duration.
    duration_s : float
    active : mapping
        Per :class:`LimitKind`, an ``(N, 3) ndarray of bool``: columns the joints ``[theta1,
        theta2, d3]`` for the joint kinds, the bodies ``[link1, link2, quill]`` for clearance.
    ratio : float
        Fraction of a bound at which a joint kind counts as active.
    clearance_band_m : float
        Clearance at or below which ``"clearance"`` is active [m].
    """

    t_s: Array
    weights_s: Array
    duration_s: float
    active: Mapping[LimitKind, BoolArray]
    ratio: float
    clearance_band_m: float

    def any_active(self) -> BoolArray:
        """``(N,) ndarray of bool``: samples at which some kind is active."""
        out = np.zeros(self.t_s.size, dtype=bool)
        for mask in self.active.values():
            out |= mask.any(axis=1)
        return out

    def _fraction(self, mask: BoolArray) -> float:
        """The share of the duration that the samples ``mask`` stand for, in ``[0, 1]``."""
        total = float(self.weights_s.sum())
        if total <= 0.0:  # zero duration: the one sample is the whole motion
            return float(mask.mean()) if mask.size else 0.0
        return min(1.0, float(self.weights_s[mask].sum()) / total)

    def summary(self) -> ActivitySummary:
        """Each kind's share and seconds, per joint (body), "none" and the first to relax."""
        kinds: dict[LimitKind, KindShare] = {}
        for kind in LimitKind:
            mask = self.active[kind]
            share = self._fraction(np.asarray(mask.any(axis=1)))
            parts = tuple(self._fraction(mask[:, j]) for j in range(mask.shape[1]))
            kinds[kind] = KindShare(share=share, seconds=share * self.duration_s, parts=parts)
        largest = max(kinds, key=lambda k: kinds[k].share)  # the first on a tie
        first = largest if kinds[largest].share > 0.0 else None
        return ActivitySummary(
            duration_s=self.duration_s,
            kinds=kinds,
            none_share=self._fraction(np.logical_not(self.any_active())),
            first_to_relax=first,
        )

    def to_json(self) -> dict[str, Any]:
        """The summary as plain JSON values (:meth:`ActivitySummary.to_json`)."""
        return self.summary().to_json()


def _weights(t: Array) -> Array:
    """Trapezoidal weights of the samples ``t``: half of each neighbouring interval [s]."""
    w = np.zeros(t.size)
    if t.size > 1:
        h = np.diff(t)
        w[:-1] += 0.5 * h
        w[1:] += 0.5 * h
    return w


def active_limits(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    prisms: Sequence[Prism],
    margin_m: float,
    *,
    dt_s: float = 1e-3,
    ratio: float = 0.98,
    clearance_band_m: float = 1e-3,
) -> Activity:
    """Find which limit is active at each sample of ``motion`` (module docstring).

    Parameters
    ----------
    motion : Motion
        ``q = [theta1, theta2, d3]`` [rad, rad, m] on ``[0, duration_s]``.
    robot : Scara
    limits : JointLimits
        The bounds compared with, and the payload of the efforts.
    prisms : sequence of Prism
        The obstacle solids (:func:`tpp.cspace.checker.prisms_of`); empty: clearance is never
        active.
    margin_m : float
        Safety margin subtracted from the distances [m], finite and ``>= 0``.
    dt_s : float, keyword-only
        Sample step [s], ``> 0``.
    ratio : float, keyword-only
        A joint kind is active at ``|value| >= ratio * bound``; in ``(0, 1]``.
    clearance_band_m : float, keyword-only
        ``"clearance"`` is active where a body's clearance is ``<= clearance_band_m`` [m].

    Returns
    -------
    Activity

    Raises
    ------
    ValueError
        For a non-finite or out-of-range option (its name and value), and from
        :func:`~optimization.core.motion.sample_times` for a bad ``dt_s``.
    """
    if not (math.isfinite(ratio) and 0.0 < ratio <= 1.0):
        raise ValueError(f"ratio: must be in (0, 1], got {ratio!r}")
    if not (math.isfinite(margin_m) and margin_m >= 0.0):
        raise ValueError(f"margin_m: must be finite and >= 0, got {margin_m!r}")
    if not math.isfinite(clearance_band_m):
        raise ValueError(f"clearance_band_m: must be finite, got {clearance_band_m!r}")
    t = sample_times(motion.duration_s, dt_s)
    q, qd, qdd, qddd = motion.evaluate(t)
    tau = efforts(robot, limits, q, qd, qdd)
    values = {
        LimitKind.VELOCITY: (qd, limits.velocity),
        LimitKind.ACCELERATION: (qdd, limits.acceleration),
        LimitKind.JERK: (qddd, limits.jerk),
        LimitKind.TORQUE: (tau, limits.effort),
    }
    active: dict[LimitKind, BoolArray] = {
        kind: np.asarray(np.abs(value) >= ratio * bound) for kind, (value, bound) in values.items()
    }
    near = clearance(robot, q, list(prisms))
    clear = np.column_stack([np.asarray(near[name]) - margin_m for name in MOVING_BODIES])
    active[LimitKind.CLEARANCE] = np.asarray(clear <= clearance_band_m)
    return Activity(
        t_s=t,
        weights_s=_weights(t),
        duration_s=float(motion.duration_s),
        active=active,
        ratio=float(ratio),
        clearance_band_m=float(clearance_band_m),
    )
