"""The certificate of a three-joint motion: every limit and every body's clearance, over the whole
duration, between samples included.

The motion is sampled every ``dt_s`` and at its breakpoints (where a derivative up to the jerk
may kink). The motions this toolkit builds have a jerk that is linear between consecutive
breakpoints (quartic B-splines; straight joint-space segments under a smoothed toppra law), so on
an interval ``[t_k, t_k + h]`` between samples:

- ``|jerk| <= J = max(|j_k|, |j_k+1|)`` (exact);
- ``|qdd| <= A = max(|a_k|, |a_k+1|) + J h / 2``, ``|qd| <= V = max(|v_k|, |v_k+1|) + A h / 2``,
  joint by joint (a function whose slope is bounded by ``S`` exceeds its larger end value by at
  most ``S h / 2``);
- the efforts: ``|tau| <= max(|tau_k|, |tau_k+1|) + R h / 2`` with ``R`` a bound on ``|d tau /
  dt|`` from ``V``, ``A``, ``J`` (:func:`optimization.core.bounds.effort_rate_bound`);
- clearance: no point of body ``b`` moves faster than ``L_b . V`` (its speed bounds,
  :func:`scara.bodies.lipschitz_bounds`), so its clearance on the interval is at least
  ``(c_k + c_k+1 - L_b . V h) / 2``; the tool tip's distance inside the map likewise.

Each bound is compared with its limit; an interval whose bound breaks one is halved and bounded
again (up to ``MAX_REFINE`` times: near a point of contact the bound needs short intervals),
and the motion fails only where that does not clear it. The smallest clearance bound per body
is what the result file reports as ``clearance_m``.

A pick-and-place leg (``keep_m``) must also leave its start straight up over the first
``keep_m[0]`` of the quill's stroke and arrive straight down over the last ``keep_m[1]``: the
tool tip's plan-view position is compared with the station's at every sample until the tip is
that high (``vertical_drift_m``; at most :data:`VERTICAL_TOL_M`). The motions built for legs
keep joints 1-2 exactly still there (pinned control points, or a straight vertical segment), so
samples suffice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.bounds import effort_rate_bound
from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import Motion, sample_times
from scara import Scara
from scara.bodies import MOVING_BODIES, Prism, body_distances, lipschitz_bounds
from scara.kinematics import fk

__all__ = [
    "VERTICAL_TOL_M",
    "ArmCertificate",
    "certify_arm",
    "effort_rate_bound",
    "vertical_drift_m",
]

Array = NDArray[np.float64]
#: Slack on the limits and on the end conditions.
_RTOL = 1e-9
_END_TOL = 1e-6
#: Slack on the joint limits [rad, m].
_JOINT_TOL = 1e-9
#: Halvings of an interval whose bounds break a limit before it counts as a failure.
MAX_REFINE = 12
#: How far the tool tip may move in plan view during a vertical depart or approach [m].
VERTICAL_TOL_M = 1e-6


@dataclass(frozen=True)
class ArmCertificate:
    """What :func:`certify_arm` found.

    Attributes
    ----------
    ok : bool
    clearance_m : dict
        Per body, the certified lower bound of its distance to the nearest obstacle solid minus
        the safety margin over the whole motion [m].
    sampled_clearance_m : dict
        The same at the samples only [m].
    ratios : dict
        Per quantity (velocity, acceleration, jerk, effort) the largest bound over the motion
        divided by the limit, per joint.
    reasons : tuple of str
        What failed (empty when ``ok``).
    """

    ok: bool
    dt_s: float
    samples: int
    clearance_m: dict[str, float]
    sampled_clearance_m: dict[str, float]
    ratios: dict[str, list[float]]
    reasons: tuple[str, ...] = field(default=())
    vertical_drift_m: float | None = None  # only for legs with a depart or approach

    def to_json(self) -> dict[str, Any]:
        out = {
            "ok": self.ok,
            "dt": self.dt_s,
            "samples": self.samples,
            # No obstacle at all: no finite clearance (null).
            "clearance_m": {k: _finite_or_none(v) for k, v in self.clearance_m.items()},
            "sampled_clearance_m": {
                k: _finite_or_none(v) for k, v in self.sampled_clearance_m.items()
            },
            "limit_ratios": {k: list(v) for k, v in self.ratios.items()},
            "reasons": list(self.reasons),
        }
        if self.vertical_drift_m is not None:
            out["vertical_drift_m"] = self.vertical_drift_m
        return out


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def vertical_drift_m(robot: Scara, q: Array, keep_m: tuple[float, float]) -> float:
    """The largest plan-view distance of the tool tip from the first (last) sample's while the
    samples ``q`` ``(N, 3)`` have not yet risen ``keep_m[0]`` (have already sunk to within
    ``keep_m[1]`` of the end) [m]; 0 when nothing is kept."""
    xy = fk(robot, q[:, :2])
    d3 = q[:, 2]
    drift = 0.0
    for keep, order in ((keep_m[0], slice(None)), (keep_m[1], slice(None, None, -1))):
        if keep <= 0:
            continue
        d, p = d3[order], xy[order]
        high = np.nonzero(d <= d[0] - keep + 1e-12)[0]
        last = int(high[0]) if high.size else d.size - 1
        drift = max(drift, float(np.max(np.linalg.norm(p[: last + 1] - p[0], axis=1))))
    return drift


@dataclass(frozen=True)
class _Samples:
    """A motion evaluated at increasing times, with what the bounds need at each."""

    t: Array
    q: Array
    qd: Array
    qdd: Array
    qddd: Array
    tau: Array
    clear: Array  # (N, 3) per body: distance to the nearest prism minus the margin
    inside: Array  # (N,) the tool tip's distance inside the map (+ tolerance)


class _Checker:
    """Evaluates a motion and bounds its intervals (module docstring)."""

    def __init__(
        self,
        motion: Motion,
        robot: Scara,
        limits: JointLimits,
        prisms: list[Prism],
        margin_m: float,
        map_lo: Array,
        map_hi: Array,
    ) -> None:
        self.motion, self.robot, self.limits = motion, robot, limits
        self.prisms, self.margin_m = prisms, margin_m
        self.map_lo, self.map_hi = map_lo, map_hi
        speeds = lipschitz_bounds(robot)
        self.speeds = np.vstack([speeds[name] for name in MOVING_BODIES])  # (3 bodies, 3)
        self.tip_speed = np.array([robot.l1_m + robot.l2_m, robot.l2_m, 0.0])
        self.joint_box = (
            np.array([*robot.q_lower(), 0.0]),
            np.array([*robot.q_upper(), robot.d3_max_m]),
        )

    def sample(self, t: Array) -> _Samples:
        q, qd, qdd, qddd = self.motion.evaluate(t)
        tau = efforts(self.robot, self.limits, q, qd, qdd)
        dist = body_distances(self.robot, q, self.prisms)
        clear = np.column_stack(
            [np.min(dist[name], axis=1, initial=math.inf) for name in MOVING_BODIES]
        )
        tip = fk(self.robot, q[:, :2])
        inside = np.minimum(tip - self.map_lo, self.map_hi - tip).min(axis=1) + 1e-6
        return _Samples(t, q, qd, qdd, qddd, tau, clear - self.margin_m, inside)

    def bounds(self, a: _Samples, b: _Samples) -> dict[str, Array]:
        """Per interval ``[a_k, b_k]``: bounds on jerk, acceleration, velocity, effort (per
        joint), the lower bounds of the bodies' clearances and the tip's, and the joint range."""
        h = b.t - a.t

        def over(x: Array, y: Array, slope: Array) -> Array:
            return np.asarray(np.maximum(np.abs(x), np.abs(y)) + 0.5 * slope * h[:, None])

        jerk = np.maximum(np.abs(a.qddd), np.abs(b.qddd))
        acc = over(a.qdd, b.qdd, jerk)
        vel = over(a.qd, b.qd, acc)
        rate = effort_rate_bound(self.robot, self.limits.payload_kg, vel, acc, jerk)
        effort = over(a.tau, b.tau, rate)
        moved = vel @ self.speeds.T  # (K, 3 bodies)
        clear = 0.5 * (a.clear + b.clear - moved * h[:, None])
        inside = 0.5 * (a.inside + b.inside - (vel @ self.tip_speed) * h)
        reach = 0.5 * vel * h[:, None]
        q_lo = np.minimum(a.q, b.q) - reach
        q_hi = np.maximum(a.q, b.q) + reach
        return dict(
            jerk=jerk,
            acceleration=acc,
            velocity=vel,
            effort=effort,
            clear=clear,
            inside=inside,
            q_lo=q_lo,
            q_hi=q_hi,
        )

    def failing(self, a: _Samples, b: _Samples, bound: dict[str, Array]) -> NDArray[np.bool_]:
        """Intervals whose bounds break a limit although both ends keep it: a finer look may
        clear them (an end that breaks a limit fails for good)."""
        lim = self.limits
        tol = 1 + _RTOL
        bad = np.zeros(a.t.size, dtype=bool)
        ends_ok = np.ones(a.t.size, dtype=bool)
        for name, attr, limit in (
            ("velocity", "qd", lim.velocity),
            ("acceleration", "qdd", lim.acceleration),
            ("effort", "tau", lim.effort),
        ):
            bad |= np.any(bound[name] > limit * tol, axis=1)
            for end in (a, b):
                ends_ok &= np.all(np.abs(getattr(end, attr)) <= limit * tol, axis=1)
        bad |= np.any(bound["clear"] < 0.0, axis=1) | (bound["inside"] < 0.0)
        for end in (a, b):
            ends_ok &= np.all(end.clear >= 0.0, axis=1) & (end.inside >= 0.0)
        # The joint limits: a motion that comes to rest on one (the quill fully up) needs short
        # intervals there for the bound to clear it.
        lo, hi = self.joint_box
        bad |= np.any(bound["q_lo"] < lo - _JOINT_TOL, axis=1)
        bad |= np.any(bound["q_hi"] > hi + _JOINT_TOL, axis=1)
        for end in (a, b):
            ends_ok &= np.all((end.q >= lo - _JOINT_TOL) & (end.q <= hi + _JOINT_TOL), axis=1)
        return np.asarray(bad & ends_ok)


def _take(s: _Samples, index: NDArray[np.intp]) -> _Samples:
    return _Samples(*(getattr(s, f)[index] for f in _Samples.__dataclass_fields__))


def _join(parts: list[_Samples]) -> _Samples:
    return _Samples(
        *(np.concatenate([getattr(p, f) for p in parts]) for f in _Samples.__dataclass_fields__)
    )


def certify_arm(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    prisms: tuple[Prism, ...] | list[Prism],
    margin_m: float,
    map_lo: Array,
    map_hi: Array,
    start: Array,
    goal: Array,
    *,
    dt_s: float = 1e-3,
    max_refine: int = MAX_REFINE,
    keep_m: tuple[float, float] | None = None,
) -> ArmCertificate:
    """Check ``motion`` (``q = [theta1, theta2, d3]``) over its whole duration (module
    docstring) and return the certificate. An interval whose bounds break a limit is halved
    and its halves bounded again, up to ``max_refine`` times, before it counts as a failure.
    ``keep_m``: a leg's vertical depart and approach (module docstring)."""
    check = _Checker(motion, robot, limits, list(prisms), margin_m, map_lo, map_hi)
    t = sample_times(motion.duration_s, dt_s)
    t = np.union1d(t, np.clip(motion.breakpoints_s(), 0.0, motion.duration_s))
    points = check.sample(t)
    n = t.size
    a, b = _take(points, np.arange(n - 1)), _take(points, np.arange(1, n))
    kept: list[dict[str, Array]] = []
    for _ in range(max_refine + 1):
        bound = check.bounds(a, b)
        bad = check.failing(a, b, bound)
        kept.append({k: v[~bad] for k, v in bound.items()})
        if not bad.any():
            break
        idx = np.nonzero(bad)[0]
        a, b = _take(a, idx), _take(b, idx)
        mid = check.sample(0.5 * (a.t + b.t))
        a, b = _join([a, mid]), _join([mid, b])
    else:
        kept.append(check.bounds(a, b))  # what is left unproven counts as it is
    merged = {k: np.concatenate([part[k] for part in kept]) for k in kept[0]}
    reasons: list[str] = []
    ratios: dict[str, list[float]] = {}
    for name, lim in (
        ("velocity", limits.velocity),
        ("acceleration", limits.acceleration),
        ("jerk", limits.jerk),
        ("effort", limits.effort),
    ):
        ratios[name] = (merged[name].max(axis=0, initial=0.0) / lim).tolist()
        for i, r in enumerate(ratios[name]):
            if r > 1.0 + _RTOL:
                reasons.append(f"{name} of joint {i + 1} reaches {r:.6g} x its limit")
    lo, hi = check.joint_box
    for i in range(3):
        if merged["q_lo"][:, i].min(initial=math.inf) < lo[i] - _JOINT_TOL or (
            merged["q_hi"][:, i].max(initial=-math.inf) > hi[i] + _JOINT_TOL
        ):
            reasons.append(f"joint {i + 1} may leave its limits")
    clearance = {
        name: float(merged["clear"][:, k].min(initial=math.inf))
        for k, name in enumerate(MOVING_BODIES)
    }
    sampled = {
        name: float(points.clear[:, k].min(initial=math.inf))
        for k, name in enumerate(MOVING_BODIES)
    }
    for name, c in clearance.items():
        if c < 0.0:
            reasons.append(f"{name}'s clearance may drop to {c:.6g} m")
    if merged["inside"].min(initial=math.inf) < 0.0:
        reasons.append("the tool tip may leave the map")
    if np.max(np.abs(points.q[0] - start)) > _END_TOL or (
        np.max(np.abs(points.q[-1] - goal)) > _END_TOL
    ):
        reasons.append("the motion does not join start and goal")
    ends = np.abs(np.vstack([points.qd[[0, -1]], points.qdd[[0, -1]]]))
    if ends.max() > _END_TOL:
        reasons.append("the motion does not start and end at rest")
    drift = None
    if keep_m is not None:
        drift = vertical_drift_m(robot, points.q, keep_m)
        if drift > VERTICAL_TOL_M:
            reasons.append(f"the tool moves {drift:.3g} m in plan view during depart or approach")
    return ArmCertificate(
        ok=not reasons,
        dt_s=dt_s,
        samples=int(n),
        clearance_m=clearance,
        sampled_clearance_m=sampled,
        ratios=ratios,
        reasons=tuple(reasons),
        vertical_drift_m=drift,
    )
