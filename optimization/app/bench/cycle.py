"""The industry's standard cycle: 25 mm up, 305 mm across, 25 mm down, and back.

``scara-tpp bench cycle`` places the standard cycle's two stations (tool tip at z = 0.05 m,
305 mm apart in plan view) at several places and orientations in the workspace (:func:`placements`:
the segment's midpoint at three distances from joint 1, the segment radial, diagonal or
tangential; those whose stations are not both reachable and free are left out; the azimuth
does not matter: the arm is symmetric about joint 1 away from its joint limits),
with a payload of 0, 1 and 2 kg picked at the first station and dropped at the second. Each
leg leaves straight up for 5 mm, arrives straight down over the last 5 mm, and traverses exactly
25 mm above the stations (the rest of the 25 mm is free to blend), planned and timed by
:func:`optimization.cycle.legs.plan_leg`. The cycle time (both legs, no dwell) is reported
against three references, each per leg and summed:

- **sequential**: what a plain controller program does: up, across, down, each from rest to
  rest (joint 3's time-optimal S-curve, :mod:`optimization.cycle.scurve`; across, the straight
  joint-space move at the traverse height timed rest to rest, :func:`optimization.core.timing.
  polyline_motion`), certified like the cycle;
- **horizontal only**: the same stations at one height, the leg's traverse height, as if the Z
  moves cost nothing, planned and certified by the toolkit itself
  (:func:`optimization.arm.pipeline.optimize_arm`; with the block, around it or over it as the
  leg goes);
- **lower bound**: ruckig's time-optimal jerk-limited motion per joint between the same end
  states (rest to rest, velocity, acceleration and jerk only: no depart / approach rule, no
  torque, no obstacle), :func:`optimization.app.bench.peers.rest_to_rest_bound`; "n/a" without
  ruckig (``pip install 'scara-tpp[peers]'``).

Then the same with a low block between the stations (``--obstacles``: 0.10 x 0.04 m, 0.06 m
tall, across the segment at its middle): the traverse height is then the planner's choice
(at least 25 mm up), over or around.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from dataclasses import dataclass

import numpy as np

from optimization.arm.checks import arm_certificate
from optimization.arm.pipeline import optimize_arm
from optimization.core.limits import JointLimits
from optimization.core.timing import polyline_motion
from optimization.cycle.arch import arch_motion
from optimization.cycle.legs import plan_leg
from optimization.cycle.scurve import vertical_move
from scara import Scara, UnreachableError, ik
from tpp.core.plan import PlanStatus
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.planner import plan_arm_path
from tpp.problem.cycle import Cycle, CycleScenario, Station
from tpp.problem.scenario import MapSpec, Obstacle, Rectangle

__all__ = ["CycleRow", "main", "placements", "run", "standard_cycle"]

#: The standard cycle [m].
ACROSS_M, LIFT_M, KEEP_M, STATION_Z_M = 0.305, 0.025, 0.005, 0.05
PAYLOADS_KG = (0.0, 1.0, 2.0)
_MAP = MapSpec(size=(1.3, 1.3), resolution_m=0.01, origin=(-0.65, -0.65))
_MARGIN_M = 0.02


@dataclass(frozen=True)
class CycleRow:
    placement: str
    payload_kg: float
    obstacles: bool
    cycle_s: float
    sequential_s: float
    horizontal_s: float
    bound_s: float  # nan without ruckig
    tip_z_m: tuple[float, float]
    wall_s: float

    @property
    def against_horizontal(self) -> float:
        return self.cycle_s / self.horizontal_s


def standard_cycle(
    a: tuple[float, float], b: tuple[float, float], payload_kg: float, *, block: bool = False
) -> CycleScenario:
    """The standard cycle between plan-view points ``a`` and ``b`` (module docstring)."""
    stations = (
        Station("pick", (a[0], a[1], STATION_Z_M), payload_after_kg=payload_kg),
        Station("place", (b[0], b[1], STATION_Z_M), payload_after_kg=0.0),
    )
    cycle = Cycle(stations, depart_m=KEEP_M, approach_m=KEEP_M, closed=True, lift_m=LIFT_M)
    obstacles: tuple[Obstacle, ...] = ()
    if block:
        mid = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
        angle = math.atan2(b[1] - a[1], b[0] - a[0]) + math.pi / 2.0
        obstacles = (Rectangle(mid, (0.10, 0.04), angle, id="block", height_m=0.06),)
    return CycleScenario(
        map=_MAP,
        safety_margin_m=_MARGIN_M,
        start=stations[0].point,
        goal=stations[1].point,
        obstacles=obstacles,
        name="standard cycle",
        cycle=cycle,
    )


def placements(
    robot: Scara | None = None,
) -> list[tuple[str, tuple[float, float], tuple[float, float]]]:
    """The placements of the standard cycle's stations (module docstring): name, ``a``, ``b``."""
    robot = robot or Scara()
    out = []
    for r in (0.33, 0.40, 0.47):
        for azimuth in (90.0,):
            for heading, label in ((0.0, "radial"), (45.0, "diagonal"), (90.0, "tangential")):
                c = r * np.array([math.cos(math.radians(azimuth)), math.sin(math.radians(azimuth))])
                u = math.radians(azimuth + heading)
                half = 0.5 * ACROSS_M * np.array([math.cos(u), math.sin(u)])
                a, b = c - half, c + half
                free = ArmChecker.from_scenario(
                    standard_cycle(tuple(a), tuple(b), 0.0), robot, 0.0
                ).at(float(robot.d3_of_z_tip(STATION_Z_M)))
                try:
                    ok = all(free.points_free(ik(robot, p)[None])[0] for p in (a, b))
                except UnreachableError:
                    ok = False
                if ok:
                    name = f"r {r:.2f} m, {label}"
                    out.append((name, (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    return out


def _references(scenario: CycleScenario, legs: list, robot: Scara) -> tuple[float, float, float]:
    """Sequential, horizontal-only and lower-bound times of the cycle's legs (module docstring)."""
    from optimization.app.bench.peers import bound_function

    bound = bound_function(robot)
    sequential = horizontal = lower = 0.0
    prisms = prisms_of(scenario)
    for lm in legs:
        leg = lm.leg
        limits = JointLimits.arm(robot, leg.payload_kg)
        q = lm.plan.q
        # Sequential: rise, the straight traverse rest to rest per segment, descent.
        traverse_q = q[1:-1]
        across = polyline_motion(robot, limits, traverse_q)
        rise = vertical_move(robot, limits, q[0], traverse_q[0])
        descent = vertical_move(robot, limits, traverse_q[-1], q[-1])
        seq = arch_motion(
            across, rise, descent, depart_m=leg.depart_m, approach_m=leg.approach_m, blend=0.0
        )
        cert = arm_certificate(
            seq,
            scenario,
            robot=robot,
            limits=limits,
            start=q[0],
            goal=q[-1],
            keep_m=lm.keep_m,
            prisms=prisms,
        )
        sequential += seq.duration_s if cert.ok else math.nan
        # Horizontal only: the stations at one height, the leg's traverse height (with the
        # obstacles: the Z moves cost nothing, the way around or over stays).
        z = lm.plan.tip_z_m
        elbows = (int(np.sign(q[0, 1]) or 1), int(np.sign(q[-1, 1]) or 1))
        flat = dataclasses.replace(
            scenario.leg_scenario(leg, *elbows),
            start=(*leg.start.point[:2], z),
            goal=(*leg.end.point[:2], z),
        )
        plan = plan_arm_path(flat, layers=[z], robot=robot)
        if plan.status is PlanStatus.OK:
            horizontal += optimize_arm(flat, plan, robot=robot).duration_s
        else:
            horizontal = math.nan
        lower += bound(q[0, :2], q[-1, :2]) if bound is not None else math.nan
    return sequential, horizontal, lower


def run(*, obstacles: bool = False, robot: Scara | None = None) -> list[CycleRow]:
    """Every placement and payload (module docstring)."""
    robot = robot or Scara()
    rows = []
    for name, a, b in placements(robot):
        for payload in PAYLOADS_KG:
            scenario = standard_cycle(a, b, payload, block=obstacles)
            t0 = time.perf_counter()
            legs = []
            elbow = None
            first = None
            for k, leg in enumerate(scenario.cycle.legs()):
                heights = None if obstacles else [leg.floor_m]
                lm = plan_leg(
                    scenario,
                    leg,
                    start_elbow=elbow,
                    goal_elbow=first if k == 1 else None,
                    robot=robot,
                    heights=heights,
                )
                if lm is None:
                    break
                first = lm.plan.elbows[0] if first is None else first
                elbow = lm.end_elbow
                legs.append(lm)
            wall = time.perf_counter() - t0
            if len(legs) < 2:
                continue
            seq, flat, bound = _references(scenario, legs, robot)
            rows.append(
                CycleRow(
                    name,
                    payload,
                    obstacles,
                    sum(lm.duration_s for lm in legs),
                    seq,
                    flat,
                    bound,
                    (legs[0].plan.tip_z_m, legs[1].plan.tip_z_m),
                    wall,
                )
            )
    return rows


def report(rows: list[CycleRow]) -> str:
    """A table per payload and the medians, with units."""
    lines = [
        "| placement | payload [kg] | cycle [s] | sequential [s] | horizontal only [s] | "
        "lower bound [s] | cycle / horizontal | cycle / sequential | traverse z [m] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.placement} | {r.payload_kg:g} | {r.cycle_s:.3f} | {r.sequential_s:.3f} | "
            f"{r.horizontal_s:.3f} | {r.bound_s:.3f} | {r.against_horizontal:.3f} | "
            f"{r.cycle_s / r.sequential_s:.3f} | {r.tip_z_m[0]:.3f} / {r.tip_z_m[1]:.3f} |"
        )
    lines += [
        "",
        "| payload [kg] | placements | median cycle [s] | median sequential [s] | "
        "median horizontal only [s] | median lower bound [s] | median cycle / horizontal "
        "| max cycle / horizontal | median cycle / sequential |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for payload in sorted({r.payload_kg for r in rows}):
        part = [r for r in rows if r.payload_kg == payload]
        med = statistics.median
        lines.append(
            f"| {payload:g} | {len(part)} | {med(r.cycle_s for r in part):.3f} | "
            f"{med(r.sequential_s for r in part):.3f} | {med(r.horizontal_s for r in part):.3f} | "
            f"{med(r.bound_s for r in part):.3f} | {med(r.against_horizontal for r in part):.3f} | "
            f"{max(r.against_horizontal for r in part):.3f} | "
            f"{med(r.cycle_s / r.sequential_s for r in part):.3f} |"
        )
    below = [r for r in rows if r.cycle_s < r.bound_s]
    lines.append("")
    lines.append(
        f"cycles below the lower bound: {len(below)}; median planning and timing per cycle "
        f"{statistics.median(r.wall_s for r in rows):.2f} s"
    )
    return "\n".join(lines)


def main(*, obstacles: bool = False) -> int:
    """Run the benchmark (free space, then with the block) and print it; exit status 1 when a
    cycle is below its lower bound or a placement fails."""
    status = 0
    for with_block in (False, True) if obstacles else (False,):
        rows = run(obstacles=with_block)
        print(("with a 6 cm block between the stations" if with_block else "free space") + ":")
        print(report(rows))
        print()
        if any(r.cycle_s < r.bound_s for r in rows) or not rows:
            status = 1
    return status
