"""The ``"cycle"`` of a version-2 scenario file (pick and place): read and validate it.

The format is "Pick-and-place cycles" in ``docs/formats.md``. :func:`parse_cycle` reads the
object into a :class:`~tpp.cycle.Cycle`: its keys and types, every station's ``id`` (required,
unique), ``point`` (a tool-tip point in the quill's stroke), ``dwell_s`` and
``payload_after_kg`` (one joint 3 can hold), the top of the stroke above every station
(``z + depart_m``, ``z + approach_m`` and ``z + lift_m`` at most the tip's highest), and
consecutive stations (the last and the first of a closed cycle too) at distinct points.
:func:`check_cycle_free` needs the obstacles: the arm must be at rest at every station on an
allowed elbow branch (``start_elbow`` at the first) and at the tops of its depart and approach.
Every error is a one-line :class:`~tpp.errors.ScenarioError` naming the field, e.g.
``cycle.stations[1].point[2]: ...``.

The readers of tool-tip points and payloads and the test of a point's freedom are shared with
the top level of the file (:mod:`tpp.scenario3d_file` reads ``start``, ``goal`` and
``payload_kg`` with them); they live here because that module imports this one.
"""

from __future__ import annotations

import math
from typing import Any

from scara import Scara, UnreachableError, ik
from scara.dynamics import STANDARD_GRAVITY_M_S2
from tpp.arm import ArmChecker, d3_of_tip_z
from tpp.cycle import Cycle, Station
from tpp.fields import error, join, keys, number, sequence, show, string

__all__ = [
    "SAME_POINT_TOL_M",
    "check_cycle_free",
    "end_reason",
    "fmt3",
    "parse_cycle",
    "payload_kg",
    "tip_point",
]

#: Points closer than this are "equal" (start and goal, consecutive stations) [m].
SAME_POINT_TOL_M = 1e-6
#: Slack on the quill's stroke, for heights written with rounding [m].
_STROKE_TOL_M = 1e-12
_CYCLE_REQUIRED = frozenset({"stations"})
_CYCLE_OPTIONAL = frozenset({"depart_m", "approach_m", "closed", "lift_m"})
_STATION_REQUIRED = frozenset({"id", "point"})
_STATION_OPTIONAL = frozenset({"dwell_s", "payload_after_kg"})


# Readers shared with the top level ------------------------------------------------------------
def fmt3(p: tuple[float, ...]) -> str:
    """A point for a message: ``(0.3, 0.25, 0.05)``."""
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


def tip_point(obj: Any, path: str, robot: Scara) -> tuple[float, float, float]:
    """A tool-tip point ``[x, y, z]`` [m] with ``z`` in the quill's stroke."""
    raw = sequence(obj, path, length=3, what="numbers")
    x, y, z = (number(raw[i], f"{path}[{i}]") for i in range(3))
    top = robot.bodies.tip_height_m
    low = top - robot.d3_max_m
    if not low - _STROKE_TOL_M <= z <= top + _STROKE_TOL_M:
        raise error(
            f"{path}[2]",
            f"the tool tip's height must be in [{low:.6g}, {top:.6g}] m (the quill's stroke), "
            f"got {show(raw[2])}",
        )
    return (x, y, z)


def payload_kg(obj: Any, path: str, robot: Scara) -> float:
    """A payload >= 0 [kg] that joint 3 can hold against gravity with the quill."""
    payload = number(obj, path)
    if payload < 0:
        raise error(path, f"must be >= 0, got {show(obj)}")
    most = robot.d3_force / STANDARD_GRAVITY_M_S2 - robot.m3_kg
    if payload >= most:
        raise error(
            path,
            f"{payload:.6g} kg is more than joint 3 can hold against gravity "
            f"({robot.d3_force:.6g} N for the quill's {robot.m3_kg:.6g} kg and the payload: "
            f"less than {most:.6g} kg)",
        )
    return payload


def end_reason(
    checker: ArmChecker, robot: Scara, point: tuple[float, float, float], elbow: int | None
) -> str | None:
    """None when the arm can rest with its tool tip at ``point`` on an allowed branch (``elbow``,
    or either when None), else why not."""
    at = checker.at(float(d3_of_tip_z(robot, point[2])))
    reasons = []
    for branch in (1, -1) if elbow is None else (elbow,):
        try:
            q = ik(robot, point[:2], elbow=branch)
        except UnreachableError as exc:
            reasons.append(f"elbow {branch:+d}: {exc}")
            continue
        why = at.why_not_free(q)
        if why is None:
            return None
        reasons.append(f"elbow {branch:+d}: {why}")
    return f"{fmt3(point)} is not a free configuration (" + "; ".join(reasons) + ")"


# The cycle ------------------------------------------------------------------------------------
def _non_negative(obj: Any, path: str) -> float:
    value = number(obj, path)
    if value < 0:
        raise error(path, f"must be >= 0, got {show(obj)}")
    return value


def _station_id(obj: Any, path: str) -> str:
    ident = string(obj, path)
    if not ident.strip() or ident != ident.strip():
        raise error(path, f"expected a non-empty name without surrounding spaces, got {show(obj)}")
    return ident


def _station(obj: Any, path: str, robot: Scara) -> Station:
    raw = keys(obj, path, _STATION_REQUIRED, _STATION_OPTIONAL)
    ident = _station_id(raw["id"], join(path, "id"))
    point = tip_point(raw["point"], join(path, "point"), robot)
    dwell = _non_negative(raw["dwell_s"], join(path, "dwell_s")) if "dwell_s" in raw else 0.0
    after = None
    if "payload_after_kg" in raw:
        after = payload_kg(raw["payload_after_kg"], join(path, "payload_after_kg"), robot)
    return Station(id=ident, point=point, dwell_s=dwell, payload_after_kg=after)


def _check_apart(cycle: Cycle, path: str) -> None:
    """Consecutive stations, and the last and the first of a closed cycle, at distinct points."""
    last = len(cycle.stations) - 1
    for leg in cycle.legs():
        if math.dist(leg.start.point, leg.end.point) > SAME_POINT_TOL_M:
            continue
        if leg.index == last:  # the closing leg, back to the first station
            raise error(
                f"{path}[{last}].point",
                f"{fmt3(leg.start.point)} is the point of the first station "
                f"{show(leg.end.id)}, to which the closed cycle returns; consecutive stations "
                f"must differ (by more than {SAME_POINT_TOL_M:g} m)",
            )
        raise error(
            f"{path}[{leg.index + 1}].point",
            f"{fmt3(leg.end.point)} is the point of the previous station {show(leg.start.id)}; "
            f"consecutive stations must differ (by more than {SAME_POINT_TOL_M:g} m)",
        )


def _check_stroke(cycle: Cycle, path: str, robot: Scara) -> None:
    """Every station's z plus the depart, the approach and the lift within the quill's stroke."""
    top = robot.bodies.tip_height_m
    for key, rise in (
        ("depart_m", cycle.depart_m),
        ("approach_m", cycle.approach_m),
        ("lift_m", cycle.lift_m),
    ):
        for station in cycle.stations:
            z = station.point[2]
            if z + rise > top + _STROKE_TOL_M:
                raise error(
                    join(path, key),
                    f"station {show(station.id)} at z = {z:.6g} m plus {rise:.6g} m exceeds the "
                    f"top of the stroke {top:.6g} m",
                )


def parse_cycle(obj: Any, path: str = "cycle", *, robot: Scara) -> Cycle:
    """Read the ``"cycle"`` object of a version-2 scenario (module docstring).

    Parameters
    ----------
    obj : Any
        The decoded value of the key; it is not modified.
    path : str
        Its field path, which every message starts with.
    robot : Scara, keyword-only
        The arm: the quill's stroke and what joint 3 can hold.

    Returns
    -------
    Cycle

    Raises
    ------
    ScenarioError
        On any breach of the format, naming the field (``cycle.stations[1].id: ...``).
    """
    raw = keys(obj, path, _CYCLE_REQUIRED, _CYCLE_OPTIONAL)
    spath = join(path, "stations")
    items = sequence(raw["stations"], spath)
    if len(items) < 2:
        raise error(spath, f"a cycle needs at least 2 stations, got {len(items)}")
    stations: list[Station] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        station = _station(item, f"{spath}[{i}]", robot)
        if seen.setdefault(station.id, i) != i:
            raise error(
                f"{spath}[{i}].id", f"{show(station.id)} is already {spath}[{seen[station.id]}]"
            )
        stations.append(station)
    rises = {
        key: _non_negative(raw[key], join(path, key)) if key in raw else 0.0
        for key in ("depart_m", "approach_m", "lift_m")
    }
    closed = True
    if "closed" in raw:
        if not isinstance(raw["closed"], bool):
            raise error(join(path, "closed"), f"expected true or false, got {show(raw['closed'])}")
        closed = raw["closed"]
    cycle = Cycle(
        stations=tuple(stations),
        depart_m=rises["depart_m"],
        approach_m=rises["approach_m"],
        closed=closed,
        lift_m=rises["lift_m"],
    )
    _check_apart(cycle, spath)
    _check_stroke(cycle, path, robot)
    return cycle


def check_cycle_free(
    cycle: Cycle,
    checker: ArmChecker,
    robot: Scara,
    *,
    path: str = "cycle",
    first_elbow: int | None = None,
) -> None:
    """Check that the arm can rest at every station and at the tops of its depart and approach.

    A station must be free on an allowed elbow branch (``first_elbow`` at the first station,
    either elsewhere), and its point raised by ``depart_m`` and by ``approach_m`` free on one of
    the branches that hold the station (the quill rises there without turning the arm). Raising
    the tip never brings the quill closer to a prism on the table (:mod:`tpp.arm`), so today the
    second test only guards against bodies for which that stops holding.

    Raises
    ------
    ScenarioError
        Naming the station's field (``cycle.stations[1].point: station "place": ...``), or the
        rise (``cycle.depart_m: ...``).
    """
    for i, station in enumerate(cycle.stations):
        elbow = first_elbow if i == 0 else None
        branches = (1, -1) if elbow is None else (elbow,)
        holds = [b for b in branches if end_reason(checker, robot, station.point, b) is None]
        if not holds:
            reason = end_reason(checker, robot, station.point, elbow)
            raise error(f"{path}.stations[{i}].point", f"station {show(station.id)}: {reason}")
        x, y, z = station.point
        for key, rise in (("depart_m", cycle.depart_m), ("approach_m", cycle.approach_m)):
            raised = (x, y, z + rise)
            if rise <= 0.0 or any(end_reason(checker, robot, raised, b) is None for b in holds):
                continue
            reason = end_reason(checker, robot, raised, holds[0] if len(holds) == 1 else None)
            raise error(
                join(path, key),
                f"station {show(station.id)}: the quill rises {rise:.6g} m there, but {reason}",
            )
