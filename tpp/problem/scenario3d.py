"""Version-2 scenario values: the whole arm in 3-D (``docs/formats.md``, "Version 2").

Frame: z up, the table top is z = 0, joint 1's axis is the z axis through (0, 0). Every obstacle
is the vertical prism from z = 0 to its ``height_m`` over its plan-view shape
(:mod:`tpp.problem.shapes`); map-image pixels are prisms of ``map_image_height_m``. Start and goal
are tool-tip points ``(x, y, z)``. Reading files is :mod:`tpp.problem.scenario3d_file`; what
"free" means for the arm is :mod:`tpp.cspace.checker`; a pick-and-place cycle is a version-2
scenario with stations (:mod:`tpp.problem.cycle`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from tpp.problem.scenario import Scenario
from tpp.problem.scene import Scene
from tpp.problem.shapes import Obstacle

__all__ = ["Scenario3D"]


@dataclass(frozen=True)
class Scenario3D(Scene):
    """A planning problem for the whole SCARA among obstacles with heights (version 2).

    ``occupancy`` is the optional map image decoded as in version 1; each occupied pixel is a
    prism of ``map_image_height_m``. ``payload_kg`` rides at the tool tip for the whole motion.
    """

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    map_image_height_m: float | None = None
    payload_kg: float = 0.0

    version: ClassVar[int] = 2

    @property
    def elbow(self) -> int | None:
        """The elbow branch the whole motion keeps: the one fixed at start or goal, or None when
        neither is fixed or they differ (the motion then changes branch through theta2 = 0)."""
        given = {e for e in (self.start_elbow, self.goal_elbow) if e is not None}
        return given.pop() if len(given) == 1 else None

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

    def with_obstacles(self, obstacles: tuple[Obstacle, ...]) -> Scenario3D:
        """The same scenario with other obstacles."""
        return replace(self, obstacles=obstacles)

    def _extra_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.map_image is not None:
            out["map_image"] = self.map_image
            out["map_image_height"] = self.map_image_height_m
        if self.payload_kg:
            out["payload_kg"] = self.payload_kg
        return out
