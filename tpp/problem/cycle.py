"""Pick-and-place cycles (version 2): stations visited in order, legs between them.

A :class:`Cycle` is the ``"cycle"`` of a version-2 scenario (``docs/formats.md``, "Pick-and-place
cycles"): the tool visits its stations in order, and back to the first when ``closed``. Each leg
starts and ends at rest at a station, leaves straight up for at least ``depart_m`` and arrives
straight down over the last ``approach_m`` (its plan-view position fixed there), and on the way
rises at least ``lift_m`` above the higher of its two stations (0 by default; the industry's
standard cycle lifts 25 mm). A leg carries the payload of its start station: that station's
``payload_after_kg``, or what was carried before (0 at the first). These are values only; reading
and validating them is :mod:`tpp.problem.cycle_file`; :class:`CycleScenario` is a version-2
scenario with a cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tpp.problem.scenario3d import Scenario3D

__all__ = ["Cycle", "CycleScenario", "Leg", "Station"]


@dataclass(frozen=True)
class Station:
    """A place the tool visits: the tool tip's point ``(x, y, z)`` [m], the time it rests there
    after arriving [s], and the payload it holds when it leaves (None: unchanged) [kg]."""

    id: str
    point: tuple[float, float, float]
    dwell_s: float = 0.0
    payload_after_kg: float | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "point": list(self.point)}
        if self.payload_after_kg is not None:
            out["payload_after_kg"] = self.payload_after_kg
        if self.dwell_s:
            out["dwell_s"] = self.dwell_s
        return out


@dataclass(frozen=True)
class Leg:
    """One leg of a cycle: from station ``start`` to station ``end`` carrying ``payload_kg``."""

    index: int
    start: Station
    end: Station
    payload_kg: float
    depart_m: float
    approach_m: float
    lift_m: float

    @property
    def label(self) -> str:
        """``"from pick to place"``: how errors and reports name the leg."""
        return f"from {self.start.id} to {self.end.id}"

    @property
    def floor_m(self) -> float:
        """The lowest traverse height of the tool tip that the leg allows [m]: above the depart
        and the approach, and ``lift_m`` above the higher station."""
        a, b = self.start.point[2], self.end.point[2]
        return max(a + self.depart_m, b + self.approach_m, max(a, b) + self.lift_m)


@dataclass(frozen=True)
class Cycle:
    """The stations in order and the rules of every leg (module docstring)."""

    stations: tuple[Station, ...]
    depart_m: float = 0.0
    approach_m: float = 0.0
    closed: bool = True
    lift_m: float = 0.0

    def legs(self) -> tuple[Leg, ...]:
        """The legs in order, each with the payload it carries."""
        order = list(self.stations)
        if self.closed:
            order.append(self.stations[0])
        carried = 0.0
        out = []
        for i in range(len(order) - 1):
            a, b = order[i], order[i + 1]
            if a.payload_after_kg is not None:
                carried = a.payload_after_kg
            out.append(Leg(i, a, b, carried, self.depart_m, self.approach_m, self.lift_m))
        return tuple(out)

    def dwell_s(self) -> float:
        """The rest time of one cycle: the dwell of every station at which a leg ends (a closed
        cycle counts each station once) [s]."""
        return sum(leg.end.dwell_s for leg in self.legs())

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"stations": [s.to_json() for s in self.stations]}
        out["depart_m"] = self.depart_m
        out["approach_m"] = self.approach_m
        out["closed"] = self.closed
        if self.lift_m:
            out["lift_m"] = self.lift_m
        return out


@dataclass(frozen=True)
class CycleScenario(Scenario3D):
    """A version-2 scenario whose motion is a pick-and-place ``cycle`` (module docstring).

    ``start`` and ``goal`` are its first two stations' points, ``payload_kg`` is 0 (each leg
    carries its own), ``start_elbow`` fixes the elbow at the first station and ``goal_elbow`` is
    None; each leg is planned as the scenario :meth:`leg_scenario`.
    """

    cycle: Cycle = field(kw_only=True)

    def leg_scenario(self, leg: Leg, start_elbow: int | None, goal_elbow: int | None) -> Scenario3D:
        """The motion of one leg of the cycle between the top of its depart and the top of its
        approach (the vertical ends are added by the trajectory stage), with its payload."""
        (xa, ya, za), (xb, yb, zb) = leg.start.point, leg.end.point
        return Scenario3D(
            map=self.map,
            safety_margin_m=self.safety_margin_m,
            start=(xa, ya, za + leg.depart_m),
            goal=(xb, yb, zb + leg.approach_m),
            obstacles=self.obstacles,
            name=f"{self.name or 'cycle'}: {leg.label}",
            map_image=self.map_image,
            occupancy=self.occupancy,
            start_elbow=start_elbow,
            goal_elbow=goal_elbow,
            map_image_height_m=self.map_image_height_m,
            payload_kg=leg.payload_kg,
        )

    def _ends_json(self) -> dict[str, Any]:
        return {"cycle": self.cycle.to_json()}
