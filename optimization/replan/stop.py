"""The fastest stop along the path the arm is on, from the state it is in.

A stop must not leave the path (its clearance is the path's) and must start from the motion's
exact state (position, velocity, acceleration continuous). Slowing the old motion's own time law
down would keep its jerk where it was at its limit, so the stop follows the old path by its
normalised arc length ``s`` (``ds/dt = |qd / v_max|``, :class:`ArcTime`) at a speed ``u(t)``:

- the joints' motion is ``q = c(s)`` with ``qd = c' u``, ``qdd = c'' u^2 + c' u'`` and
  ``qddd = c''' u^3 + 3 c'' u u' + c' u''`` (``c`` the path by arc length: ``|c' / v_max| = 1``);
- at every state the joints' acceleration and effort limits bound ``u'`` to an interval, and the
  jerk limits bound ``u''`` (the effort is linear in ``qdd``, hence in ``u'``);
- :func:`brake` steps ``u''`` every ``step_s``: as hard a deceleration as those intervals allow
  at the current state (and at the step's end), until the constant jerk that lands at rest
  (``u = u' = 0`` together, ``u'' = u'^2 / 2u``) would need more than the jerk bound allows;
  then it lands, that jerk recomputed every step. That is a braking controller with the path's
  own bounds (what a drive's jerk-limited stop does, along a path instead of per joint). A
  state past a share's jerk bound (the old motion may be at its limit) takes the next share;
- the controller can steer itself into states no jerk keeps within every joint's limit, so
  :func:`fastest_stop` also tries the smooth stop (:func:`delayed_stop`: ``sigma' = 1 -
  smoothstep``, the jerk continuous), and both after delays that follow the old motion (a
  motion at its acceleration or jerk limit cannot start braking at once), and returns the
  fastest whose certificate's rates pass (:class:`StopSearch`: which shares, delays, halvings).

:class:`SpeedStop` is the warp ``sigma = t(S(t))`` of the old motion (``S`` the distance covered),
so the stop is a :class:`~optimization.replan.motions.Warped` old motion: exact at the junction
(``t'(0) = 1/w``, ``t''(0) = -w'/w^3`` are the arc-length time's data there).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import PPoly

from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import ChainMotion, Motion
from optimization.export.executed import Interpolated
from optimization.replan.motions import Warped, Window, state_at
from scara import Scara
from tpp.tolerances import RATE_RTOL

__all__ = [
    "ArcTime",
    "PathTable",
    "PolyWarp",
    "SpeedStop",
    "StopSearch",
    "brake",
    "delayed_stop",
    "fastest_stop",
    "screen",
    "stop_speed",
]

Array = NDArray[np.float64]

#: The shares of the limits :func:`fastest_stop` tries, nearly all of them first: a margin for
#: the result file, whose samples and knots rebuild the motion only to within a fraction of a
#: per cent in jerk (``scara-tpp export`` certifies that rebuilt motion).
SHARES = (0.97, 0.93, 0.85, 0.75, 0.62, 0.5, 0.35, 0.2)
#: The shares of the jerk limit a state past the share being tried takes, in turn.
FALLBACK_SHARES = (0.98, 0.99, 1.0)
#: The old motion's time between two nodes of the braking controller's path table [s].
TABLE_STEP_S = 1e-3
#: The braking controller's step [s].
STEP_S = 4e-3
#: Halvings of the smooth stop's duration.
SMOOTH_BISECTIONS = 8
#: The delays of the braking controller's stop [s].
BRAKE_DELAYS_S = (0.0, 0.05, 0.1, 0.2, 0.3)
#: The delays of the smooth stop [s].
DELAYS_S = tuple(0.025 * k for k in range(41))
#: A screen on samples passes within the certificate's tolerance of each limit.
SCREEN_SHARE = 1.0 + RATE_RTOL
#: The longest stop it follows [s].
MAX_STOP_S = 10.0


@dataclass(frozen=True)
class StopSearch:
    """How :func:`fastest_stop` searches (defaults: the module's constants)."""

    shares: tuple[float, ...] = SHARES
    brake_delays_s: tuple[float, ...] = BRAKE_DELAYS_S
    delays_s: tuple[float, ...] = DELAYS_S
    bisections: int = SMOOTH_BISECTIONS


@dataclass(frozen=True)
class ArcTime:
    """The time ``t(s)`` at which ``base`` has covered the normalised arc length ``s`` from
    ``t0`` (``ds/dt = w = |qd / v_max|``), where ``base`` moves: a quintic Hermite through nodes
    every ``step_s`` of ``base``'s time with ``dt/ds = 1/w`` and ``d2t/ds2 = -w'/w^3`` exact at
    every node, ``s`` at the nodes by five-point Gauss quadrature."""

    time: Interpolated  # s -> t, as one "joint"

    @classmethod
    def of(cls, base: Motion, vmax: Array, t0: float, t1: float, step_s: float = 2.5e-3) -> ArcTime:
        n = max(2, math.ceil((t1 - t0) / step_s) + 1)
        nodes = np.linspace(t0, t1, n)
        x, weights = np.polynomial.legendre.leggauss(5)
        h = np.diff(nodes)
        mid = 0.5 * (nodes[:-1] + nodes[1:])
        tq = (mid[:, None] + 0.5 * h[:, None] * x[None, :]).reshape(-1)
        w_q = np.linalg.norm(base.evaluate(tq)[1] / vmax, axis=1).reshape(h.size, 5)
        s = np.concatenate([[0.0], np.cumsum(0.5 * h * (w_q @ weights))])
        _, qd, qdd, _ = base.evaluate(nodes)
        v = qd / vmax
        w = np.linalg.norm(v, axis=1)
        w_t = np.einsum("ij,ij->i", v, qdd / vmax) / w
        return cls(Interpolated(s, nodes[:, None], (1.0 / w)[:, None], (-w_t / w**3)[:, None], 5))

    @property
    def length(self) -> float:
        return float(self.time.t[-1])


@dataclass(frozen=True)
class SpeedStop:
    """The warp of a stop (module docstring): ``sigma = t(S(t))`` with ``t(s)`` the
    :class:`ArcTime` of the path and ``S`` the distance the stop covers."""

    arc: ArcTime
    distance: PPoly  # S(t), from 0

    @property
    def duration_s(self) -> float:
        return float(self.distance.x[-1])

    def breaks(self) -> Array:
        return np.asarray(self.distance.x)

    def evaluate(self, t: Array) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(t, 0.0, self.duration_s)
        d0, d1, d2, d3 = (np.asarray(self.distance(tt, nu=k)) for k in range(4))
        t0, t1, t2, t3 = (x[:, 0] for x in self.arc.time.evaluate(d0))
        return (
            t0,
            t1 * d1,
            t2 * d1**2 + t1 * d2,
            t3 * d1**3 + 3.0 * t2 * d1 * d2 + t1 * d3,
        )


@dataclass(frozen=True)
class PathTable:
    """The path by arc length tabulated for the braking controller at the arc-length time's
    nodes (uniform in the old motion's time, so dense in ``s`` where it moves slowly and the
    path turns sharply): ``c'``, ``c''``, ``c'''`` and the effort's parts ``e0 + u^2 e2 + u'
    e1`` (the effort is ``M(q) qdd + C(q, qd) qd`` plus gravity: linear in ``qdd``, quadratic
    in ``qd``), as Python lists (the controller's arithmetic is on a handful of numbers a
    step)."""

    s: list[float]
    rows: list[list[float]]  # per node: c1 (n), c2 (n), c3 (n), e0 (n), e1 (n), e2 (n)
    dof: int

    @classmethod
    def of(cls, arc: ArcTime, base: Motion, robot: Scara, limits: JointLimits) -> PathTable:
        s = arc.time.t
        t0, t1, t2, t3 = (x[:, 0] for x in arc.time.evaluate(s))
        b0, b1, b2, b3 = base.evaluate(t0)
        t1, t2, t3 = t1[:, None], t2[:, None], t3[:, None]
        c1, c2 = b1 * t1, b2 * t1**2 + b1 * t2
        c3 = b3 * t1**3 + 3.0 * b2 * t1 * t2 + b1 * t3
        zero = np.zeros_like(c1)
        e0 = efforts(robot, limits, b0, zero, zero)
        e1 = efforts(robot, limits, b0, zero, c1) - e0
        e2 = efforts(robot, limits, b0, c1, c2) - e0
        rows = np.hstack([c1, c2, c3, e0, e1, e2]).tolist()
        return cls(s.tolist(), rows, c1.shape[1])

    @property
    def length(self) -> float:
        return self.s[-1]

    def at(self, s: float) -> list[float]:
        """The row at ``s``, linearly interpolated between nodes."""
        k = min(max(bisect.bisect_right(self.s, s) - 1, 0), len(self.s) - 2)
        w = (s - self.s[k]) / (self.s[k + 1] - self.s[k])
        w = min(max(w, 0.0), 1.0)
        a, b = self.rows[k], self.rows[k + 1]
        return [x + w * (y - x) for x, y in zip(a, b, strict=True)]


def _interval(offset: list[float], slope: list[float], bound: list[float]) -> tuple[float, float]:
    """The ``x`` with ``|offset + slope x| <= bound`` for every joint whose ``slope`` is not
    negligible (``(-inf, inf)`` when none is; empty, ``lo > hi``, when they disagree)."""
    lo, hi = -math.inf, math.inf
    for o, k, b in zip(offset, slope, bound, strict=True):
        if abs(k) <= 1e-9:
            continue
        x1, x2 = (-b - o) / k, (b - o) / k
        lo, hi = max(lo, min(x1, x2)), min(hi, max(x1, x2))
    return lo, hi


def brake(
    table: PathTable,
    limits: JointLimits,
    u0: float,
    u1: float,
    share: float,
    *,
    step_s: float = STEP_S,
) -> PPoly | None:
    """The distance ``S(t)`` of the braking controller's stop (module docstring) from speed
    ``u0`` and its rate ``u1`` with ``share`` of every limit, on the path ``table``; None when it
    runs off the path (the old motion comes to rest first) or cannot land."""
    n = table.dof
    acc = [share * v for v in limits.acceleration.tolist()]
    effort = [share * v for v in limits.effort.tolist()]
    jerks = [[f * v for v in limits.jerk.tolist()] for f in (share, *FALLBACK_SHARES)]
    s, u, du = 0.0, u0, u1
    x, coef = [0.0], []
    landing = False

    def piece(length: float, ddu: float) -> None:
        nonlocal s, u, du
        coef.append([ddu / 6.0, du / 2.0, u, s])
        s += u * length + du * length**2 / 2.0 + ddu * length**3 / 6.0
        u += du * length + ddu * length**2 / 2.0
        du += ddu * length
        x.append(x[-1] + length)

    def jerk_bounds(row: list[float], u_: float, du_: float) -> tuple[float, float] | None:
        c1, c2, c3 = row[:n], row[n : 2 * n], row[2 * n : 3 * n]
        offset = [k3 * u_**3 + 3.0 * k2 * u_ * du_ for k2, k3 in zip(c2, c3, strict=True)]
        for bound in jerks:
            # A state past the shared limit (the old motion may be at its limit) takes the
            # next one.
            lo, hi = _interval(offset, c1, bound)
            if lo <= hi:
                return lo, hi
        return None

    while x[-1] < MAX_STOP_S:
        if s > table.length:
            return None
        row = table.at(s)
        c1, c2 = row[:n], row[n : 2 * n]
        e0, e1, e2 = row[3 * n : 4 * n], row[4 * n : 5 * n], row[5 * n :]
        # u' from the acceleration and the effort (linear in u').
        lo_a, _ = _interval([k * u * u for k in c2], c1, acc)
        lo_e, _ = _interval([a + u * u * c for a, c in zip(e0, e2, strict=True)], e1, effort)
        lo_du = max(lo_a, lo_e)
        now = jerk_bounds(row, u, du)
        if now is None:
            return None
        lo_j, hi_j = now
        ddu = min(max((lo_du - du) / step_s, lo_j), hi_j)
        # The same jerk must hold at the step's end: bound it there too (once).
        u_next = u + du * step_s + ddu * step_s**2 / 2.0
        du_next = du + ddu * step_s
        s_next = s + u * step_s + du * step_s**2 / 2.0 + ddu * step_s**3 / 6.0
        then = None
        if s_next <= table.length:
            then = jerk_bounds(table.at(s_next), max(u_next, 0.0), du_next)
        if then is not None and max(lo_j, then[0]) <= min(hi_j, then[1]):
            lo_j, hi_j = max(lo_j, then[0]), min(hi_j, then[1])
            ddu = min(max(ddu, lo_j), hi_j)
            u_next = u + du * step_s + ddu * step_s**2 / 2.0
            du_next = du + ddu * step_s
        landing = landing or (
            du < 0.0 and (u_next <= 0.0 or (hi_j > 0.0 and du_next**2 / (2.0 * u_next) > hi_j))
        )
        if landing:
            # The constant jerk that lands at rest from here, recomputed every step (the path's
            # bounds change on the way); the last step lands exactly.
            if du >= 0.0 or u <= 0.0:
                return None  # at rest too soon, or past it
            land = du**2 / (2.0 * u)
            if -du / land <= 2.0 * step_s:
                piece(-du / land, land)
                return PPoly(np.array(coef).T, np.array(x))
            ddu = min(max(land, lo_j), hi_j)
        piece(step_s, ddu)
    return None


def fastest_stop(
    rates: Callable[[Motion], Certificate],
    old: Motion,
    robot: Scara,
    limits: JointLimits,
    junction: float,
    *,
    search: StopSearch | None = None,
) -> Motion | None:
    """The fastest stop of ``old`` along its path from ``junction`` whose rates pass
    (``rates``: the certificate's rates and joint box), each candidate screened on samples
    first (:func:`screen`). Both families may first follow ``old`` for a delay (``old`` may be
    at a limit the stop cannot yet add to): the braking controller (:func:`brake`) on the shares
    :data:`SHARES` of the limits (the first that passes) after each of :data:`BRAKE_DELAYS_S`,
    and the smooth stop (:func:`delayed_stop`) after each of :data:`DELAYS_S`, its duration the
    shortest whose screen passes (bisection), stretched a little if the certificate says so.
    Delays no shorter than the best stop so far are skipped. None when none passes before the
    old motion itself comes to rest. ``search``: other shares, delays and halvings (a finer,
    slower search, as the replanning bench's check)."""
    search = search or StopSearch()
    until = _moving_until(old, limits.velocity, junction)
    best: Motion | None = None
    for delay in search.brake_delays_s:
        if junction + delay >= until or (best is not None and delay >= best.duration_s):
            break
        stop = _braked(rates, old, robot, limits, junction, delay, until, search.shares)
        if stop is not None and (best is None or stop.duration_s < best.duration_s):
            best = stop
    for delay in search.delays_s:
        longest = min(MAX_STOP_S, 2.0 * (until - junction - delay))
        if best is not None:
            longest = min(longest, 2.0 * (best.duration_s - delay))
        if longest <= 0.0:
            break
        lo, hi = 0.0, longest
        if not screen(Warped(old, delayed_stop(junction, delay, hi)), robot, limits):
            continue
        for _ in range(search.bisections):
            mid = 0.5 * (lo + hi)
            ok = screen(Warped(old, delayed_stop(junction, delay, mid)), robot, limits)
            lo, hi = (lo, mid) if ok else (mid, hi)
        for stretch in (1.0, 1.02, 1.1):  # the certificate also bounds between samples
            stop = Warped(old, delayed_stop(junction, delay, hi * stretch))
            if best is not None and stop.duration_s >= best.duration_s:
                break
            if rates(stop).ok:
                best = stop
                break
    return best


def _braked(
    rates: Callable[[Motion], Certificate],
    old: Motion,
    robot: Scara,
    limits: JointLimits,
    junction: float,
    delay: float,
    until: float,
    shares: tuple[float, ...],
) -> Motion | None:
    """``old`` for ``delay`` after ``junction``, then the braking controller's stop on the first
    share of the limits that passes; None when none does."""
    start = junction + delay
    _, v, acc = state_at(old, start)
    scaled = v / limits.velocity
    u0 = float(np.linalg.norm(scaled))
    if u0 <= 0.0:
        return None
    u1 = float(scaled @ (acc / limits.velocity)) / u0
    arc = ArcTime.of(old, limits.velocity, start, until, step_s=TABLE_STEP_S)
    table = PathTable.of(arc, old, robot, limits)
    for share in shares:
        distance = brake(table, limits, u0, u1, share)
        if distance is None or float(distance(distance.x[-1])) > arc.length:
            continue
        stop: Motion = Warped(old, SpeedStop(arc, distance))
        if delay > 0.0:
            stop = ChainMotion((Window(old, junction, start), stop))
        if screen(stop, robot, limits) and rates(stop).ok:
            return stop
    return None


def screen(motion: Motion, robot: Scara, limits: JointLimits, dt_s: float = 2e-3) -> bool:
    """``motion``'s velocity, acceleration, jerk and effort within the limits at samples every
    ``dt_s`` (the certificate, which also bounds them between samples, decides)."""
    t = np.arange(0.0, motion.duration_s, dt_s)
    q, qd, qdd, qddd = motion.evaluate(np.append(t, motion.duration_s))
    for value, bound in ((qd, limits.velocity), (qdd, limits.acceleration), (qddd, limits.jerk)):
        if np.any(np.abs(value) > bound * SCREEN_SHARE):
            return False
    return bool(np.all(np.abs(efforts(robot, limits, q, qd, qdd)) <= limits.effort * SCREEN_SHARE))


@dataclass(frozen=True)
class PolyWarp:
    """A time warp given as a :class:`scipy.interpolate.PPoly` ``sigma(t)``."""

    sigma: PPoly

    @property
    def duration_s(self) -> float:
        return float(self.sigma.x[-1])

    def breaks(self) -> Array:
        return np.asarray(self.sigma.x)

    def evaluate(self, t: Array) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(t, 0.0, self.duration_s)
        s0, s1, s2, s3 = (np.asarray(self.sigma(tt, nu=k)) for k in range(4))
        return s0, s1, s2, s3


def delayed_stop(t0: float, delay: float, duration: float) -> PolyWarp:
    """The warp that follows the old motion for ``delay`` (``sigma' = 1``), then slows it to rest
    in ``duration`` with ``sigma' = 1 - smoothstep`` (``10x^3 - 15x^4 + 6x^5``, ``x`` the
    share of ``duration``): ``sigma'`` is twice continuously differentiable, so the jerk is
    continuous, at the junction too, and the old motion's own jerk, where it is at its limit,
    gets nothing added at first. It ends at ``t0 + delay + duration / 2``."""
    d = duration
    # sigma = t0 + delay + d (x - 2.5 x^4 + 3 x^5 - x^6), powers of (t - delay) descending.
    slow = [-1.0 / d**5, 3.0 / d**4, -2.5 / d**3, 0.0, 0.0, 1.0, t0 + delay]
    pieces = [slow]
    x = [0.0, d]
    if delay > 0.0:
        pieces.insert(0, [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, t0])
        x = [0.0, delay, delay + d]
    return PolyWarp(PPoly(np.array(pieces).T, np.array(x)))


def _moving_until(old: Motion, vmax: Array, junction: float) -> float:
    """The last time of ``old`` after ``junction`` before its normalised speed first falls
    below a thousandth of its largest (the arc-length time is singular at rest)."""
    t = np.linspace(junction, old.duration_s, 2001)
    w = np.linalg.norm(old.evaluate(t)[1] / vmax, axis=1)
    slow = np.nonzero(w < 1e-3 * w.max())[0]
    return float(t[slow[0] - 1]) if slow.size and slow[0] > 1 else float(t[-1])


def stop_speed(u0: float, u1: float, a: float, j: float) -> PPoly:
    """The distance ``S(t)`` of the least-time stop of a speed ``u`` from ``u(0) = u0 > 0``,
    ``u'(0) = u1`` with ``|u'| <= a`` and ``|u''| <= j``: jerk ``-j`` to the deceleration's
    peak, a plateau at ``-a`` when there is room, jerk ``+j`` to rest; a piecewise cubic with
    ``S(0) = 0``. ``a`` is raised to ``|u1|`` when below it; a speed already braking harder than
    ``j`` allows gets the one phase of constant jerk that lands at rest."""
    if not (u0 > 0 and a > 0 and j > 0 and all(map(math.isfinite, (u0, u1, a, j)))):
        raise ValueError(f"need u0, a, j finite and > 0, got {u0!r}, {a!r}, {j!r}")
    a = max(a, abs(u1))
    room = u0 + (u1**2 - 2.0 * a**2) / (2.0 * j)
    if room >= 0.0:
        peak, plateau = a, room / a
    else:
        peak, plateau = math.sqrt(j * u0 + u1**2 / 2.0), 0.0
    if peak + u1 < 0.0:  # braking harder than needed: one jerk phase to rest
        phases = [(-2.0 * u0 / u1, u1**2 / (2.0 * u0))]
    else:
        phases = [((u1 + peak) / j, -j), (plateau, 0.0), (peak / j, j)]
    x, coef = [0.0], []
    s, u, du = 0.0, u0, u1
    for length, ddu in phases:
        if length <= 0.0:
            continue
        coef.append([ddu / 6.0, du / 2.0, u, s])
        s += u * length + du * length**2 / 2.0 + ddu * length**3 / 6.0
        u += du * length + ddu * length**2 / 2.0
        du += ddu * length
        x.append(x[-1] + length)
    return PPoly(np.array(coef).T, np.array(x))
