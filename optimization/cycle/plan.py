"""A whole pick-and-place cycle: its legs in order, the cycle time, the thermal check.

:func:`plan_cycle` plans and times every leg of a version-2 scenario's ``cycle``
(:func:`optimization.cycle.legs.plan_leg`), in order: each leg starts on the elbow branch on which
the previous one arrived (the arm is there), and may arrive on the other branch (through the
straight arm) when that motion is certified faster; the last leg of a closed cycle arrives on the
branch the first one left from, so the cycle can repeat. The changes of branch are kept only when
the whole cycle is faster with them than with every leg on the branch it starts on (a later leg
may have to change back), and that cycle is planned too when a change leaves a later leg with no
motion. When that cycle has a leg with no motion too (the first leg's natural branch can lock a
later leg out: it cannot leave that branch, and the cycle is possible only on the other), the
legs' branches are chosen for the whole cycle: every leg is planned and timed between each pair
of branches at its two stations, and the fastest feasible chain wins; when none exists, the error
names the furthest leg no chain passes and why. ``cycle_time_s`` is the sum of the leg durations
and the dwell at every station where a leg ends.

**Thermal check.** Every leg respects the peak torques; continuous cycling also needs the RMS of
each joint's effort over the repeated cycle (dwells included, joint 3 holding its load against
gravity there) within the motors' rated continuous efforts (:meth:`scara.Scara.rated_continuous`;
:mod:`optimization.cycle.thermal`). It is always reported; with ``thermal="enforce"`` a cycle that
breaks it is slowed by the cheaper of a uniform time scaling of every leg and one extra dwell,
just enough (slowing keeps every certified bound and the geometry: the legs are re-certified).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from optimization.arm.checks import arm_certificate
from optimization.core.limits import efforts
from optimization.core.motion import ScaledMotion, sample_times
from optimization.cycle.legs import LegMotion, plan_leg
from optimization.cycle.thermal import (
    ThermalFix,
    ThermalLeg,
    ThermalReport,
    enforce_thermal,
    thermal_check,
)
from optimization.errors import CertificationError
from scara import Scara
from tpp.core.plan import Method
from tpp.errors import NoPathError
from tpp.problem.cycle import CycleScenario
from tpp.problem.scenario3d import Scenario3D

__all__ = ["CycleResult", "Thermal", "plan_cycle", "thermal_legs"]


class Thermal(enum.StrEnum):
    REPORT = "report"  # report the RMS efforts against the rated ones
    ENFORCE = "enforce"  # and slow the cycle down until they hold


@dataclass(frozen=True)
class CycleResult:
    """The certified legs of a cycle, in order, and what the thermal check found."""

    scenario: CycleScenario
    legs: tuple[LegMotion, ...]
    thermal: ThermalReport
    fix: ThermalFix | None
    compute_time_s: float

    @property
    def extra_dwell_s(self) -> float:
        return self.fix.extra_dwell_s if self.fix is not None else 0.0

    @property
    def cycle_time_s(self) -> float:
        moving = sum(leg.duration_s for leg in self.legs)
        return moving + self.scenario.cycle.dwell_s() + self.extra_dwell_s

    def leg_dwells(self) -> list[float]:
        """The rest after each leg [s]: its end station's ``dwell_s``, and the thermal fix's
        extra rest (:attr:`extra_dwell_s`) after the first leg whose rest holds the least
        weight (the payload of the leg that follows: it holds what it picked)."""
        dwell = [lm.leg.end.dwell_s for lm in self.legs]
        if self.extra_dwell_s > 0:
            held = [_held_after(self.legs, k) for k in range(len(self.legs))]
            dwell[held.index(min(held))] += self.extra_dwell_s
        return dwell


def _held_after(legs: tuple[LegMotion, ...], k: int) -> float:
    """The payload held while resting after leg ``k`` [kg] (:func:`thermal_legs`)."""
    if k + 1 == len(legs) and legs[k].leg.end.id != legs[0].leg.start.id:
        return legs[k].leg.payload_kg  # an open cycle's end: it keeps what it carried
    return legs[(k + 1) % len(legs)].leg.payload_kg


def thermal_legs(
    legs: tuple[LegMotion, ...], robot: Scara, *, dt_s: float = 1e-3
) -> list[ThermalLeg]:
    """The legs' efforts sampled every ``dt_s``, with what joint 3 carries while moving and
    while resting after each (the payload of the leg that follows: it holds what it picked)."""
    out = []
    for k, lm in enumerate(legs):
        motion = lm.optimized.certified_motion
        t = sample_times(motion.duration_s, dt_s)
        q, qd, qdd, _ = motion.evaluate(t)
        tau = efforts(robot, lm.optimized.limits, q, qd, qdd)
        after = _held_after(legs, k)
        out.append(
            ThermalLeg(
                t=t,
                effort=tau,
                carried_kg=robot.m3_kg + lm.leg.payload_kg,
                dwell_s=lm.leg.end.dwell_s,
                dwell_carried_kg=robot.m3_kg + after,
            )
        )
    return out


def _slowed(lm: LegMotion, scenario: Scenario3D, robot: Scara, factor: float) -> LegMotion:
    """``lm`` run ``factor`` times slower, re-certified."""
    motion = ScaledMotion(lm.optimized.certified_motion, factor)
    q = lm.plan.q
    cert = arm_certificate(
        motion,
        scenario,
        robot=robot,
        limits=lm.optimized.limits,
        start=q[0],
        goal=q[-1],
        keep_m=lm.keep_m,
    )
    if not cert.ok:
        raise CertificationError(f"{lm.leg.label} slowed down: " + "; ".join(cert.failures))
    optimized = dataclasses.replace(lm.optimized, motion=motion, certificate=cert)
    return dataclasses.replace(lm, optimized=optimized)


#: A leg's planning and timing with the cycle's options bound (:func:`_leg_planner`): the leg and
#: its start, goal and change_elbow left to give.
LegPlanner = Callable[..., LegMotion | None]


def _leg_planner(
    scenario: CycleScenario,
    robot: Scara,
    method: Method | str,
    alpha: float | None,
    seed: int,
    certify_dt_s: float,
    **leg_options: Any,
) -> LegPlanner:
    """:func:`plan_leg` on ``scenario`` with the cycle's planner, timing and leg options."""
    return functools.partial(
        plan_leg,
        scenario,
        robot=robot,
        method=method,
        alpha=alpha,
        seed=seed,
        certify_dt_s=certify_dt_s,
        **leg_options,
    )


def _legs(scenario: CycleScenario, timed_leg: LegPlanner, change_elbow: bool) -> list[LegMotion]:
    """Every leg planned and timed in order (module docstring)."""
    legs = scenario.cycle.legs()
    elbow = scenario.start_elbow
    first: int | None = None
    done: list[LegMotion] = []
    for k, leg in enumerate(legs):
        closing = scenario.cycle.closed and k == len(legs) - 1
        lm = timed_leg(
            leg,
            start_elbow=elbow,
            goal_elbow=first if closing else None,
            change_elbow=change_elbow,
        )
        if lm is None:
            raise NoPathError(leg.label)
        if first is None:
            first = lm.plan.elbows[0]
        elbow = lm.end_elbow
        done.append(lm)
    return done


def _chain(scenario: CycleScenario, timed_leg: LegPlanner) -> list[LegMotion]:
    """The fastest chain of elbow branches at the stations, every leg planned and timed between
    the two branches it joins (module docstring): for when the legs chosen one at a time lock
    themselves out (a first leg's natural branch that a later leg cannot leave).

    Raises
    ------
    NoPathError
        Naming the furthest leg that no chain passes, and why on each pair of branches.
    """
    legs = scenario.cycle.legs()
    motions: dict[tuple[int, int, int], LegMotion | str] = {}
    stuck: dict[int, dict[str, None]] = {}

    def motion(k: int, start: int, end: int) -> LegMotion | str:
        if (k, start, end) not in motions:
            found: LegMotion | str | None
            try:
                found = timed_leg(legs[k], start_elbow=start, goal_elbow=end, change_elbow=False)
            except CertificationError as exc:
                found = f"no certified motion ({exc})"
            motions[k, start, end] = "no path" if found is None else found
        return motions[k, start, end]

    best: tuple[float, list[LegMotion]] | None = None
    for first in (scenario.start_elbow,) if scenario.start_elbow is not None else (1, -1):
        # The fastest chain so far that arrives at the next station on each branch.
        arrived: dict[int, tuple[float, list[LegMotion]]] = {first: (0.0, [])}
        for k in range(len(legs)):
            closing = scenario.cycle.closed and k == len(legs) - 1
            reached: dict[int, tuple[float, list[LegMotion]]] = {}
            for start, (total, chain) in sorted(arrived.items(), reverse=True):
                for end in (first,) if closing else (1, -1):
                    got = motion(k, start, end)
                    if isinstance(got, str):
                        stuck.setdefault(k, {})[f"elbow {start:+d} to {end:+d}: {got}"] = None
                        continue
                    time_s = total + got.duration_s
                    if end not in reached or time_s < reached[end][0] - 1e-12:
                        reached[end] = (time_s, [*chain, got])
            arrived = reached
            if not arrived:
                break
        for total, chain in arrived.values():
            if best is None or total < best[0] - 1e-12:
                best = (total, chain)
    if best is None:
        k = max(stuck)
        raise NoPathError(f"{legs[k].label} on any elbow branch ({'; '.join(stuck[k])})")
    return best[1]


def _changed(lm: LegMotion) -> bool:
    return lm.plan.elbows[0] != lm.plan.elbows[1]


def plan_cycle(
    scenario: CycleScenario,
    *,
    robot: Scara | None = None,
    method: Method | str = Method.TPP,
    alpha: float | None = None,
    seed: int = 0,
    thermal: Thermal | str = Thermal.REPORT,
    certify_dt_s: float = 1e-3,
    **leg_options: Any,
) -> CycleResult:
    """Plan, time and check the cycle of ``scenario`` (module docstring).

    Raises
    ------
    NoPathError
        Naming the leg that has no collision-free path (``from pick to place``).
    CertificationError
        When a leg has paths but no certified motion.
    ValueError
        When ``thermal="enforce"`` and no slowing down can make the RMS efforts hold.
    """
    if not isinstance(scenario, CycleScenario):
        raise ValueError("plan_cycle needs a scenario with a cycle")
    t0 = time.perf_counter()
    robot = robot or Scara()
    thermal = Thermal(thermal)
    timed_leg = _leg_planner(scenario, robot, method, alpha, seed, certify_dt_s, **leg_options)
    try:
        done = _legs(scenario, timed_leg, True)
    except (NoPathError, CertificationError):
        # A leg that changed branch can leave a later one with no motion (the closing leg
        # must return to the first branch): plan every leg on the branch it starts on; when
        # that fails too, search the chains of branches at the stations.
        try:
            done = _legs(scenario, timed_leg, False)
        except (NoPathError, CertificationError):
            done = _chain(scenario, timed_leg)
    else:
        if any(_changed(lm) for lm in done[1:]) or (
            done and scenario.start_elbow is not None and _changed(done[0])
        ):
            # Each leg chose its branch for itself; the cycle keeps the changes only when the
            # whole cycle is faster (a later leg may have to change back).
            kept = _legs(scenario, timed_leg, False)
            if sum(lm.duration_s for lm in done) >= sum(lm.duration_s for lm in kept):
                done = kept
    timed = tuple(done)
    rated = robot.rated_continuous()
    report = thermal_check(thermal_legs(timed, robot), rated)
    fix = None
    if thermal is Thermal.ENFORCE and not report.ok:
        fix = enforce_thermal(thermal_legs(timed, robot), rated)
        if fix.kind == "scale":
            timed = tuple(_slowed(lm, scenario, robot, fix.scale) for lm in timed)
        report = fix.report
    return CycleResult(scenario, timed, report, fix, time.perf_counter() - t0)
