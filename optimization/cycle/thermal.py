"""Thermal check of a repeated pick-and-place cycle: RMS efforts against continuous ratings.

A motion within every peak limit can still overheat a motor when it is cycled without end: the
winding's heating follows the mean of the squared current, so of the squared effort. A *cycle*
is a sequence of legs (:class:`ThermalLeg`), each a sampled motion followed by a rest.

**RMS over one cycle.** For joint ``i`` (efforts ``[tau1, tau2, f3]``, N m, N m, N)::

    rms_i = sqrt( E_i / T ),   E_i = sum_legs int effort_i^2 dt + the rests' part,
    T = sum_legs duration + sum_legs dwell_s.

During a rest joints 1-2 hold nothing (a SCARA's plane is horizontal: ``tau1 = tau2 = 0``) and
joint 3 holds the weight it carries, ``f3 = -m_rest g``, which adds ``(m_rest g)^2 dwell_s`` to
``E_3``. The integrals over the legs use the **trapezoid rule on the leg's samples** (exact for
an ``effort^2`` linear between samples; with dense samples, e.g. 1 ms, its error is ``O(dt^2)``).

**Uniform slow-down by k.** Running every leg ``k`` times slower (rests unchanged) maps
``t -> k t``, ``tau -> tau / k^2`` and, joint 3 keeping its gravity part,
``f3 -> a / k^2 - m g`` with ``a = f3 + m g = m d3_dd`` (``m`` the leg's carried mass). The
trapezoid rule is linear in the squared samples, so on the leg's own samples, exactly::

    E_1,2(k) = A k^-3,   E_3(k) = A_3 k^-3 - 2 B k^-1 + C k + R_3,   T(k) = L k + R,

with ``A = sum int tau^2``, ``A_3 = sum int a^2``, ``B = sum m g int a``, ``C = sum (m g)^2
duration``, ``R_3`` the rests' part, ``L`` the legs' and ``R`` the rests' total time. Joints 1-2
cool down as ``k`` grows; joint 3's RMS tends to ``sqrt(C / L)``, a floor set by gravity alone.

**Extra dwell D** once per cycle, at the rest that holds the least weight (``m_min``): ``T ->
T + D``, ``E_3 -> E_3 + (m_min g)^2 D``.

**The fix** (:func:`enforce_thermal`) is whichever remedy, alone, reaches every rating with the
shorter cycle; each at its minimal amount, found in closed form:

- dwell: ``E_i + H_i D <= r_i^2 (T + D)`` is linear in ``D`` (``H_3 = (m_min g)^2``, else 0), so
  each joint gives a bound on ``D`` (an upper one for joint 3 when ``m_min g > r_3``);
- slow-down: ``k^3 (E_i(k) - r_i^2 T(k)) <= 0`` is a quartic in ``k``, ``(C_i - r_i^2 L) k^4 +
  (R_i - r_i^2 R) k^3 - 2 B_i k^2 + A_i`` (``B, C, R_i`` zero for joints 1-2); its real roots
  (:func:`numpy.roots`, polished by Newton steps) split ``k >= 1`` into intervals of constant
  sign, and the smallest ``k`` starting an interval where every joint holds is the answer (joint
  3's condition need not be monotone in ``k`` when ``B > 0``, a leg that is not rest to rest).

Either amount is then raised by at most a relative ``1e-8`` of the cycle time, only if rounding
left a rating exceeded by a hair, so that the fixed cycle's report is ``ok``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.dynamics import STANDARD_GRAVITY_M_S2

__all__ = [
    "FixKind",
    "ThermalError",
    "ThermalFix",
    "ThermalLeg",
    "ThermalReport",
    "cycle_time_s",
    "enforce_thermal",
    "rms_efforts",
    "thermal_check",
]

Array = NDArray[np.float64]
#: Relative raises of a remedy's amount tried when rounding leaves a rating exceeded by a hair.
_NUDGES = (0.0, 1e-14, 1e-12, 1e-10, 1e-8)


class ThermalError(ValueError):
    """No remedy can bring a cycle within the motors' continuous ratings; names the joint."""


class FixKind(enum.StrEnum):
    """How :func:`enforce_thermal` made a cycle hold; the values are the JSON strings."""

    NONE = "none"
    SCALE = "scale"
    DWELL = "dwell"


def _frozen(a: ArrayLike) -> Array:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _trapezoid(t: Array, y: Array) -> Array:
    """``int y dt`` over the samples by the trapezoid rule, along axis 0."""
    dt = np.diff(t).reshape((-1,) + (1,) * (y.ndim - 1))
    return np.asarray(0.5 * np.sum((y[1:] + y[:-1]) * dt, axis=0))


@dataclass(frozen=True)
class ThermalLeg:
    """One leg of a cycle: a sampled motion, then a rest.

    Parameters
    ----------
    t : (N,) array_like
        Sample times [s], ``N >= 2``, strictly increasing from ``t[0] = 0`` to the duration.
    effort : (N, 3) array_like
        ``[tau1, tau2, f3]`` at the samples [N m, N m, N], ``f3 = carried_kg (d3_dd - g)``.
    carried_kg : float
        Mass joint 3 moves during the leg (quill plus payload) [kg], ``>= 0``.
    dwell_s : float
        Rest after the leg [s], ``>= 0``.
    dwell_carried_kg : float
        Mass joint 3 holds during that rest [kg], ``>= 0``.

    The arrays are copied and read-only.
    """

    t: Array
    effort: Array
    carried_kg: float
    dwell_s: float
    dwell_carried_kg: float

    def __post_init__(self) -> None:
        t = _frozen(self.t)
        effort = _frozen(self.effort)
        if t.ndim != 1 or t.size < 2:
            raise ValueError(f"leg.t must have shape (N,) with N >= 2, got {t.shape}")
        if not np.all(np.isfinite(t)) or t[0] != 0.0:
            raise ValueError(f"leg.t must be finite and start at 0, got t[0] = {t[0]!r}")
        steps = np.diff(t)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0))
            raise ValueError(
                f"leg.t must be strictly increasing, got t[{i}] = {t[i]!r} >= t[{i + 1}] = "
                f"{t[i + 1]!r}"
            )
        if effort.shape != (t.size, 3):
            raise ValueError(f"leg.effort must have shape ({t.size}, 3), got {effort.shape}")
        if not np.all(np.isfinite(effort)):
            raise ValueError("leg.effort must be finite")
        for name in ("carried_kg", "dwell_s", "dwell_carried_kg"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"leg.{name} must be a non-negative finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "effort", effort)

    @property
    def duration_s(self) -> float:
        """The leg's motion time ``t[-1]`` [s] (the rest excluded)."""
        return float(self.t[-1])


@dataclass(frozen=True)
class ThermalReport:
    """RMS efforts of a cycle against the continuous ratings, joints ``[1, 2, 3]``.

    Attributes
    ----------
    rms, rated, ratio : (3,) ndarray
        RMS effort, rated continuous effort [N m, N m, N], and ``rms / rated``.
    ok : bool
        Every ``rms <= rated``.
    """

    rms: Array
    rated: Array
    ratio: Array
    ok: bool

    def to_json(self) -> dict[str, Any]:
        """``{"rms": [...], "rated": [...], "ratio": [...], "ok": bool}``."""
        return {
            "rms": self.rms.tolist(),
            "rated": self.rated.tolist(),
            "ratio": self.ratio.tolist(),
            "ok": bool(self.ok),
        }


@dataclass(frozen=True)
class ThermalFix:
    """The cheapest single remedy that makes a cycle hold (:func:`enforce_thermal`).

    Attributes
    ----------
    kind : FixKind
        ``none`` (it already held), ``scale`` (every leg ``scale`` times slower) or ``dwell``
        (``extra_dwell_s`` more at the lightest rest).
    scale : float
        The slow-down ``k >= 1`` (1 unless ``kind`` is ``scale``).
    extra_dwell_s : float
        The added rest [s] (0 unless ``kind`` is ``dwell``).
    cycle_time_s : float
        The cycle time after the fix [s].
    report : ThermalReport
        The check after the fix.
    """

    kind: FixKind
    scale: float
    extra_dwell_s: float
    cycle_time_s: float
    report: ThermalReport

    def to_json(self) -> dict[str, Any]:
        """The fix as plain JSON values, the report nested."""
        return {
            "kind": self.kind.value,
            "scale": self.scale,
            "extra_dwell_s": self.extra_dwell_s,
            "cycle_time_s": self.cycle_time_s,
            "report": self.report.to_json(),
        }


@dataclass(frozen=True)
class _Moments:
    """The sums that give a cycle's effort integrals at any slow-down and dwell (module doc)."""

    a: Array  # (3,) sum int tau1^2, sum int tau2^2, sum int (f3 + m g)^2
    b: float  # sum m g int (f3 + m g) dt
    c: float  # sum (m g)^2 duration
    rest: float  # the rests' part of E_3
    hold: float  # (m_min g)^2, the lightest rest's squared force
    moving_s: float  # L, the legs' total time
    resting_s: float  # R, the rests' total time

    def energy(self, k: float, dwell_s: float) -> Array:
        """``E_i`` [N^2 m^2 s, N^2 s] at slow-down ``k`` with ``dwell_s`` extra rest, (3,)."""
        out = self.a * k**-3.0
        out[2] += -2.0 * self.b / k + self.c * k + self.rest + self.hold * dwell_s
        return np.asarray(np.maximum(out, 0.0))  # >= 0 by Cauchy-Schwarz, up to rounding

    def time(self, k: float, dwell_s: float) -> float:
        """``T`` [s] at slow-down ``k`` with ``dwell_s`` extra rest."""
        return self.moving_s * k + self.resting_s + dwell_s


def _moments(legs: Sequence[ThermalLeg]) -> _Moments:
    if len(legs) == 0:
        raise ValueError("legs must hold at least one leg")
    g = STANDARD_GRAVITY_M_S2
    a = np.zeros(3)
    b = c = rest = 0.0
    for i, leg in enumerate(legs):
        if not isinstance(leg, ThermalLeg):
            raise ValueError(f"legs[{i}] must be a ThermalLeg, got {type(leg).__name__}")
        weight = leg.carried_kg * g
        lift = leg.effort[:, 2] + weight  # m d3_dd: the part that time scaling divides by k^2
        a[:2] += _trapezoid(leg.t, leg.effort[:, :2] ** 2)
        a[2] += float(_trapezoid(leg.t, lift**2))
        b += weight * float(_trapezoid(leg.t, lift))
        c += weight**2 * leg.duration_s
        rest += (leg.dwell_carried_kg * g) ** 2 * leg.dwell_s
    return _Moments(
        a=a,
        b=b,
        c=c,
        rest=rest,
        hold=min((leg.dwell_carried_kg * g) ** 2 for leg in legs),
        moving_s=sum(leg.duration_s for leg in legs),
        resting_s=sum(leg.dwell_s for leg in legs),
    )


def _check_amounts(scale: float, extra_dwell_s: float) -> None:
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be a positive finite number, got {scale!r}")
    if not (math.isfinite(extra_dwell_s) and extra_dwell_s >= 0):
        raise ValueError(
            f"extra_dwell_s must be a non-negative finite number, got {extra_dwell_s!r}"
        )


def _rated(rated: ArrayLike) -> Array:
    r = np.asarray(rated, dtype=float)
    if r.shape != (3,) or not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise ValueError(f"rated must be 3 positive finite numbers, got {rated!r}")
    return r


def rms_efforts(
    legs: Sequence[ThermalLeg], *, scale: float = 1.0, extra_dwell_s: float = 0.0
) -> Array:
    """Return the RMS efforts ``[tau1, tau2, f3]`` over one cycle (module docstring).

    Parameters
    ----------
    legs : sequence of ThermalLeg
        The cycle, at least one leg.
    scale : float, keyword-only
        Every leg run ``scale`` times slower (> 1 slower), rests unchanged.
    extra_dwell_s : float, keyword-only
        Rest added once per cycle at the lightest rest [s], ``>= 0``.

    Returns
    -------
    (3,) ndarray
        [N m, N m, N].
    """
    _check_amounts(scale, extra_dwell_s)
    m = _moments(legs)
    return np.asarray(np.sqrt(m.energy(scale, extra_dwell_s) / m.time(scale, extra_dwell_s)))


def cycle_time_s(
    legs: Sequence[ThermalLeg], *, scale: float = 1.0, extra_dwell_s: float = 0.0
) -> float:
    """Return the cycle time [s]: ``scale`` times the legs' durations plus every rest."""
    _check_amounts(scale, extra_dwell_s)
    return _moments(legs).time(scale, extra_dwell_s)


def _report(m: _Moments, rated: Array, k: float, dwell_s: float) -> ThermalReport:
    rms = _frozen(np.sqrt(m.energy(k, dwell_s) / m.time(k, dwell_s)))
    return ThermalReport(
        rms=rms,
        rated=_frozen(rated),
        ratio=_frozen(rms / rated),
        ok=bool(np.all(rms <= rated)),
    )


def thermal_check(
    legs: Sequence[ThermalLeg],
    rated: ArrayLike,
    *,
    scale: float = 1.0,
    extra_dwell_s: float = 0.0,
) -> ThermalReport:
    """Compare a cycle's RMS efforts with the rated continuous efforts; never raises on excess.

    Parameters
    ----------
    legs : sequence of ThermalLeg
        The cycle.
    rated : (3,) array_like
        Rated continuous ``[tau1, tau2, f3]`` [N m, N m, N], > 0 (e.g.
        :meth:`scara.Scara.rated_continuous`).
    scale, extra_dwell_s : float, keyword-only
        As in :func:`rms_efforts`.
    """
    _check_amounts(scale, extra_dwell_s)
    return _report(_moments(legs), _rated(rated), scale, extra_dwell_s)


def _scale_polys(m: _Moments, r2: Array) -> list[Array]:
    """Coefficients (highest first) of ``k^3 (E_i(k) - r_i^2 T(k))``, one quartic per joint."""
    zero = (0.0, 0.0, 0.0)
    return [
        np.array([c - r2[i] * m.moving_s, rest - r2[i] * m.resting_s, -2.0 * b, 0.0, m.a[i]])
        for i, (c, rest, b) in enumerate((zero, zero, (m.c, m.rest, m.b)))
    ]


def _polished_roots(poly: Array) -> list[float]:
    """Real roots ``> 1`` of ``poly``, each refined by a few Newton steps."""
    nonzero = np.flatnonzero(poly)
    if nonzero.size == 0 or nonzero[0] == poly.size - 1:
        return []
    out = []
    dpoly = np.polyder(poly)
    for z in np.roots(poly[nonzero[0] :]):
        if abs(z.imag) > 1e-9 * abs(z) or z.real <= 1.0:
            continue
        x = float(z.real)
        for _ in range(4):
            slope = float(np.polyval(dpoly, x))
            if slope == 0.0:
                break
            step = float(np.polyval(poly, x)) / slope
            if not math.isfinite(step) or abs(step) > 1e-3 * x:
                break
            x -= step
        out.append(x)
    return out


def _min_scale(m: _Moments, rated: Array) -> float | None:
    """The smallest ``k >= 1`` at which every joint holds, None if there is none."""
    r2 = rated**2
    polys = _scale_polys(m, r2)
    edges = sorted({1.0, *(x for p in polys for x in _polished_roots(p) if x > 1.0)})
    for j, left in enumerate(edges):
        probe = 0.5 * (left + edges[j + 1]) if j + 1 < len(edges) else 2.0 * left
        if all(np.polyval(p, probe) <= 0.0 for p in polys):
            return left
    return None


def _min_dwell(m: _Moments, rated: Array) -> float | None:
    """The smallest extra dwell at which every joint holds, None if there is none."""
    r2 = rated**2
    t0 = m.time(1.0, 0.0)
    excess = m.energy(1.0, 0.0) - r2 * t0  # E_i - r_i^2 T at D = 0
    lower = max(0.0, float(np.max(excess[:2] / r2[:2])))
    upper = math.inf
    slope = r2[2] - m.hold  # joint 3: excess_3 <= D (r_3^2 - H)
    if slope > 0:
        lower = max(lower, float(excess[2]) / slope)
    elif excess[2] > 0:
        return None
    elif slope < 0:
        upper = float(excess[2]) / slope
    return lower if lower <= upper else None


def _nudged(holds: Callable[[float], bool], base: float, unit: float) -> float:
    """``base`` raised by the first of :data:`_NUDGES` times ``unit`` at which ``holds``."""
    for eps in _NUDGES:
        if holds(base + eps * unit):
            return base + eps * unit
    return base + _NUDGES[-1] * unit


def enforce_thermal(legs: Sequence[ThermalLeg], rated: ArrayLike) -> ThermalFix:
    """Make a cycle hold its continuous ratings by the cheaper of two remedies (module doc).

    The remedies are a uniform slow-down of every leg and an extra dwell at the lightest rest,
    each alone and at its minimal amount; the one with the shorter cycle time wins (the dwell on
    a tie: it leaves the motion as it is).

    Parameters
    ----------
    legs : sequence of ThermalLeg
        The cycle.
    rated : (3,) array_like
        Rated continuous ``[tau1, tau2, f3]`` [N m, N m, N], > 0.

    Returns
    -------
    ThermalFix
        ``kind == "none"`` when the cycle already holds.

    Raises
    ------
    ThermalError
        If neither remedy can ever make every joint hold (joint 3, whose RMS neither remedy
        can bring below what gravity alone asks). Also a ValueError on malformed input.
    """
    r = _rated(rated)
    m = _moments(legs)
    before = _report(m, r, 1.0, 0.0)
    t0 = m.time(1.0, 0.0)
    if before.ok:
        return ThermalFix(FixKind.NONE, 1.0, 0.0, t0, before)
    options = []
    k = _min_scale(m, r)
    if k is not None:
        k = _nudged(lambda x: _report(m, r, x, 0.0).ok, k, k)
        options.append((m.time(k, 0.0), 1, FixKind.SCALE, k, 0.0))
    dwell = _min_dwell(m, r)
    if dwell is not None:
        dwell = _nudged(lambda x: _report(m, r, 1.0, x).ok, dwell, t0 + dwell)
        options.append((m.time(1.0, dwell), 0, FixKind.DWELL, 1.0, dwell))
    if not options:
        g = STANDARD_GRAVITY_M_S2
        floor_scale = math.sqrt(m.c / m.moving_s)
        raise ThermalError(
            "joint 3: no slow-down or extra dwell keeps every joint within its continuous "
            f"rating; rms force {before.rms[2]:.6g} N against rated {r[2]:.6g} N tends to "
            f"{floor_scale:.6g} N when slowed down (gravity on the carried mass) and to "
            f"{math.sqrt(m.hold):.6g} N with a long dwell (the lightest rest holds "
            f"{math.sqrt(m.hold) / g:.6g} kg)"
        )
    time, _, kind, k, dwell = min(options)
    return ThermalFix(kind, k, dwell, time, _report(m, r, k, dwell))
