"""Replanning a pick-and-place cycle under way: the current leg from the arm's state, then every
later leg the change touches.

The cycle's clock runs through the legs and the rests after them. At ``at`` the arm is either
moving on a leg (the current leg) or resting at a station. The current leg is answered like any
motion (:func:`optimization.replan.search.answer_motion`) in the leg's cell (the new obstacles,
the leg's payload, its vertical approach, and what is left of its vertical depart at ``at``),
the motion from rest planned as a leg (:func:`optimization.cycle.legs.plan_leg`) from the point
the arm rests at to the leg's end station, arriving on the old leg's elbow so that the next leg
still starts where it did. Every later leg whose motion is no longer certified in the new cell
is planned again from its station (the same elbows). The arm resting at a station has no current
leg: only the later legs are checked.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.cycle.legs import LegMotion, plan_leg
from optimization.errors import CertificationError
from optimization.export.source import Source
from optimization.replan.cell import Cell
from optimization.replan.search import Outcome, PlanFrom, Replanned, answer_motion
from scara import Scara
from scara.kinematics import tip_points
from tpp.errors import ScenarioError
from tpp.load import parse_scenario
from tpp.problem.cycle import CycleScenario, Leg, Station

__all__ = ["CycleAnswer", "LegAnswer", "cycle_replanned", "replan_cycle"]


@dataclass(frozen=True)
class LegAnswer:
    """A leg of the executed cycle that differs from the old one: its index, its motion (on
    the leg's clock), its certificate in the new cell, and the leg plan it follows (None: a
    stop short of the station)."""

    index: int
    motion: Motion
    certificate: Certificate
    plan: LegMotion | None


@dataclass(frozen=True)
class CycleAnswer:
    """What :func:`replan_cycle` found: the current leg (None when the arm rests at a station)
    with its answer, and the legs replaced."""

    leg: int | None
    core: Any  # the current leg's answer (search.Core), or None
    legs: tuple[LegAnswer, ...]
    later_failed: str | None  # why a later leg could not be planned again


def _check(source: Source, doc: Mapping[str, Any] | None, scenario: CycleScenario) -> None:
    if doc is None or "scenario" not in doc:
        raise ScenarioError("scenario: a cycle's result must be given as the document")
    old = parse_scenario(doc["scenario"], robot=source.robot)
    assert isinstance(old, CycleScenario)
    if old.cycle != scenario.cycle:
        raise ScenarioError(
            "cycle: the stations, their order, payloads, rests or vertical ends are not the "
            "result's (replanning keeps the robot and the stations)"
        )


def _timeline(source: Source) -> list[float]:
    """Where each leg starts on the cycle's clock, and where the cycle ends [s]."""
    out = [0.0]
    for piece in source.pieces:
        out.append(out[-1] + piece.duration_s + piece.dwell_after_s)
    return out


def replan_cycle(
    source: Source,
    doc: Mapping[str, Any] | None,
    scenario: CycleScenario,
    at_s: float,
    commit_s: float,
    robot: Scara,
) -> tuple[CycleAnswer, float, float]:
    """The cycle's answer (module docstring), the junction on the cycle's clock and the time
    on the current leg's clock where the change is known.

    Raises
    ------
    ScenarioError
        Another cycle, or ``at_s`` outside it.
    """
    _check(source, doc, scenario)
    starts = _timeline(source)
    if not (math.isfinite(at_s) and 0.0 <= at_s <= starts[-1]):
        raise ScenarioError(f"at: {at_s!r} s is outside the cycle (0 to {starts[-1]:.6g} s)")
    legs = scenario.cycle.legs()
    index = max(k for k in range(len(legs)) if starts[k] <= at_s)
    local = at_s - starts[index]
    piece = source.pieces[index]
    later = index + 1
    answers: list[LegAnswer] = []
    core = None
    junction = local
    if local < piece.duration_s:
        leg = legs[index]
        old = piece.reference
        junction = min(local + commit_s, piece.duration_s)
        start_z = leg.start.point[2] + leg.depart_m
        tip = tip_points(robot, old.evaluate(np.array([local]))[0])[0]
        cell = Cell(
            scenario.leg_scenario(leg, None, None),
            robot,
            piece.limits,
            keep_m=(max(0.0, start_z - tip[2]) if _above(tip, leg.start) else 0.0, leg.approach_m),
            station_m=leg.end.point,
        )
        end_elbow = 1 if old.q[-1][1] >= 0 else -1
        core = answer_motion(
            cell, old, local, junction, _leg_planner(scenario, leg, robot, end_elbow)
        )
        if core.motion is not None and core.outcome is not Outcome.UNCHANGED:
            assert core.certificate is not None
            answers.append(LegAnswer(index, core.motion, core.certificate, core.payload))
        if core.motion is None or not core.reached_goal:
            return CycleAnswer(index, core, tuple(answers), None), starts[index] + junction, local
    failed = None
    # The branch the next leg must start on: where the leg before ends.
    elbow = _end_elbow(core.motion if core is not None else piece.reference)
    for j in range(later, len(legs)):
        answer = _later_leg(scenario, legs[j], source.pieces[j], robot, elbow)
        if isinstance(answer, str):
            failed = f"leg {legs[j].label}: {answer}"
            break
        if answer is not None:
            answers.append(dataclasses.replace(answer, index=j))
        elbow = _end_elbow(answer.motion if answer is not None else source.pieces[j].reference)
    current = index if local < piece.duration_s else None
    return CycleAnswer(current, core, tuple(answers), failed), starts[index] + junction, local


def cycle_replanned(
    found: CycleAnswer,
    source: Source,
    scenario: CycleScenario,
    at_s: float,
    junction: float,
    t0: float,
) -> Replanned:
    """The :class:`Replanned` of a cycle's answer (:mod:`optimization.replan.cycle`)."""
    core = found.core
    replaced = bool(found.legs)
    if core is None:  # resting at a station: only later legs
        outcome = Outcome.CONTINUED if replaced else Outcome.UNCHANGED
        if found.later_failed is not None:
            outcome = Outcome.STOPPED  # it stays at rest: the next legs cannot be planned
        reason = "resting at a station; " + (
            "later legs planned again" if replaced else "the later legs are certified"
        )
        motion, cert, reached = None, None, found.later_failed is None
        collision = stop_s = None
    else:
        outcome = core.outcome
        if outcome is Outcome.UNCHANGED and replaced:
            outcome = Outcome.CONTINUED
        reason, motion, cert = core.reason, core.motion, core.certificate
        reached = core.reached_goal and found.later_failed is None
        collision, stop_s = core.collision, core.stop_s
    if found.later_failed is not None:
        reason += f"; {found.later_failed}"
    return Replanned(
        outcome,
        at_s,
        junction,
        motion,
        cert,
        scenario,
        None,
        reached,
        reason,
        time.perf_counter() - t0,
        collision,
        stop_s,
        source,
        found.leg,
        found.legs,
    )


def _above(tip: np.ndarray, station: Station) -> bool:
    """Whether the tool tip is over ``station`` in plan view (still in its depart)."""
    return bool(np.hypot(tip[0] - station.point[0], tip[1] - station.point[1]) < 1e-6)


def _leg_planner(scenario: CycleScenario, leg: Leg, robot: Scara, end_elbow: int) -> PlanFrom:
    """Plan the rest of ``leg`` from rest at a configuration: a leg from a station where the arm
    rests (what is left of the depart when it rests over the start station) to the leg's end
    station, arriving on ``end_elbow``."""

    def plan_from(q: np.ndarray) -> tuple[Motion, LegMotion] | str:
        tip = tip_points(robot, q[None])[0]
        here = Station("replan", (float(tip[0]), float(tip[1]), float(tip[2])))
        rise = leg.start.point[2] + leg.depart_m - tip[2] if _above(tip, leg.start) else 0.0
        lift = max(0.0, leg.floor_m - max(tip[2], leg.end.point[2]))
        pseudo = dataclasses.replace(
            leg, start=here, depart_m=max(0.0, float(rise)), lift_m=float(lift)
        )
        why = "no path from there"
        for goal_elbow in (end_elbow, -end_elbow):  # the old end's branch first
            try:
                lm = plan_leg(
                    scenario,
                    pseudo,
                    start_elbow=1 if q[1] >= 0 else -1,
                    goal_elbow=goal_elbow,
                    robot=robot,
                    change_elbow=False,
                )
            except CertificationError as exc:
                why = f"no certified motion from there ({exc})"
                continue
            except ScenarioError as exc:
                why = f"cannot plan from there ({exc})"
                continue
            if lm is not None:
                return lm.optimized.certified_motion, lm
        return why

    return plan_from


def _end_elbow(motion: Any) -> int:
    q = motion.evaluate(np.array([motion.duration_s]))[0][0]
    return 1 if q[1] >= 0 else -1


def _later_leg(
    scenario: CycleScenario, leg: Leg, piece: Any, robot: Scara, start_elbow: int | None
) -> LegAnswer | str | None:
    """None when the later leg's motion still starts on ``start_elbow`` (the branch the leg
    before ends on) and is certified in the new cell; else the leg planned again from its
    station (from that branch, to its old end's first), or why it cannot be."""
    old = piece.reference
    cell = Cell(
        scenario.leg_scenario(leg, None, None),
        robot,
        JointLimits.arm(robot, leg.payload_kg),
        keep_m=(leg.depart_m, leg.approach_m),
        station_m=leg.end.point,
    )
    elbows = [1 if old.q[k][1] >= 0 else -1 for k in (0, -1)]
    same_start = start_elbow is None or start_elbow == elbows[0]
    if same_start and cell.certify(old, rest=(True, True)).ok:
        return None
    first = elbows[0] if start_elbow is None else start_elbow
    lm, why = None, "no path"
    for goal_elbow in (elbows[1], -elbows[1]):  # the old end's branch first
        try:
            lm = plan_leg(
                scenario,
                leg,
                start_elbow=first,
                goal_elbow=goal_elbow,
                robot=robot,
                change_elbow=False,
            )
        except CertificationError as exc:
            why = f"no certified motion ({exc})"
        if lm is not None:
            break
    if lm is None:
        return why
    certificate = lm.optimized.certificate
    assert certificate is not None
    return LegAnswer(-1, lm.optimized.certified_motion, certificate, lm)
