"""Version-1 scenario values: the paper's problem, the tool point among shapes in the plane.

These are plain typed values (the data type is the schema). Reading scenario files (scenario JSON
v1, ``docs/formats.md``) is :mod:`tpp.problem.scenario_file`; what "free" means for start and goal
is :mod:`tpp.plane.free`.
"""

from __future__ import annotations

from dataclasses import dataclass

from tpp.problem.scene import Scene
from tpp.problem.shapes import Circle, MapSpec, Obstacle, Polygon, Rectangle, obstacle_name

__all__ = [
    "Circle",
    "MapSpec",
    "Obstacle",
    "Polygon",
    "Rectangle",
    "Scenario",
    "obstacle_name",
]


@dataclass(frozen=True)
class Scenario(Scene):
    """A planning problem for the tool point of the SCARA: start and goal ``(x, y)`` [m].

    A motion stays on one elbow branch (``start_elbow`` / ``goal_elbow`` of :class:`Scene`).
    """

    start: tuple[float, float]
    goal: tuple[float, float]
