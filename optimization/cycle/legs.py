"""One leg of a pick-and-place cycle: the traverse height and the blend chosen by trajectory time,
the vertical ends kept exactly.

A leg (:class:`tpp.problem.cycle.Leg`) runs from rest at one station to rest at the next. It leaves
straight up for ``depart_m``, arrives straight down over the last ``approach_m``, and rises at
least ``lift_m`` above the higher station. For each traverse height it allows
(:func:`leg_heights`: the lowest, each obstacle top plus the margin above that, the top of the
stroke), the planner of the whole arm finds the path between the stations' plan-view positions
with the quill at that height (:func:`tpp.cspace.planner.plan_arm_path` on that layer alone);
heights a little above each layer (:data:`EXTRA_HEIGHTS_M`, below the next layer) share its path,
since a longer rise reaches the depart height sooner. Each is estimated as an arch (the traverse
rest to rest per segment, the exact rise and descent), and for the best the whole-arm pipeline times
the traverse (:func:`optimization.arm.pipeline.optimize_arm`: KTO, toppra,
certified); the arch motion (:mod:`optimization.cycle.arch`) then overlaps joint 3's rise and
descent with it, as far as the depart and approach rules allow (``blend`` 1), or half as far,
or not at all (sequential), the first that passes the certificate with the vertical ends
checked. The two heights of smallest estimate are timed so, and the faster certified
motion wins (a higher one only when faster by more than :data:`HIGHER_GAIN`): obstacles
between the stations decide over or around by trajectory time.

When no arch motion passes (the overlap dips into an obstacle and even the sequential one
fails), the leg's whole joint polyline (stations included) goes through the pipeline with the
vertical ends kept (``keep_m``: blended corners, KTO with joints 1-2 pinned over them).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.arm.checks import arm_certificate
from optimization.arm.pipeline import optimize_arm
from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits
from optimization.core.outcome import Outcome, Route
from optimization.cycle.arch import ArchMotion, arch_motion, arch_timing
from optimization.cycle.scurve import vertical_move
from optimization.errors import CertificationError
from scara import Scara
from scara.kinematics import tip_points
from tpp.core.plan import Candidate, Method, PlanStatus
from tpp.cspace.checker import prisms_of
from tpp.cspace.classes import ArmClassPath
from tpp.cspace.estimate import estimated_time_s
from tpp.cspace.planner import DEFAULT_ALPHA_3D, ArmPlan, layers_of, plan_arm_path
from tpp.problem.cycle import CycleScenario, Leg
from tpp.problem.scenario3d import Scenario3D
from tpp.tolerances import SAME_POINT_TOL_M

__all__ = ["BLENDS", "LegMotion", "leg_heights", "plan_leg"]

Array = NDArray[np.float64]
#: Shares of the rise and descent overlapped with the traverse, tried in order.
BLENDS = (1.0, 0.5, 0.0)
#: Traverse heights timed in full per leg (the best by the planner's estimate).
HEIGHTS_TIMED = 2
#: A higher traverse wins only when it is faster by more than this share (the arm need not
#: rise further for a gain within the optimiser's noise).
HIGHER_GAIN = 0.005
#: Motions of another class or elbow branch timed per leg, at most (one: the other branch alone).
OTHERS_TIMED = 2
#: They are timed when estimated within this factor of the leg's own best: the estimate ignores
#: torque, and changing branch moves joint 2 rather than the heavier joint 1
#: (:data:`optimization.arm.objective.MAX_ESTIMATE_RATIO`).
MAX_ESTIMATE_RATIO = 1.5
#: Heights tried above each layer (below the next one) [m].
EXTRA_HEIGHTS_M = (0.01, 0.02, 0.04, 0.08)


@dataclass(frozen=True)
class LegMotion:
    """A leg's certified motion: ``plan.q`` is the whole leg's joint polyline, stations
    included; ``optimized`` its trajectory (certified with the kept vertical ends); ``blend``
    the arch's overlap (None: the fallback through the pipeline)."""

    leg: Leg
    plan: ArmPlan
    optimized: Outcome
    candidates: tuple[Candidate, ...]
    blend: float | None

    @property
    def duration_s(self) -> float:
        return self.optimized.duration_s

    @property
    def keep_m(self) -> tuple[float, float]:
        return (self.leg.depart_m, self.leg.approach_m)

    @property
    def end_elbow(self) -> int:
        return self.plan.elbows[1]


def leg_heights(scenario: Scenario3D, leg: Leg, robot: Scara) -> list[float]:
    """The traverse heights of the tool tip to try for ``leg``, lowest first (module
    docstring) [m]; ``scenario`` is the leg's (:meth:`Scenario3D.leg_scenario`)."""
    top = float(robot.z_tip(0.0))
    floor = min(leg.floor_m, top)
    heights = [z for z in layers_of(scenario, robot) if z >= floor - SAME_POINT_TOL_M] + [floor]
    out: list[float] = []
    for z in sorted(heights):
        if not out or z - out[-1] > SAME_POINT_TOL_M:
            out.append(z)
    return out


def _leg_polyline(robot: Scara, leg: Leg, q: Array) -> Array:
    """Joint waypoints of the traverse (at its height) with the stations' configurations at
    both ends; repeated ones dropped."""
    d3_a = float(robot.d3_of_z_tip(leg.start.point[2]))
    d3_b = float(robot.d3_of_z_tip(leg.end.point[2]))
    full = np.vstack([np.append(q[0, :2], d3_a), q, np.append(q[-1, :2], d3_b)])
    moved = np.ones(full.shape[0], dtype=bool)
    moved[1:] = np.any(np.abs(np.diff(full, axis=0)) > 1e-12, axis=1)
    return full[moved]


class _Leg:
    """What timing one leg needs: its problem, limits and certificate."""

    def __init__(self, scenario: Scenario3D, leg: Leg, robot: Scara, certify_dt_s: float):
        self.problem = scenario
        self.leg = leg
        self.robot = robot
        self.limits = JointLimits.arm(robot, leg.payload_kg)
        self.keep = (leg.depart_m, leg.approach_m)
        self.prisms = prisms_of(scenario)
        self.dt = certify_dt_s

    def certify(self, motion: ArchMotion, q: Array) -> Certificate:
        return arm_certificate(
            motion,
            self.problem,
            robot=self.robot,
            limits=self.limits,
            start=q[0],
            goal=q[-1],
            dt_s=self.dt,
            keep_m=self.keep,
            prisms=self.prisms,
        )

    def estimate(self, q: Array, traverse: Array) -> float:
        """The arch's time from station ``q[0]`` to ``q[-1]`` along the ``traverse`` waypoints,
        with the planner's estimate of the traverse (rest to rest per segment) and the exact
        rise and descent [s]."""
        rise = vertical_move(self.robot, self.limits, q[0], traverse[0])
        descent = vertical_move(self.robot, self.limits, traverse[-1], q[-1])
        across = estimated_time_s(self.robot, traverse)
        _, start = arch_timing(
            across, rise, descent, depart_m=self.leg.depart_m, approach_m=self.leg.approach_m
        )
        return start + descent.duration_s

    def arch(self, traverse: Outcome, q: Array) -> tuple[Outcome, float] | None:
        """The certified arch motion of largest blend over ``traverse``, or None."""
        top_a = traverse.certified_motion.evaluate([0.0])[0][0]
        top_b = traverse.certified_motion.evaluate([traverse.duration_s])[0][0]
        rise = vertical_move(self.robot, self.limits, q[0], top_a)
        descent = vertical_move(self.robot, self.limits, top_b, q[-1])
        for blend in BLENDS:
            motion = arch_motion(
                traverse.certified_motion,
                rise,
                descent,
                depart_m=self.leg.depart_m,
                approach_m=self.leg.approach_m,
                blend=blend,
            )
            cert = self.certify(motion, q)
            if cert.ok:
                arch = dataclasses.replace(
                    traverse,
                    route=Route.ARCH,
                    motion=motion,
                    certificate=cert,
                    notes=(*traverse.notes, f"traverse: {traverse.route_name}"),
                )
                return arch, blend
        return None


@dataclass(frozen=True)
class _Option:
    """One motion a leg weighs: a traverse at one height, in one class, on one elbow pair."""

    estimate: float
    z: float
    layer: Scenario3D  # the leg's problem with its ends at the traverse height
    plan: ArmPlan
    q: Array  # the whole leg's joint polyline
    default: bool  # the leg's own branch and default class (weighed as always)


def _options(
    problem: Scenario3D,
    leg: Leg,
    robot: Scara,
    timer: _Leg,
    structural: list[float],
    *,
    planner: dict[str, Any],
    default: bool,
    alternatives: int,
    extra_heights: bool,
) -> tuple[list[_Option], dict[float, Candidate]]:
    """The motions of ``problem`` to weigh, height by height, and the heights' candidates."""
    (xa, ya, _), (xb, yb, _) = leg.start.point, leg.end.point
    options: list[_Option] = []
    candidates: dict[float, Candidate] = {}
    top = float(robot.z_tip(0.0))
    for k, z in enumerate(structural):
        layer = dataclasses.replace(problem, start=(xa, ya, z), goal=(xb, yb, z))
        plan = plan_arm_path(layer, robot=robot, layers=[z], alternatives=alternatives, **planner)
        if plan.status is not PlanStatus.OK:
            candidates[z] = Candidate(math.inf, tip_z_m=z)
            continue
        # A longer rise reaches the depart height sooner (its S-curve keeps full jerk longer):
        # heights between this layer and the next share its path (raising only frees the arm).
        above = structural[k + 1] if k + 1 < len(structural) else top + SAME_POINT_TOL_M
        extra = [z + e for e in EXTRA_HEIGHTS_M] if extra_heights else []
        variants = [plan] + [
            plan.with_class(c) for c in plan.alternatives[1:] if isinstance(c, ArmClassPath)
        ]
        for v, variant in enumerate(variants):
            for zz in [z, *[h for h in extra if h < above - SAME_POINT_TOL_M and h <= top]]:
                if v > 0 and zz != z:  # other classes at their layer's height only
                    continue
                d3 = float(robot.d3_of_z_tip(zz))
                at = dataclasses.replace(problem, start=(xa, ya, zz), goal=(xb, yb, zz))
                moved = dataclasses.replace(variant, q=variant.q.copy(), tip_z_m=zz)
                moved.q[:, 2] = d3
                q = _leg_polyline(robot, leg, moved.q)
                estimate = timer.estimate(q, moved.q)
                if v == 0:
                    candidates[zz] = Candidate(estimate, elbows=moved.elbows, tip_z_m=zz)
                options.append(_Option(estimate, zz, at, moved, q, default and v == 0))
    return options, candidates


def plan_leg(
    scenario: CycleScenario,
    leg: Leg,
    *,
    start_elbow: int | None,
    goal_elbow: int | None,
    robot: Scara | None = None,
    method: Method | str = Method.TPP,
    alpha: float | None = None,
    seed: int = 0,
    heights: list[float] | None = None,
    certify_dt_s: float = 1e-3,
    change_elbow: bool = True,
    alternatives: int = 1,
) -> LegMotion | None:
    """Plan and time ``leg`` of the cycle ``scenario`` (module docstring); None when no height
    gives a path. ``heights`` replaces :func:`leg_heights`. ``change_elbow``: with the start's
    branch fixed and the goal's free, also weigh arriving on the other branch (the leg changes
    branch through the straight arm); ``alternatives``: also weigh up to that many classes per
    height (:mod:`tpp.cspace.classes`).

    Raises
    ------
    CertificationError
        When paths exist but no motion along them passes its certificate.
    """
    robot = robot or Scara()
    problem = scenario.leg_scenario(leg, start_elbow, goal_elbow)
    timer = _Leg(problem, leg, robot, certify_dt_s)
    structural = heights if heights is not None else leg_heights(problem, leg, robot)
    planner: dict[str, Any] = dict(
        method=method, alpha=DEFAULT_ALPHA_3D if alpha is None else alpha, seed=seed
    )
    planned, candidates = _options(
        problem,
        leg,
        robot,
        timer,
        structural,
        planner=planner,
        default=True,
        alternatives=alternatives,
        extra_heights=heights is None,
    )
    if change_elbow and start_elbow is not None and goal_elbow is None:
        other = scenario.leg_scenario(leg, start_elbow, -start_elbow)
        changed, _ = _options(
            other,
            leg,
            robot,
            timer,
            structural,
            planner=planner,
            default=False,
            alternatives=alternatives,
            extra_heights=heights is None,
        )
        planned += changed
    own = sorted((o for o in planned if o.default), key=lambda o: (o.estimate, o.z))
    if not own:
        return None
    best: tuple[Outcome, float, _Option] | None = None
    failures: list[str] = []
    for option in own[:HEIGHTS_TIMED]:
        timed = _timed(timer, option, robot, certify_dt_s, failures)
        if timed is None:
            continue
        motion, blend = timed
        z = option.z
        candidates[z] = dataclasses.replace(
            candidates[z], certified_s=motion.duration_s, blend=blend
        )
        if (
            best is None
            or motion.duration_s < best[0].duration_s * (1.0 - HIGHER_GAIN)
            or (z < best[2].z and motion.duration_s <= best[0].duration_s * (1.0 + HIGHER_GAIN))
        ):
            best = (motion, blend, option)
    if best is not None:
        # Another branch or class: timed when its estimate can compete, chosen only when its
        # certified motion is faster (so a leg is never slower than on its own branch).
        others = sorted(
            (
                o
                for o in planned
                if not o.default and o.estimate < own[0].estimate * MAX_ESTIMATE_RATIO
            ),
            key=lambda o: (o.estimate, o.z),
        )
        chosen_other = None
        for option in others[: OTHERS_TIMED if alternatives > 1 else 1]:
            timed = _timed(timer, option, robot, certify_dt_s, [])
            if timed is not None and timed[0].duration_s < best[0].duration_s * (1.0 - HIGHER_GAIN):
                best = (timed[0], timed[1], option)
                chosen_other = option
        motion, blend, option = best
        ordered = tuple(candidates[k] for k in sorted(candidates))
        if chosen_other is not None:
            ordered += (
                Candidate(
                    option.estimate,
                    elbows=option.plan.elbows,
                    tip_z_m=option.z,
                    certified_s=motion.duration_s,
                    blend=blend,
                    chosen=True,
                ),
            )
        return LegMotion(leg, _full_plan(robot, option.plan, option.q), motion, ordered, blend)
    # The fallback: the whole polyline through the pipeline with the ends kept.
    for option in own:
        full = _full_plan(robot, option.plan, option.q)
        try:
            fallback = optimize_arm(
                problem, full, robot=robot, certify_dt_s=certify_dt_s, keep_m=timer.keep
            )
        except CertificationError as exc:
            failures.append(f"z = {option.z:.4f} m, whole leg: {exc}")
            continue
        z = option.z
        candidates[z] = dataclasses.replace(candidates[z], certified_s=fallback.duration_s)
        ordered = tuple(candidates[k] for k in sorted(candidates))
        return LegMotion(leg, full, fallback, ordered, None)
    raise CertificationError(f"{leg.label}: " + "; ".join(failures))


def _timed(
    timer: _Leg, option: _Option, robot: Scara, certify_dt_s: float, failures: list[str]
) -> tuple[Outcome, float] | None:
    """The certified arch motion of ``option`` and its blend, or None (the reason in
    ``failures``)."""
    try:
        traverse = optimize_arm(option.layer, option.plan, robot=robot, certify_dt_s=certify_dt_s)
    except CertificationError as exc:
        failures.append(f"z = {option.z:.4f} m: {exc}")
        return None
    found = timer.arch(traverse, option.q)
    if found is None:
        failures.append(f"z = {option.z:.4f} m: no arch motion passes its certificate")
    return found


def _full_plan(robot: Scara, plan: ArmPlan, q: Array) -> ArmPlan:
    """``plan`` with the whole leg's waypoints (stations included)."""
    points = tip_points(robot, q)
    length = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    return dataclasses.replace(plan, q=q, points=points, length=length)
