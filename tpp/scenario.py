"""Scenario values: the map, the obstacles as exact shapes, start and goal.

These are plain typed values (the data type is the schema). Reading, validating and writing
scenario files (scenario JSON v1, ``docs/formats.md``) is :mod:`tpp.scenario_file`; what
"free" means for start and goal is :mod:`tpp.free`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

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
class Circle:
    """A disk of ``radius_m`` around ``center`` ``(x, y)`` [m]."""

    center: tuple[float, float]
    radius_m: float
    id: str | None = None  # names the obstacle in messages, reports and options
    height_m: float | None = None  # version 2: the solid is the prism [0, height] over the shape

    def to_json(self) -> dict[str, Any]:
        out = {"type": "circle", "center": list(self.center), "radius": self.radius_m}
        return _with_id(out, self.id, self.height_m)


@dataclass(frozen=True)
class Rectangle:
    """A rectangle of ``size`` (width, height) [m] at ``center``, turned by ``angle_rad`` CCW."""

    center: tuple[float, float]
    size: tuple[float, float]
    angle_rad: float = 0.0
    id: str | None = None
    height_m: float | None = None

    def vertices(self) -> NDArray[np.float64]:
        """Corners, counter-clockwise, shape (4, 2) [m]."""
        w, h = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.asarray(self.center)

    def to_json(self) -> dict[str, Any]:
        out = {
            "type": "rectangle",
            "center": list(self.center),
            "size": list(self.size),
            "angle": self.angle_rad,
        }
        return _with_id(out, self.id, self.height_m)


@dataclass(frozen=True)
class Polygon:
    """A simple polygon given by its vertices ``((x, y), ...)`` [m] in order."""

    vertices_m: tuple[tuple[float, float], ...]
    id: str | None = None
    height_m: float | None = None

    def vertices(self) -> NDArray[np.float64]:
        """Vertices, shape (K, 2) [m]."""
        return np.asarray(self.vertices_m, dtype=float)

    def to_json(self) -> dict[str, Any]:
        out = {"type": "polygon", "vertices": [list(v) for v in self.vertices_m]}
        return _with_id(out, self.id, self.height_m)


Obstacle = Circle | Rectangle | Polygon


def _with_id(out: dict[str, Any], ident: str | None, height: float | None) -> dict[str, Any]:
    if ident is not None:
        out["id"] = ident
    if height is not None:
        out["height"] = height
    return out


def obstacle_name(scenario: Scenario, index: int) -> str:
    """How messages and signatures name obstacle ``index``: its ``id``, else ``#index``."""
    ident = scenario.obstacles[index].id
    return ident if ident is not None else f"#{index}"


@dataclass(frozen=True)
class MapSpec:
    """The map rectangle ``[origin, origin + size]`` and its cell size."""

    size: tuple[float, float]
    resolution_m: float
    origin: tuple[float, float] = (0.0, 0.0)

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(rows, cols)``: rows along y, columns along x."""
        return (
            round(self.size[1] / self.resolution_m),
            round(self.size[0] / self.resolution_m),
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "size": list(self.size),
            "resolution": self.resolution_m,
            "origin": list(self.origin),
        }


@dataclass(frozen=True)
class Scenario:
    """A planning problem for the tool point of the SCARA.

    ``occupancy`` is the optional map image decoded to ``(rows, cols)`` bool, row 0 at the top
    (largest y), True where occupied; each True pixel is a square obstacle of the cell's size.
    ``start_elbow`` and ``goal_elbow`` (+1 or -1, the sign of theta2 there) fix the elbow branch at
    the ends; None leaves it free. A motion stays on one branch.
    """

    map: MapSpec
    safety_margin_m: float
    start: tuple[float, float]
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...] = ()
    name: str | None = None
    map_image: str | None = None  # as written in the file, relative to it
    occupancy: NDArray[np.bool_] | None = field(default=None, compare=False, repr=False)
    start_elbow: int | None = None
    goal_elbow: int | None = None

    @property
    def elbow(self) -> int | None:
        """The elbow branch the scenario fixes for the whole motion, or None when it is free."""
        return self.start_elbow if self.start_elbow is not None else self.goal_elbow

    def to_json(self) -> dict[str, Any]:
        """The scenario as a version-1 JSON object (``map_image`` kept as a relative path)."""
        out: dict[str, Any] = {"version": 1}
        if self.name is not None:
            out["name"] = self.name
        out["map"] = self.map.to_json()
        out["safety_margin"] = self.safety_margin_m
        out["start"] = list(self.start)
        out["goal"] = list(self.goal)
        out["obstacles"] = [o.to_json() for o in self.obstacles]
        if self.map_image is not None:
            out["map_image"] = self.map_image
        for key in ("start_elbow", "goal_elbow"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        return out
