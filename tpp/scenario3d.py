"""Version-2 scenario values: the whole arm in 3-D (``docs/formats.md``, "Version 2").

Frame: z up, the table top is z = 0, joint 1's axis is the z axis through (0, 0). Every obstacle
is the vertical prism from z = 0 to its ``height_m`` over its plan-view shape (the version-1
shapes of :mod:`tpp.scenario`, with ``height_m`` set); map-image pixels are prisms of
``map_image_height_m``. Start and goal are tool-tip points ``(x, y, z)``. Reading and validating
files is :mod:`tpp.scenario3d_file`; what "free" means for the arm is :mod:`tpp.arm`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tpp.cycle import Cycle, Leg
from tpp.scenario import MapSpec, Obstacle, Scenario

__all__ = ["Scenario3D"]


@dataclass(frozen=True)
class Scenario3D:
    """A planning problem for the whole SCARA among obstacles with heights (version 2).

    ``occupancy`` is the optional map image decoded as in version 1; each occupied pixel is a
    prism of ``map_image_height_m``. ``payload_kg`` rides at the tool tip for the whole motion.
    ``start_elbow`` / ``goal_elbow`` as in version 1. With a ``cycle`` (pick and place), ``start``
    and ``goal`` are its first two stations' points, ``payload_kg`` is 0 (each leg carries its
    own), ``start_elbow`` fixes the elbow at the first station and ``goal_elbow`` is None; each
    leg is planned as the scenario :meth:`leg_scenario`.
    """

    map: MapSpec
    safety_margin_m: float
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    obstacles: tuple[Obstacle, ...] = ()
    name: str | None = None
    map_image: str | None = None
    map_image_height_m: float | None = None
    occupancy: NDArray[np.bool_] | None = field(default=None, compare=False, repr=False)
    start_elbow: int | None = None
    goal_elbow: int | None = None
    payload_kg: float = 0.0
    cycle: Cycle | None = None

    version = 2

    @property
    def elbow(self) -> int | None:
        """The elbow branch the scenario fixes for the whole motion, or None when it is free."""
        return self.start_elbow if self.start_elbow is not None else self.goal_elbow

    @property
    def heights(self) -> NDArray[np.float64]:
        """The obstacles' heights, ``(K,)`` [m]."""
        return np.array([o.height_m or 0.0 for o in self.obstacles], dtype=float)

    def plan_view(self) -> Scenario:
        """The version-1 scenario of the plan view: the same map, shapes, margin and image, start
        and goal as ``(x, y)`` (the heights stay on the shapes)."""
        return Scenario(
            map=self.map,
            safety_margin_m=self.safety_margin_m,
            start=self.start[:2],
            goal=self.goal[:2],
            obstacles=self.obstacles,
            name=self.name,
            map_image=self.map_image,
            occupancy=self.occupancy,
            start_elbow=self.start_elbow,
            goal_elbow=self.goal_elbow,
        )

    def leg_scenario(self, leg: Leg, start_elbow: int | None, goal_elbow: int | None) -> Scenario3D:
        """The motion of one leg of the cycle between the top of its depart and the top of its
        approach (the vertical ends are added by the trajectory stage), with its payload."""
        (xa, ya, za), (xb, yb, zb) = leg.start.point, leg.end.point
        return replace(
            self,
            start=(xa, ya, za + leg.depart_m),
            goal=(xb, yb, zb + leg.approach_m),
            payload_kg=leg.payload_kg,
            start_elbow=start_elbow,
            goal_elbow=goal_elbow,
            cycle=None,
            name=f"{self.name or 'cycle'}: {leg.label}",
        )

    def with_obstacles(self, obstacles: tuple[Obstacle, ...]) -> Scenario3D:
        """The same scenario with other obstacles."""
        return replace(self, obstacles=obstacles)

    def to_json(self) -> dict[str, Any]:
        """The scenario as a version-2 JSON object (``map_image`` kept as a relative path)."""
        out: dict[str, Any] = {"version": 2}
        if self.name is not None:
            out["name"] = self.name
        out["map"] = self.map.to_json()
        out["safety_margin"] = self.safety_margin_m
        if self.cycle is None:
            out["start"] = list(self.start)
            out["goal"] = list(self.goal)
        else:
            out["cycle"] = self.cycle.to_json()
        out["obstacles"] = [o.to_json() for o in self.obstacles]
        if self.map_image is not None:
            out["map_image"] = self.map_image
            out["map_image_height"] = self.map_image_height_m
        if self.payload_kg and self.cycle is None:
            out["payload_kg"] = self.payload_kg
        for key in ("start_elbow", "goal_elbow"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        return out
