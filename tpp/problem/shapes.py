"""The obstacles' plan-view shapes and the map rectangle: plain typed values.

Every scenario version uses them; a version-2 obstacle also carries its ``height_m`` (the solid is
the vertical prism ``[0, height]`` over the shape). Reading them from a file is
:mod:`tpp.problem.sections`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Circle", "MapSpec", "Obstacle", "Polygon", "Rectangle", "obstacle_name"]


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


class _HasObstacles(Protocol):
    @property
    def obstacles(self) -> tuple[Obstacle, ...]: ...


def obstacle_name(scenario: _HasObstacles, index: int) -> str:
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
