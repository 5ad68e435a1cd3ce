"""The ``"cycle"`` of a version-2 scenario file (pick and place): read its keys and values.

The format is "Pick-and-place cycles" in ``docs/formats.md``. :func:`parse_cycle` reads the
object into a :class:`~tpp.problem.cycle.Cycle`: its keys and types, every station's ``id``
(required, unique), ``point`` (a tool-tip point in the quill's stroke), ``dwell_s`` and
``payload_after_kg`` (one joint 3 can hold), the top of the stroke above every station
(``z + depart_m``, ``z + approach_m`` and ``z + lift_m`` at most the tip's highest), and
consecutive stations (the last and the first of a closed cycle too) at distinct points. That the
arm can rest at every station needs the obstacles: :mod:`tpp.cspace.validate`. Every error is a
one-line :class:`~tpp.errors.ScenarioError` naming the field, e.g.
``cycle.stations[1].point[2]: ...``.
"""

from __future__ import annotations

import math
from typing import Any

from scara import Scara
from tpp.problem.cycle import Cycle, Station
from tpp.problem.fields import error, fmt_point, join, keys, number, sequence, show, string
from tpp.problem.sections import payload_kg, tip_point
from tpp.tolerances import SAME_POINT_TOL_M, STROKE_TOL_M

__all__ = ["parse_cycle"]

_CYCLE_REQUIRED = frozenset({"stations"})
#: The most stations a cycle may have: its legs are planned and timed one by one, about a second
#: each, so a cycle of more would run for many minutes.
MAX_STATIONS = 256
_CYCLE_OPTIONAL = frozenset({"depart_m", "approach_m", "closed", "lift_m"})
_STATION_REQUIRED = frozenset({"id", "point"})
_STATION_OPTIONAL = frozenset({"dwell_s", "payload_after_kg"})
#: The longest rest at a station [s]: longer is no cycle (and a dwell near the float range makes
#: the cycle time infinite).
MAX_DWELL_S = 3600.0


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
    if dwell > MAX_DWELL_S:
        raise error(
            join(path, "dwell_s"),
            f"{dwell:.6g} s is over the limit of {MAX_DWELL_S:.0f} s (an hour) per station",
        )
    after = None
    if "payload_after_kg" in raw:
        after = payload_kg(raw["payload_after_kg"], join(path, "payload_after_kg"), robot)
    return Station(id=ident, point=point, dwell_s=dwell, payload_after_kg=after)


def _check_apart(cycle: Cycle, path: str) -> None:
    """Consecutive stations, and the last and the first of a closed cycle, at distinct points in
    plan view: a leg moves the tool across (a vertical-only leg, one point above another, is no
    pick-and-place move, and the traverse of the leg's arch would be empty)."""
    last = len(cycle.stations) - 1
    for leg in cycle.legs():
        if math.dist(leg.start.point[:2], leg.end.point[:2]) > SAME_POINT_TOL_M:
            continue
        if leg.index == last:  # the closing leg, back to the first station
            raise error(
                f"{path}[{last}].point",
                f"{fmt_point(leg.start.point)} is the point of the first station "
                f"{show(leg.end.id)}, to which the closed cycle returns, in plan view; "
                f"consecutive stations must differ in x, y (by more than {SAME_POINT_TOL_M:g} m)",
            )
        raise error(
            f"{path}[{leg.index + 1}].point",
            f"{fmt_point(leg.end.point)} lies at, above or below the point of the previous station "
            f"{show(leg.start.id)}; consecutive stations must differ in x, y (by more than "
            f"{SAME_POINT_TOL_M:g} m)",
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
            if z + rise > top + STROKE_TOL_M:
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
    if len(items) > MAX_STATIONS:
        raise error(
            spath,
            f"{len(items):,} stations, over the limit of {MAX_STATIONS} (every leg is planned "
            "and timed: split the cycle into several files)",
        )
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
