"""What every planning problem holds: the map, the obstacles, the safety margin, the elbows.

:class:`Scene` is the common base of the scenario versions (:class:`tpp.problem.scenario.Scenario`
for the tool point in the plane, :class:`tpp.problem.scenario3d.Scenario3D` for the whole arm,
:class:`tpp.problem.cycle.CycleScenario` for a pick-and-place cycle). Each version adds its start
and goal (and what else it needs) and writes its own ``version``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from tpp.problem.shapes import MapSpec, Obstacle

__all__ = ["Scene"]


@dataclass(frozen=True)
class Scene:
    """The map rectangle, the obstacles, the safety margin and the elbow branches of a problem.

    ``occupancy`` is the optional map image decoded to ``(rows, cols)`` bool, row 0 at the top
    (largest y), True where occupied; each True pixel is a square obstacle of the cell's size.
    ``start_elbow`` and ``goal_elbow`` (+1 or -1, the sign of theta2 there) fix the elbow branch at
    the ends; None leaves it free. ``start`` and ``goal`` are the points the motion joins: the
    tool point ``(x, y)`` in version 1, the tool tip ``(x, y, z)`` in version 2 [m].
    """

    map: MapSpec
    safety_margin_m: float
    start: tuple[float, ...]
    goal: tuple[float, ...]
    obstacles: tuple[Obstacle, ...] = ()
    name: str | None = None
    map_image: str | None = None  # as written in the file, relative to it
    occupancy: NDArray[np.bool_] | None = field(default=None, compare=False, repr=False)
    start_elbow: int | None = None
    goal_elbow: int | None = None

    #: The file format's ``version``.
    version: ClassVar[int] = 1

    @property
    def elbow(self) -> int | None:
        """The elbow branch the scenario fixes for the whole motion, or None when it is free."""
        return self.start_elbow if self.start_elbow is not None else self.goal_elbow

    def to_json(self) -> dict[str, Any]:
        """The scenario as a JSON object of its version (``map_image`` kept as a relative path)."""
        out: dict[str, Any] = {"version": self.version}
        if self.name is not None:
            out["name"] = self.name
        out["map"] = self.map.to_json()
        out["safety_margin"] = self.safety_margin_m
        out.update(self._ends_json())
        out["obstacles"] = [o.to_json() for o in self.obstacles]
        out.update(self._extra_json())
        for key in ("start_elbow", "goal_elbow"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        return out

    def _ends_json(self) -> dict[str, Any]:
        """The keys that say where the motion goes (start and goal)."""
        return {"start": list(self.start), "goal": list(self.goal)}

    def _extra_json(self) -> dict[str, Any]:
        """The version's keys after the obstacles (the map image, ...)."""
        return {} if self.map_image is None else {"map_image": self.map_image}
