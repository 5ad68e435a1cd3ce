"""Dense certification of a timed motion against every limit of the robot and the scenario.

The motion is sampled on the result file's grid (``t = k dt`` while ``t < duration``, then the
duration; ``dt`` = 1 ms by default) with analytic derivatives, and the torque comes from Drake's
``CalcInverseDynamics`` (:class:`scara.drake_model.DrakeInverseDynamics`). Checks and tolerances:

- ``|qd|``, ``|qdd|``, ``|qddd|``, ``|tau|`` per joint at every sample, within the limit times
  ``1 + 1e-9`` (:data:`RELATIVE_TOLERANCE`), and **between samples**: their bounds on every
  interval (the breakpoints added, intervals halved where a bound is close;
  :mod:`optimization.core.bounds`) within the same tolerance. The slacks reported are the sampled
  ones (the result file's ``margins``); the bounds decide ``ok`` too;
- joint angles in their box; the tool point at least ``safety_margin`` from the obstacles' true
  shapes, inside the map rectangle and inside the reachable annulus ``[r_min, r_max]``, at every
  sample **and between samples**, each to :data:`GEOMETRIC_TOLERANCE_M` (1e-6 m or rad, the
  documented tolerance on the hard workspace limits, ``docs/formats.md``);
- optionally, the tool point inside the corridor (grown by its ``epsilon_m``: its disks were
  shrunk by that much from the free space);
- start and goal reached to 1e-6 m, at rest (``|qd|``, ``|qdd|`` <= 1e-9) at both ends.

Between two samples ``h`` apart the tool path leaves the chord between the sampled points by at
most ``A h^2 / 8``, where ``A`` bounds the Cartesian acceleration on the interval (the larger
sampled ``|p''|`` plus a Cartesian jerk bound times ``h / 2``; the jerk bound follows from the
joint rate limits). The obstacle distance along the chord is exact (``segment_distance``), so the
clearance between samples is at least that minus ``A h^2 / 8``; the map rectangle and the outer
reach circle are convex, so there the end-point values minus the same term are bounds; the
corridor depth (1-Lipschitz) is bounded by ``(d_k + d_{k+1} - l_k) / 2`` with ``l_k`` an upper
bound of the arc length ``h * max |p'|`` (the speed bound from ``|J qd|`` and ``A``); joint
angles by the chord term with the acceleration bound. ``certify`` never raises on a violation: it
reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from optimization.core.bounds import RateBounds, rate_bounds
from optimization.core.motion import Motion, sample_times, tool_derivatives
from optimization.plane.corridor import Corridor
from scara import Scara
from scara.drake_model import cached_drake_model
from tpp.plane.geometry import ObstacleField, point_segment_distance
from tpp.problem.scenario import Scenario

__all__ = ["GEOMETRIC_TOLERANCE_M", "RELATIVE_TOLERANCE", "Certificate", "certify"]

Array = NDArray[np.float64]

#: Relative tolerance on the velocity, acceleration, jerk and torque limits.
RELATIVE_TOLERANCE = 1e-9
#: Absolute tolerance on clearance, map, reach and joint-angle limits [m] or [rad].
GEOMETRIC_TOLERANCE_M = 1e-6
#: Tolerance on reaching start and goal [m], and on being at rest there [rad/s, rad/s^2].
ENDPOINT_TOLERANCE_M = 1e-6
REST_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`certify`: the smallest slack of every check.

    Rate slacks are relative (``1 - max |x| / limit``, negative = violated); geometric slacks are
    absolute, between samples included (negative = violated).

    Attributes
    ----------
    ok : bool
        Every check passed within its tolerance.
    failures : tuple of str
        One message per failed check, naming it and the worst value.
    failed_checks : tuple of str
        The names of the failed checks (``"velocity"``, ``"clearance"``, ``"corridor"``, ...).
    dt_s, duration_s : float
        Sampling step and motion duration [s].
    num_samples : int
    joint_position_rad : float
        Smallest distance of a joint angle to its limit [rad].
    velocity, acceleration, jerk, torque : float
        ``1 - max_i max_t |x_i(t)| / limit_i``.
    clearance_m : float
        Smallest obstacle distance minus the safety margin [m] (``inf`` without obstacles).
    map_m : float
        Smallest distance of the tool to the map rectangle's edge, inside positive [m].
    reach_m : float
        Smallest distance to the reachable annulus' edges, inside positive [m].
    corridor_m : float or None
        Smallest depth inside the corridor grown by its epsilon [m]; None when not checked.
    endpoint_m : float
        Larger of the distances start-to-first and goal-to-last tool point [m].
    rest : float
        Largest ``|qd|`` or ``|qdd|`` at either end [rad/s or rad/s^2].
    max_tool_speed_m_s : float
        Largest sampled tool speed [m/s].
    between_samples : RateBounds or None
        The bounds of the rates and torques between samples (:mod:`optimization.core.bounds`);
        None when the motion was not sampled or not finite. ``ok`` needs them within the limits.
    """

    ok: bool
    failures: tuple[str, ...]
    failed_checks: tuple[str, ...]
    dt_s: float
    duration_s: float
    num_samples: int
    joint_position_rad: float
    velocity: float
    acceleration: float
    jerk: float
    torque: float
    clearance_m: float
    map_m: float
    reach_m: float
    corridor_m: float | None
    endpoint_m: float
    rest: float
    max_tool_speed_m_s: float
    between_samples: RateBounds | None = None

    def margins(self) -> dict[str, float]:
        """Return the slacks by name (the corridor's only if it was checked)."""
        out = {
            "joint_position_rad": self.joint_position_rad,
            "velocity": self.velocity,
            "acceleration": self.acceleration,
            "jerk": self.jerk,
            "torque": self.torque,
            "clearance_m": self.clearance_m,
            "map_m": self.map_m,
            "reach_m": self.reach_m,
        }
        if self.corridor_m is not None:
            out["corridor_m"] = self.corridor_m
        return out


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


def certify(
    motion: Motion,
    scenario: Scenario,
    *,
    robot: Scara | None = None,
    field: ObstacleField | None = None,
    corridor: Corridor | None = None,
    dt_s: float = 1e-3,
    max_samples: int = 5_000_000,
) -> Certificate:
    """Check every limit on a dense time grid; report margins, never raise on violation.

    Parameters
    ----------
    motion : Motion
        The timed trajectory, from ``scenario.start`` to ``scenario.goal``.
    scenario : Scenario
        Map, obstacles, safety margin, start and goal.
    robot : Scara, keyword-only
        Limits and kinematics; default ``Scara()``.
    field : ObstacleField, keyword-only
        Exact distances; built from ``scenario`` when omitted.
    corridor : Corridor, keyword-only
        Also check that the tool stays in it (grown by ``corridor.epsilon_m``).
    dt_s : float, keyword-only
        Sampling step [s], default 1 ms.
    max_samples : int, keyword-only
        A longer motion fails the ``"duration"`` check without being sampled.

    Returns
    -------
    Certificate
    """
    robot = robot if robot is not None else Scara()
    field = field if field is not None else ObstacleField.from_scenario(scenario)
    idyn = cached_drake_model(robot).inverse_dynamics
    failures: list[str] = []
    checks: list[str] = []

    def fail(check: str, message: str) -> None:
        checks.append(check)
        failures.append(message)

    if not (math.isfinite(motion.duration_s) and motion.duration_s / dt_s <= max_samples):
        fail("duration", f"duration {motion.duration_s!r} s needs more than {max_samples} samples")
        nan = math.nan
        return Certificate(
            False,
            tuple(failures),
            tuple(checks),
            float(dt_s),
            float(motion.duration_s),
            0,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            None,
            nan,
            nan,
            nan,
        )

    t = sample_times(motion.duration_s, dt_s)
    q, qd, qdd, qddd = motion.evaluate(t)
    finite = all(np.all(np.isfinite(x)) for x in (q, qd, qdd, qddd))
    if not finite:
        fail("finite", "the motion has non-finite samples")
        q, qd, qdd, qddd = (
            np.nan_to_num(x, nan=1e9, posinf=1e9, neginf=-1e9) for x in (q, qd, qdd, qddd)
        )
    tau = np.asarray(idyn(q, qd, qdd), dtype=float)
    h = np.diff(t)

    # Rate limits at the samples.
    slacks: dict[str, float] = {}
    for name, x, lim in (
        ("velocity", qd, robot.velocity),
        ("acceleration", qdd, robot.acceleration),
        ("jerk", qddd, robot.jerk),
        ("torque", tau, robot.torque),
    ):
        ratio = np.abs(x) / np.asarray(lim)
        worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        slacks[name] = 1.0 - float(ratio[worst])
        if slacks[name] < -RELATIVE_TOLERANCE:
            fail(
                name,
                f"{name} of joint {worst[1] + 1} is {abs(float(x[worst])):.6g} at t = "
                f"{t[worst[0]]:.4f} s, over its limit {lim[worst[1]]:.6g}",
            )
    # The same limits between samples (and at the breakpoints), where the samples keep them.
    between = rate_bounds(motion, robot, dt_s=dt_s) if finite else None
    if between is not None:
        for name, ratios in between.ratios.items():
            j = int(np.argmax(ratios))
            if ratios[j] > 1.0 + RELATIVE_TOLERANCE and name not in checks:
                fail(
                    name,
                    f"{name} of joint {j + 1} may reach {ratios[j]:.9g} x its limit between "
                    f"samples near t = {between.worst_time_s[name]:.4f} s",
                )

    # Cartesian kinematics and the between-sample terms.
    p, v, acc = tool_derivatives(robot, q, qd, qdd)
    speed = np.linalg.norm(v, axis=1)
    acc_norm = np.linalg.norm(acc, axis=1)
    jerk_c = _cartesian_jerk_bound(robot, qd, qdd, qddd)
    if t.size > 1:
        acc_bound = np.maximum(acc_norm[:-1], acc_norm[1:]) + jerk_c * h / 2.0
        chord_dev = acc_bound * h**2 / 8.0
        arc = h * (0.5 * (speed[:-1] + speed[1:]) + acc_bound * h / 2.0)
        qacc = np.maximum(np.abs(qdd).max(axis=0), robot.acceleration)
        q_dev = (qacc[None, :] + 0.0) * (h**2 / 8.0)[:, None]
    else:
        chord_dev = arc = np.zeros(0)
        q_dev = np.zeros((0, 2))

    def pairwise_min(x: Array) -> Array:
        return np.minimum(x[:-1], x[1:]) if x.shape[0] > 1 else x

    # Joint angles.
    q_slack = np.minimum(q - robot.q_lower(), robot.q_upper() - q)
    q_lb = pairwise_min(q_slack) - q_dev if t.size > 1 else q_slack
    joint_slack = float(q_lb.min())
    if joint_slack < -GEOMETRIC_TOLERANCE_M:
        i_q, j_q = (int(x) for x in np.unravel_index(int(np.argmin(q_lb)), q_lb.shape))
        fail(
            "joint_position",
            f"joint {j_q + 1} leaves its limits by {-joint_slack:.3g} rad near t = {t[i_q]:.4f} s",
        )

    margin = scenario.safety_margin_m
    # Obstacles: exact distance along each chord, minus the chord deviation.
    if field.empty:
        clearance = math.inf
    else:
        if t.size > 1:
            lb = field.segment_distance(p[:-1], p[1:]) - chord_dev - margin
        else:
            lb = field.distance(p) - margin
        clearance = float(lb.min())
        if clearance < -GEOMETRIC_TOLERANCE_M:
            i = int(np.argmin(lb))
            fail(
                "clearance",
                f"the tool comes {-clearance:.3g} m inside the safety margin near t = {t[i]:.4f} s "
                f"at ({p[i, 0]:.4f}, {p[i, 1]:.4f}) m",
            )

    # Map rectangle (convex: the end points bound the chord).
    lo = np.asarray(scenario.map.origin, dtype=float)
    hi = lo + np.asarray(scenario.map.size, dtype=float)
    rect = np.minimum(p - lo, hi - p).min(axis=1)
    rect_lb = pairwise_min(rect) - chord_dev if t.size > 1 else rect
    map_slack = float(rect_lb.min())
    if map_slack < -GEOMETRIC_TOLERANCE_M:
        i = int(np.argmin(rect_lb))
        fail("map", f"the tool leaves the map by {-map_slack:.3g} m near t = {t[i]:.4f} s")

    # Reachable annulus: outer circle convex; inner one by the chord's distance to the base.
    rho = np.hypot(p[:, 0], p[:, 1])
    outer = pairwise_min(robot.r_max_m - rho) - chord_dev if t.size > 1 else robot.r_max_m - rho
    if t.size > 1:
        origin = np.zeros((1, 2))
        inner_d = point_segment_distance(origin, p[:-1], p[1:]) - chord_dev - robot.r_min_m
    else:
        inner_d = rho - robot.r_min_m
    reach_lb = np.minimum(outer, inner_d)
    reach_slack = float(reach_lb.min())
    if reach_slack < -GEOMETRIC_TOLERANCE_M:
        i = int(np.argmin(reach_lb))
        fail(
            "reach",
            f"the tool leaves the reachable annulus by {-reach_slack:.3g} m near t = {t[i]:.4f} s",
        )

    corridor_slack: float | None = None
    if corridor is not None:
        depth = corridor.depth(p) + corridor.epsilon_m
        depth_lb = 0.5 * (depth[:-1] + depth[1:] - arc) if t.size > 1 else depth
        corridor_slack = float(depth_lb.min())
        if corridor_slack < -GEOMETRIC_TOLERANCE_M:
            i = int(np.argmin(depth_lb))
            fail(
                "corridor",
                f"the tool leaves the corridor by {-corridor_slack:.3g} m near t = {t[i]:.4f} s",
            )

    endpoint = max(
        float(np.linalg.norm(p[0] - np.asarray(scenario.start))),
        float(np.linalg.norm(p[-1] - np.asarray(scenario.goal))),
    )
    if endpoint > ENDPOINT_TOLERANCE_M:
        fail("endpoint", f"start or goal missed by {endpoint:.3g} m")
    rest = float(max(np.abs(qd[[0, -1]]).max(), np.abs(qdd[[0, -1]]).max()))
    if rest > REST_TOLERANCE:
        fail("rest", f"not at rest at an end: |qd| or |qdd| = {rest:.3g}")

    return Certificate(
        ok=not failures,
        failures=tuple(failures),
        failed_checks=tuple(checks),
        dt_s=float(dt_s),
        duration_s=float(motion.duration_s),
        num_samples=int(t.size),
        joint_position_rad=joint_slack,
        velocity=slacks["velocity"],
        acceleration=slacks["acceleration"],
        jerk=slacks["jerk"],
        torque=slacks["torque"],
        clearance_m=clearance,
        map_m=map_slack,
        reach_m=reach_slack,
        corridor_m=corridor_slack,
        endpoint_m=endpoint,
        rest=rest,
        max_tool_speed_m_s=float(speed.max()),
        between_samples=between,
    )
