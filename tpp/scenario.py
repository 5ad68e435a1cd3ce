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
]


@dataclass(frozen=True)
class Circle:
    """A disk of ``radius_m`` around ``center`` ``(x, y)`` [m]."""

    center: tuple[float, float]
    radius_m: float

    def to_json(self) -> dict[str, Any]:
        return {"type": "circle", "center": list(self.center), "radius": self.radius_m}


@dataclass(frozen=True)
class Rectangle:
    """A rectangle of ``size`` (width, height) [m] at ``center``, turned by ``angle_rad`` CCW."""

    center: tuple[float, float]
    size: tuple[float, float]
    angle_rad: float = 0.0

    def vertices(self) -> NDArray[np.float64]:
        """Corners, counter-clockwise, shape (4, 2) [m]."""
        w, h = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.asarray(self.center)

    def to_json(self) -> dict[str, Any]:
        return {
            "type": "rectangle",
            "center": list(self.center),
            "size": list(self.size),
            "angle": self.angle_rad,
        }


@dataclass(frozen=True)
class Polygon:
    """A simple polygon given by its vertices ``((x, y), ...)`` [m] in order."""

    vertices_m: tuple[tuple[float, float], ...]

    def vertices(self) -> NDArray[np.float64]:
        """Vertices, shape (K, 2) [m]."""
        return np.asarray(self.vertices_m, dtype=float)

    def to_json(self) -> dict[str, Any]:
        return {"type": "polygon", "vertices": [list(v) for v in self.vertices_m]}


Obstacle = Circle | Rectangle | Polygon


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
    """

    map: MapSpec
    safety_margin_m: float
    start: tuple[float, float]
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...] = ()
    name: str | None = None
    map_image: str | None = None  # as written in the file, relative to it
    occupancy: NDArray[np.bool_] | None = field(default=None, compare=False, repr=False)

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
        return out
