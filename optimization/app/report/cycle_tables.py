"""A cycle's tables: the cycle (times, thermal verdict and remedy), the thermal check per
joint, the stations, the legs (where the time goes) and each leg's detail with its certificate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from optimization.cycle.activity import Activity, LimitKind
from optimization.cycle.legs import LegMotion
from optimization.cycle.plan import CycleResult

from .arm_figures import ClearanceSamples
from .arm_tables import certificate_tables, elbows_text
from .cycle_figures import vertical_ends
from .tables import ITEM_VALUE, html_table

__all__ = ["cycle_tables", "leg_tables", "legs_table"]


def _percent(value: Any) -> float | None:
    return None if value is None else 100.0 * float(value)


def cycle_tables(result: CycleResult, dwells_s: Sequence[float]) -> list[str]:
    """The cycle (times, thermal verdict and remedy), the thermal check per joint, the
    stations."""
    scenario = result.scenario
    thermal = result.thermal
    rows: list[tuple[str, Any]] = [
        ("cycle time [s]", result.cycle_time_s),
        ("moving [s]", sum(lm.duration_s for lm in result.legs)),
        ("dwell [s]", float(sum(dwells_s))),
        ("legs", len(result.legs)),
        ("closed", scenario.cycle.closed),
        ("RMS efforts within rated", "ok" if thermal.ok else "exceeded"),
        ("largest RMS / rated", float(np.max(thermal.ratio))),
    ]
    if result.fix is not None:
        rows += [
            ("thermal remedy", result.fix.kind.value),
            ("slow-down factor", result.fix.scale),
            ("extra dwell [s]", result.fix.extra_dwell_s),
        ]
    out = [html_table("Cycle", rows, ITEM_VALUE)]
    units = ("N m", "N m", "N")
    joints = [
        (
            f"joint {j + 1} [{units[j]}]",
            float(thermal.rms[j]),
            float(thermal.rated[j]),
            float(thermal.ratio[j]),
            "ok" if thermal.rms[j] <= thermal.rated[j] else "exceeded",
        )
        for j in range(3)
    ]
    thermal_header = ("joint", "RMS effort", "rated continuous", "RMS / rated", "verdict")
    caption = "Thermal check: RMS effort over the repeated cycle"
    out.append(html_table(caption, joints, thermal_header))
    stations = [(s.id, *s.point, s.dwell_s, s.payload_after_kg) for s in scenario.cycle.stations]
    station_header = ("station", "x [m]", "y [m]", "z [m]", "dwell [s]", "payload after [kg]")
    out.append(html_table("Stations", stations, station_header))
    return out


def legs_table(
    result: CycleResult, activities: Sequence[Activity], dwells_s: Sequence[float]
) -> str:
    """One row per leg: times, payload, route, blend, traverse height, the active-limit shares
    (the result file's ``activity``) and the first to relax."""
    rows = []
    for k, (lm, activity, dwell) in enumerate(zip(result.legs, activities, dwells_s, strict=True)):
        act = activity.summary()
        first = act.first_to_relax
        rows.append(
            (
                k + 1,
                f"{lm.leg.start.id} to {lm.leg.end.id}",
                lm.leg.payload_kg,
                lm.duration_s,
                dwell,
                lm.optimized.route_name,
                lm.blend,
                lm.plan.tip_z_m,
                *(_percent(act.kinds[kind].share) for kind in LimitKind),
                _percent(act.none_share),
                first.value if first is not None else "none",
            )
        )
    header = (
        "leg",
        "route",
        "payload [kg]",
        "duration [s]",
        "dwell after [s]",
        "motion",
        "blend",
        "traverse height [m]",
        *(f"{kind.value} [%]" for kind in LimitKind),
        "none [%]",
        "first to relax",
    )
    return html_table("Legs: where the time goes (% of each leg)", rows, header)


def leg_tables(
    index: int, lm: LegMotion, activity: Activity, samples: ClearanceSamples | None
) -> list[str]:
    """A leg's detail: its vertical ends, the shares per joint (body) of its ``activity``, the
    traverse heights tried, and its certificate with the clearance ``samples``
    (:func:`.arm_tables.certificate_tables`)."""
    name = f"Leg {index + 1} ({lm.leg.start.id} to {lm.leg.end.id})"
    ends = vertical_ends(lm.optimized.certified_motion)
    rows: list[tuple[str, Any]] = [
        ("duration [s]", lm.duration_s),
        ("payload [kg]", lm.leg.payload_kg),
        ("vertical depart [s]", ends.depart_s),
        ("vertical approach [s]", ends.duration_s - ends.approach_s),
        (
            "depart, approach, lift [m]",
            f"{lm.leg.depart_m:g}, {lm.leg.approach_m:g}, {lm.leg.lift_m:g}",
        ),
        ("traverse height [m]", lm.plan.tip_z_m),
        ("elbows (start / end)", elbows_text(lm.plan.elbows)),
        ("waypoints", int(lm.plan.q.shape[0])),
        ("tool-tip path length [m]", lm.plan.length),
    ]
    out = [html_table(name, rows, ITEM_VALUE)]
    kinds = activity.summary().kinds
    shares = []
    for kind in LimitKind:
        entry = kinds[kind]  # parts: per joint, per body (MOVING_BODIES) for clearance
        shares.append(
            (kind.value, _percent(entry.share), entry.seconds, *map(_percent, entry.parts))
        )
    header = (
        "limit",
        "share [%]",
        "time [s]",
        "theta1 / link1 [%]",
        "theta2 / link2 [%]",
        "d3 / quill [%]",
    )
    out.append(html_table(f"{name}: active limits", shares, header))
    cands = [
        (
            c.tip_z_m,
            c.planned,
            c.estimated_s if math.isfinite(c.estimated_s) else None,
            c.certified_s,
            c.blend,
            "yes" if abs(c.tip_z_m - lm.plan.tip_z_m) < 1e-9 else "",
        )
        for c in lm.candidates
    ]
    header = ("tip z [m]", "path", "estimate [s]", "certified [s]", "blend", "chosen")
    out.append(html_table(f"{name}: traverse heights tried", cands, header))
    out += certificate_tables(lm.optimized, samples)
    return out
