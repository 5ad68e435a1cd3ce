"""The plane's checks of a timed motion: the tool point against the true shapes, the map, the reach,
the corridor, the joint box and the ends, along chords between samples; and the plane's
certificate (:func:`plane_certificate`: the toolkit's one certificate with these parts).

Between two samples ``h`` apart the tool path leaves the chord between the sampled points by at
most ``A h^2 / 8``, where ``A`` bounds the Cartesian acceleration on the interval (the larger
sampled ``|p''|`` plus a Cartesian jerk bound times ``h / 2``; the jerk bound follows from the
joint rate limits). The obstacle distance along the chord is exact (``segment_distance``), so the
clearance between samples is at least that minus ``A h^2 / 8``; the map rectangle and the outer
reach circle are convex, so there the end-point values minus the same term are bounds; the
corridor depth (1-Lipschitz) is bounded by ``(d_k + d_{k+1} - l_k) / 2`` with ``l_k`` an upper
bound of the arc length ``h * max |p'|`` (the speed bound from ``|J qd|`` and ``A``); joint
angles by the chord term with the acceleration bound (the reported slack; the joint box is
bounded on every interval by :class:`~optimization.core.joint_box.JointBox`, as for the arm, and
that decides). Each is compared with its tolerance (:mod:`tpp.tolerances`): the clearance (against
the safety margin), the map, the reach and the corridor to ``GEOMETRIC_TOL_M``, start and goal
reached to ``ENDPOINT_TOL``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from optimization.core.bounds import Samples
from optimization.core.certificate import Certificate, Finding, certify
from optimization.core.joint_box import JointBox
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.core.paths import tool_derivatives
from optimization.plane.corridor import DiskCorridor
from scara import Scara
from scara.drake_model import cached_drake_model
from tpp.plane.geometry import ObstacleField, point_segment_distance
from tpp.problem.scenario import Scenario
from tpp.tolerances import ENDPOINT_TOL, GEOMETRIC_TOL_M

__all__ = ["ToolChecks", "plane_certificate"]

Array = NDArray[np.float64]


def _cartesian_jerk_bound(robot: Scara, qd: Array, qdd: Array, qddd: Array) -> float:
    """Bound of ``|p'''|`` from joint-rate bounds (the larger of limits and sampled maxima).

    ``p''' = sum_l l (phi''' n - 3 phi' phi'' e - phi'^3 n)`` for ``phi = theta1, theta1+theta2``.
    """
    v = np.maximum(np.abs(qd).max(axis=0), robot.velocity)
    a = np.maximum(np.abs(qdd).max(axis=0), robot.acceleration)
    j = np.maximum(np.abs(qddd).max(axis=0), robot.jerk)
    rates = ((v[0], a[0], j[0]), (v[0] + v[1], a[0] + a[1], j[0] + j[1]))
    return float(
        sum(
            length * (jj + 3.0 * vv * aa + vv**3)
            for length, (vv, aa, jj) in zip((robot.l1_m, robot.l2_m), rates, strict=True)
        )
    )


def _pairwise_min(x: Array) -> Array:
    return np.minimum(x[:-1], x[1:]) if x.shape[0] > 1 else x


@dataclass(frozen=True)
class ToolChecks:
    """The plane's checks on the samples of a motion (module docstring).

    Attributes
    ----------
    robot : Scara
    scenario : Scenario
        Map, obstacles, safety margin, start and goal.
    field : ObstacleField
        The scenario's exact distances.
    corridor : DiskCorridor or None
        Also check that the tool stays in it (grown by its ``epsilon_m``: its disks were shrunk
        by that much from the free space).
    """

    robot: Scara
    scenario: Scenario
    field: ObstacleField
    corridor: DiskCorridor | None = None

    def check(self, samples: Samples, points: Samples) -> list[Finding]:
        chords = _Chords.of(self.robot, samples)
        out = [self._joints(samples, chords), self._clearance(chords), self._map(chords)]
        out.append(self._reach(chords))
        if self.corridor is not None:
            out.append(self._corridor(self.corridor, chords))
        out.append(self._ends(chords))
        return out

    def _joints(self, samples: Samples, c: _Chords) -> Finding:
        """The joints' reported slack (the joint box itself is bounded on every interval,
        :class:`~optimization.core.joint_box.JointBox`, which decides)."""
        q = samples.q
        q_slack = np.minimum(q - self.robot.q_lower(), self.robot.q_upper() - q)
        q_lb = _pairwise_min(q_slack) - c.q_dev if c.t.size > 1 else q_slack
        return Finding("joint_position", "joint_position_rad", float(q_lb.min()))

    def _clearance(self, c: _Chords) -> Finding:
        """Obstacles: the exact distance along each chord, minus the chord deviation."""
        if self.field.empty:
            return Finding("clearance", "clearance_m", math.inf)
        margin = self.scenario.safety_margin_m
        if c.t.size > 1:
            lb = self.field.segment_distance(c.p[:-1], c.p[1:]) - c.chord_dev - margin
        else:
            lb = self.field.distance(c.p) - margin
        clearance = float(lb.min())
        failure = None
        if clearance < -GEOMETRIC_TOL_M:
            i = int(np.argmin(lb))
            failure = (
                f"the tool comes {-clearance:.3g} m inside the safety margin near t = "
                f"{c.t[i]:.4f} s at ({c.p[i, 0]:.4f}, {c.p[i, 1]:.4f}) m"
            )
        return Finding("clearance", "clearance_m", clearance, failure)

    def _map(self, c: _Chords) -> Finding:
        """The map rectangle (convex: the end points bound the chord)."""
        lo = np.asarray(self.scenario.map.origin, dtype=float)
        hi = lo + np.asarray(self.scenario.map.size, dtype=float)
        rect = np.minimum(c.p - lo, hi - c.p).min(axis=1)
        lb = _pairwise_min(rect) - c.chord_dev if c.t.size > 1 else rect
        return _lower_bound("map", "map_m", lb, c.t, "the tool leaves the map by {:.3g} m")

    def _reach(self, c: _Chords) -> Finding:
        """The reachable annulus: the outer circle is convex; the inner one by the chord's
        distance to the base."""
        robot, p = self.robot, c.p
        rho = np.hypot(p[:, 0], p[:, 1])
        outer = (
            _pairwise_min(robot.r_max_m - rho) - c.chord_dev
            if c.t.size > 1
            else robot.r_max_m - rho
        )
        if c.t.size > 1:
            origin = np.zeros((1, 2))
            inner_d = point_segment_distance(origin, p[:-1], p[1:]) - c.chord_dev - robot.r_min_m
        else:
            inner_d = rho - robot.r_min_m
        lb = np.minimum(outer, inner_d)
        return _lower_bound(
            "reach", "reach_m", lb, c.t, "the tool leaves the reachable annulus by {:.3g} m"
        )

    def _corridor(self, corridor: DiskCorridor, c: _Chords) -> Finding:
        """Inside the chain of disks (its depth is 1-Lipschitz: bounded by the arc length)."""
        depth = corridor.depth(c.p) + corridor.epsilon_m
        lb = 0.5 * (depth[:-1] + depth[1:] - c.arc) if c.t.size > 1 else depth
        return _lower_bound(
            "corridor", "corridor_m", lb, c.t, "the tool leaves the corridor by {:.3g} m"
        )

    def _ends(self, c: _Chords) -> Finding:
        endpoint = max(
            float(np.linalg.norm(c.p[0] - np.asarray(self.scenario.start))),
            float(np.linalg.norm(c.p[-1] - np.asarray(self.scenario.goal))),
        )
        failure = f"start or goal missed by {endpoint:.3g} m" if endpoint > ENDPOINT_TOL else None
        return Finding("endpoint", "endpoint_m", endpoint, failure)


@dataclass(frozen=True)
class _Chords:
    """The tool point at the samples and the terms that bound it between them (module
    docstring): per interval the chord's deviation bound [m], the arc length bound [m], and the
    joints' chord term ``(K, 2)`` [rad]."""

    t: Array
    p: Array
    chord_dev: Array
    arc: Array
    q_dev: Array

    @classmethod
    def of(cls, robot: Scara, s: Samples) -> _Chords:
        t, qdd = s.t, s.qdd
        h = np.diff(t)
        p, v, acc = tool_derivatives(robot, s.q, s.qd, qdd)
        speed = np.linalg.norm(v, axis=1)
        acc_norm = np.linalg.norm(acc, axis=1)
        jerk_c = _cartesian_jerk_bound(robot, s.qd, qdd, s.qddd)
        if t.size < 2:
            return cls(t, p, np.zeros(0), np.zeros(0), np.zeros((0, 2)))
        acc_bound = np.maximum(acc_norm[:-1], acc_norm[1:]) + jerk_c * h / 2.0
        chord_dev = acc_bound * h**2 / 8.0
        arc = h * (0.5 * (speed[:-1] + speed[1:]) + acc_bound * h / 2.0)
        qacc = np.maximum(np.abs(qdd).max(axis=0), robot.acceleration)
        q_dev = qacc[None, :] * (h**2 / 8.0)[:, None]
        return cls(t, p, chord_dev, arc, q_dev)


def _lower_bound(check: str, key: str, lb: Array, t: Array, what: str) -> Finding:
    """The finding of a geometric lower bound ``lb`` per interval: its minimum, and a failure
    (``what`` formatted with how far it is missed, then where) below ``-GEOMETRIC_TOL_M``."""
    slack = float(lb.min())
    failure = None
    if slack < -GEOMETRIC_TOL_M:
        failure = what.format(-slack) + f" near t = {t[int(np.argmin(lb))]:.4f} s"
    return Finding(check, key, slack, failure)


def plane_certificate(
    motion: Motion,
    scenario: Scenario,
    *,
    robot: Scara | None = None,
    field: ObstacleField | None = None,
    corridor: DiskCorridor | None = None,
    dt_s: float = 1e-3,
    max_samples: int = 5_000_000,
    rest: tuple[bool, bool] = (True, True),
) -> Certificate:
    """The certificate of a motion of the tool point (:func:`optimization.core.certificate.certify`
    with :class:`ToolChecks`; the torques at the samples from Drake's plant). Never raises on a
    violation.

    Parameters
    ----------
    motion : Motion
        The timed trajectory of joints 1-2, from ``scenario.start`` to ``scenario.goal``.
    scenario : Scenario
    robot : Scara, keyword-only
        Limits and kinematics; default ``Scara()``.
    field : ObstacleField, keyword-only
        Exact distances; built from ``scenario`` when omitted.
    corridor : DiskCorridor, keyword-only
        Also check that the tool stays in it.
    dt_s : float, keyword-only
        Sampling step [s], default 1 ms.
    max_samples : int, keyword-only
        A longer motion fails the ``"duration"`` check without being sampled.
    rest : (bool, bool), keyword-only
        At rest at the start, at the end (default both; a replanned continuation starts moving).
    """
    robot = robot if robot is not None else Scara()
    field = field if field is not None else ObstacleField.from_scenario(scenario)
    return certify(
        motion,
        robot,
        JointLimits.plane(robot),
        sampled_parts=[ToolChecks(robot, scenario, field, corridor)],
        interval_parts=[JointBox.of(robot, 2)],
        sample_efforts=cached_drake_model(robot).inverse_dynamics,
        dt_s=dt_s,
        max_samples=max_samples,
        rest=rest,
    )
