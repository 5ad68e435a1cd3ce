"""The whole arm's checks of a timed motion, bounded on every interval between samples, and the
arm's certificate (:func:`arm_certificate`: the toolkit's one certificate with these parts).

On an interval ``[t_k, t_k + h]`` the joints move at most ``V h`` (``V`` the interval's velocity
bound, :mod:`optimization.core.bounds`), so:

- **clearance** (:class:`BodyClearance`): no point of body ``b`` moves faster than ``L_b . V``
  (its speed bounds, :func:`scara.bodies.lipschitz_bounds`), so its clearance on the interval is
  at least ``(c_k + c_k+1 - L_b . V h) / 2``; the smallest bound per body is what the result
  file reports as ``clearance_m``;
- **the map** (:class:`TipInMap`): the tool tip's distance inside the map rectangle likewise,
  with the tip's speed bound;
- **the joint box** (:class:`~optimization.core.joint_box.JointBox`, shared with the plane):
  each joint stays within ``V h / 2`` of its end values.

Intervals whose bound breaks one of these are halved with the rates. Each is compared with its
tolerance (:mod:`tpp.tolerances`): the clearance (against the safety margin) and the map to
``GEOMETRIC_TOL_M`` (the map test includes it), the joint box to ``JOINT_TOL``; the ends reached
to ``ENDPOINT_TOL`` (:class:`JointEnds`).

A pick-and-place leg (``keep_m``) must also leave its start straight up over the first
``keep_m[0]`` of the quill's stroke and arrive straight down over the last ``keep_m[1]``: the
tool tip's plan-view position is compared with the station's at every sample until the tip is
that high (:class:`VerticalEnds`, at most ``VERTICAL_TOL_M``). The motions built for legs keep
joints 1-2 exactly still there (pinned control points, or a straight vertical segment), so
samples suffice.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from optimization.core.bounds import Intervals, Samples
from optimization.core.certificate import Certificate, Finding, IntervalCheck, certify
from optimization.core.joint_box import JointBox
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from scara import Scara
from scara.bodies import MOVING_BODIES, Prism, clearance_bounds, lipschitz_bounds
from scara.kinematics import fk
from tpp.cspace.checker import prisms_of
from tpp.problem.scenario3d import Scenario3D
from tpp.tolerances import ENDPOINT_TOL, GEOMETRIC_TOL_M, HARD_TOL_M, VERTICAL_TOL_M

__all__ = [
    "BodyClearance",
    "JointEnds",
    "TipInMap",
    "VerticalEnds",
    "arm_certificate",
    "vertical_drift_m",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BodyClearance:
    """Each moving body's distance to the nearest obstacle solid minus the safety margin."""

    robot: Scara
    prisms: tuple[Prism, ...]
    margin_m: float
    speeds: Array = field(init=False, repr=False)  # (3 bodies, 3 joints) [m per joint unit]

    def __post_init__(self) -> None:
        bounds = lipschitz_bounds(self.robot)
        object.__setattr__(self, "speeds", np.vstack([bounds[name] for name in MOVING_BODIES]))

    def sample(self, q: Array) -> dict[str, Array]:
        # Exact everywhere: the minimum of body_distances over the prisms, bit for bit (compiled).
        dist = clearance_bounds(self.robot, q, self.prisms, exact_below_m=math.inf)
        clear = np.column_stack([dist[name] for name in MOVING_BODIES])
        return {"clear": clear - self.margin_m}

    def bound(self, a: Samples, b: Samples, velocity: Array) -> dict[str, Array]:
        h = b.t - a.t
        moved = velocity @ self.speeds.T  # (K, 3 bodies)
        return {"clear": 0.5 * (a.parts["clear"] + b.parts["clear"] - moved * h[:, None])}

    def breaks(self, bound: dict[str, Array]) -> NDArray[np.bool_]:
        return np.asarray(np.any(bound["clear"] < 0.0, axis=1))

    def holds(self, s: Samples) -> NDArray[np.bool_]:
        return np.asarray(np.all(s.parts["clear"] >= 0.0, axis=1))

    def findings(self, intervals: Intervals) -> list[Finding]:
        bound, sampled = intervals.bounds["clear"], intervals.points.parts["clear"]
        out = []
        for k, name in enumerate(MOVING_BODIES):
            c = float(bound[:, k].min(initial=math.inf))
            failure = f"{name}'s clearance may drop to {c:.6g} m" if c < -GEOMETRIC_TOL_M else None
            out.append(Finding("clearance", name, c, failure, group="clearance_m"))
        for k, name in enumerate(MOVING_BODIES):
            c = float(sampled[:, k].min(initial=math.inf))
            out.append(Finding("clearance", name, c, group="sampled_clearance_m"))
        return out


@dataclass(frozen=True)
class TipInMap:
    """The tool tip's plan-view distance inside the map rectangle (plus ``HARD_TOL_M``)."""

    robot: Scara
    map_lo: Array
    map_hi: Array

    def sample(self, q: Array) -> dict[str, Array]:
        tip = fk(self.robot, q[:, :2])
        inside = np.minimum(tip - self.map_lo, self.map_hi - tip).min(axis=1) + HARD_TOL_M
        return {"inside": inside}

    def bound(self, a: Samples, b: Samples, velocity: Array) -> dict[str, Array]:
        h = b.t - a.t
        speed = np.array([self.robot.l1_m + self.robot.l2_m, self.robot.l2_m, 0.0])
        return {"inside": 0.5 * (a.parts["inside"] + b.parts["inside"] - (velocity @ speed) * h)}

    def breaks(self, bound: dict[str, Array]) -> NDArray[np.bool_]:
        return np.asarray(bound["inside"] < 0.0)

    def holds(self, s: Samples) -> NDArray[np.bool_]:
        return np.asarray(s.parts["inside"] >= 0.0)

    def findings(self, intervals: Intervals) -> list[Finding]:
        inside = float(intervals.bounds["inside"].min(initial=math.inf))
        failure = "the tool tip may leave the map" if inside < 0.0 else None
        return [Finding("map", "map_m", inside - HARD_TOL_M, failure)]


@dataclass(frozen=True)
class JointEnds:
    """The motion starts at ``start`` and ends at ``goal`` (joint positions)."""

    start: Array
    goal: Array

    def check(self, samples: Samples, points: Samples) -> list[Finding]:
        q = samples.q
        miss = max(
            float(np.max(np.abs(q[0] - self.start))), float(np.max(np.abs(q[-1] - self.goal)))
        )
        failure = "the motion does not join start and goal" if miss > ENDPOINT_TOL else None
        return [Finding("endpoint", "endpoint", miss, failure)]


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
class VerticalEnds:
    """A leg's depart and approach are vertical (module docstring), on every sample and
    breakpoint."""

    robot: Scara
    keep_m: tuple[float, float]

    def check(self, samples: Samples, points: Samples) -> list[Finding]:
        drift = vertical_drift_m(self.robot, points.q, self.keep_m)
        failure = None
        if drift > VERTICAL_TOL_M:
            failure = f"the tool moves {drift:.3g} m in plan view during depart or approach"
        return [Finding("vertical", "vertical_drift_m", drift, failure, group="vertical")]


def arm_certificate(
    motion: Motion,
    scenario: Scenario3D,
    *,
    robot: Scara,
    limits: JointLimits,
    start: Array,
    goal: Array,
    dt_s: float = 1e-3,
    keep_m: tuple[float, float] | None = None,
    prisms: Sequence[Prism] | None = None,
    rest: tuple[bool, bool] = (True, True),
) -> Certificate:
    """The certificate of a motion of the whole arm (``q = [theta1, theta2, d3]``) from ``start``
    to ``goal`` in ``scenario``: the toolkit's one certificate
    (:func:`optimization.core.certificate.certify`) with the bodies' clearances, the tip over the
    map and the joint box bounded on every interval, the ends, and a leg's vertical depart and
    approach (``keep_m``). ``prisms``: the scenario's solids, when already built
    (:func:`tpp.cspace.checker.prisms_of`); ``rest``: at rest at the start, at the end (a
    replanned continuation starts moving). Never raises on a violation."""
    lo = np.asarray(scenario.map.origin, dtype=float)
    hi = lo + np.asarray(scenario.map.size, dtype=float)
    solids = tuple(prisms) if prisms is not None else prisms_of(scenario)
    parts: list[IntervalCheck] = [
        JointBox.of(robot, 3),
        BodyClearance(robot, solids, scenario.safety_margin_m),
        TipInMap(robot, lo, hi),
    ]
    sampled: list[JointEnds | VerticalEnds] = [JointEnds(np.asarray(start), np.asarray(goal))]
    if keep_m is not None:
        sampled.append(VerticalEnds(robot, keep_m))
    return certify(
        motion, robot, limits, sampled_parts=sampled, interval_parts=parts, dt_s=dt_s, rest=rest
    )
