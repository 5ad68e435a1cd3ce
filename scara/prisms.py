"""Vertical prism obstacles for the version-2 arm: a plan-view shape standing on the table.

:class:`Prism` holds one obstacle solid ``P x [0, h]`` (a circle, a rectangle or a simple
polygon ``P``); build one with :func:`circle_prism`, :func:`rectangle_prism` or
:func:`polygon_prism`. Distances to the arm's bodies are :mod:`scara.bodies`.
"""

from __future__ import annotations

import enum
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.robot import ScaraError

__all__ = [
    "Prism",
    "PrismKind",
    "circle_prism",
    "polygon_fault",
    "polygon_prism",
    "rectangle_prism",
]

FloatArray = NDArray[np.float64]


class PrismKind(enum.Enum):
    """The plan-view shape of a prism obstacle."""

    CIRCLE = "circle"
    RECTANGLE = "rectangle"
    POLYGON = "polygon"


@dataclass(frozen=True)
class Prism:
    """A vertical prism obstacle from the table (z = 0) up to ``height_m``.

    Build one with :func:`circle_prism`, :func:`rectangle_prism` or :func:`polygon_prism`; the
    fields that a kind does not use keep their defaults.

    Parameters
    ----------
    kind : PrismKind
    height_m : float
        Top of the prism [m], > 0.
    center_m : tuple of 2 float
        Centre of a circle or a rectangle ``(x, y)`` [m].
    radius_m : float
        Radius of a circle [m], > 0.
    size_m : tuple of 2 float
        Width and height ``(w, h)`` of a rectangle before its rotation [m], both > 0.
    angle_rad : float
        Rotation of a rectangle about its centre, counter-clockwise [rad].
    vertices_m : tuple of (x, y) tuples
        Vertices of a simple polygon in order (either orientation) [m]; at least 3.
    name : str or None
        Names the obstacle in error messages.
    """

    kind: PrismKind
    height_m: float
    center_m: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0
    size_m: tuple[float, float] = (0.0, 0.0)
    angle_rad: float = 0.0
    vertices_m: tuple[tuple[float, float], ...] = ()
    name: str | None = None

    def __post_init__(self) -> None:
        label = "prism" if self.name is None else f"prism {self.name}"
        if not isinstance(self.kind, PrismKind):
            raise ScaraError(f"{label}: kind must be a PrismKind, got {self.kind!r}")
        _positive(label, "height_m", self.height_m)
        center = tuple(self.center_m)
        if len(center) != 2 or not all(math.isfinite(v) for v in center):
            raise ScaraError(f"{label}: center_m must be 2 finite numbers, got {self.center_m!r}")
        object.__setattr__(self, "center_m", (float(center[0]), float(center[1])))
        object.__setattr__(self, "height_m", float(self.height_m))
        unused = {
            PrismKind.CIRCLE: ("size_m", "angle_rad", "vertices_m"),
            PrismKind.RECTANGLE: ("radius_m", "vertices_m"),
            PrismKind.POLYGON: ("center_m", "radius_m", "size_m", "angle_rad"),
        }[self.kind]
        for field in unused:
            if getattr(self, field) != _DEFAULTS[field]:
                raise ScaraError(f"{label}: {field} is not used by a {self.kind.value} prism")
        if self.kind is PrismKind.CIRCLE:
            _positive(label, "radius_m", self.radius_m)
            object.__setattr__(self, "radius_m", float(self.radius_m))
        elif self.kind is PrismKind.RECTANGLE:
            size = tuple(self.size_m)
            if len(size) != 2:
                raise ScaraError(f"{label}: size_m must be 2 numbers, got {self.size_m!r}")
            for i, v in enumerate(size):
                _positive(label, f"size_m[{i}]", v)
            if not math.isfinite(self.angle_rad):
                raise ScaraError(f"{label}: angle_rad must be finite, got {self.angle_rad!r}")
            object.__setattr__(self, "size_m", (float(size[0]), float(size[1])))
            object.__setattr__(self, "angle_rad", float(self.angle_rad))
        else:
            verts = _check_polygon(label, self.vertices_m)
            object.__setattr__(self, "vertices_m", tuple((float(x), float(y)) for x, y in verts))

    def vertices(self) -> FloatArray:
        """Return the corners of a rectangle or polygon, shape ``(K, 2)`` [m].

        A rectangle's corners are ``(-w/2, -h/2), (w/2, -h/2), (w/2, h/2), (-w/2, h/2)``
        turned by ``angle_rad`` about the centre, then moved to it (counter-clockwise, as
        ``tpp.problem.scenario.Rectangle.vertices``). A polygon's are its vertices as given.
        """
        if self.kind is PrismKind.CIRCLE:
            raise ScaraError("a circle prism has no vertices")
        if self.kind is PrismKind.POLYGON:
            return np.array(self.vertices_m, dtype=float)
        w, h = self.size_m[0] / 2.0, self.size_m[1] / 2.0
        local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        rot = np.array([[c, -s], [s, c]])
        return np.asarray(local @ rot.T + np.asarray(self.center_m), dtype=float)

    @functools.cached_property
    def convex_pieces(self) -> tuple[FloatArray, ...]:
        """Convex pieces of a rectangle or polygon, each ``(K, 2)`` counter-clockwise [m].

        A convex polygon is one piece; a non-convex one is its constrained Delaunay
        triangulation (shapely). Empty for a circle.
        """
        if self.kind is PrismKind.CIRCLE:
            return ()
        verts = _ccw(self.vertices())
        if _is_convex(verts):
            return (verts,)
        import shapely

        triangles = shapely.constrained_delaunay_triangles(shapely.Polygon(verts))
        pieces = [_ccw(np.asarray(t.exterior.coords, dtype=float)[:3]) for t in triangles.geoms]
        return tuple(p for p in pieces if _area(p) > 0.0)


#: The defaults of the fields that a prism kind may leave unused.
_DEFAULTS: dict[str, object] = {
    "center_m": (0.0, 0.0),
    "radius_m": 0.0,
    "size_m": (0.0, 0.0),
    "angle_rad": 0.0,
    "vertices_m": (),
}


def _positive(label: str, field: str, value: float) -> None:
    try:
        ok = math.isfinite(value) and value > 0
    except TypeError:
        ok = False
    if not ok:
        raise ScaraError(f"{label}: {field} must be a positive finite number, got {value!r}")


def _area(verts: FloatArray) -> float:
    x, y = verts[:, 0], verts[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _ccw(verts: FloatArray) -> FloatArray:
    return verts[::-1].copy() if _area(verts) < 0 else verts


def _is_convex(ccw: FloatArray) -> bool:
    edge = np.roll(ccw, -1, axis=0) - ccw
    cross = edge[:, 0] * np.roll(edge[:, 1], -1) - edge[:, 1] * np.roll(edge[:, 0], -1)
    scale = float(np.max(np.abs(edge))) ** 2
    return bool(np.all(cross >= -1e-12 * scale))


def polygon_fault(vertices: ArrayLike) -> tuple[int | None, str] | None:
    """Why finite vertices ``(K, 2)``, ``K >= 3``, in order are no simple polygon a prism can
    stand on, or None: ``(index of the vertex at fault or None, reason)``.

    This is the one polygon rule: the scenario files' check (:mod:`tpp.problem.sections`) applies
    it too, so whatever a file may hold a prism takes.
    """
    verts = np.asarray(vertices, dtype=float)
    edge = np.hypot(*(np.roll(verts, -1, axis=0) - verts).T)
    if np.any(edge == 0):
        return int(np.argmin(edge)), "repeats the next vertex"
    if _area(verts) == 0:
        return None, "enclose zero area"
    # A vertex whose two edges fold back onto each other is a zero-width spike: self-overlapping
    # in exact arithmetic, though rounding may hide it from the validity test below.
    before = verts - np.roll(verts, 1, axis=0)
    after = np.roll(verts, -1, axis=0) - verts
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    dot = np.sum(before * after, axis=1)
    spike = (np.abs(cross) <= 1e-9 * edge * np.roll(edge, 1)) & (dot < 0)
    if np.any(spike):
        return int(np.argmax(spike)), (
            "is the tip of a zero-width spike (its two edges fold back onto each other, within "
            "1e-9 rad)"
        )
    import shapely

    reason = shapely.is_valid_reason(shapely.Polygon(verts))
    if reason != "Valid Geometry":
        return None, f"must form a simple polygon ({reason})"
    return None


def _check_polygon(label: str, vertices: Sequence[Sequence[float]]) -> FloatArray:
    try:
        verts = np.array(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ScaraError(
            f"{label}: vertices_m must be a list of (x, y) pairs, got {vertices!r}"
        ) from None
    if verts.ndim != 2 or verts.shape[1] != 2 or verts.shape[0] < 3:
        raise ScaraError(
            f"{label}: vertices_m must hold at least 3 (x, y) pairs, got {verts.shape}"
        )
    if not np.all(np.isfinite(verts)):
        raise ScaraError(f"{label}: vertices_m must be finite numbers")
    fault = polygon_fault(verts)
    if fault is not None:
        index, reason = fault
        raise ScaraError(
            f"{label}: vertices_m" + ("" if index is None else f"[{index}]") + f" {reason}"
        )
    return verts


def _pair(field: str, value: ArrayLike) -> tuple[float, float]:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size != 2:
        raise ScaraError(f"prism: {field} must be 2 numbers, got {value!r}")
    return (float(v[0]), float(v[1]))


def circle_prism(
    center_m: ArrayLike, radius_m: float, *, height_m: float, name: str | None = None
) -> Prism:
    """Return the prism over a disk of ``radius_m`` at ``center_m`` up to ``height_m`` [m]."""
    center = _pair("center_m", center_m)
    return Prism(PrismKind.CIRCLE, height_m, center_m=center, radius_m=radius_m, name=name)


def rectangle_prism(
    center_m: ArrayLike,
    size_m: ArrayLike,
    angle_rad: float = 0.0,
    *,
    height_m: float,
    name: str | None = None,
) -> Prism:
    """Return the prism over a rectangle ``size_m = (w, h)`` turned by ``angle_rad`` [m, rad]."""
    return Prism(
        PrismKind.RECTANGLE,
        height_m,
        center_m=_pair("center_m", center_m),
        size_m=_pair("size_m", size_m),
        angle_rad=angle_rad,
        name=name,
    )


def polygon_prism(vertices_m: ArrayLike, *, height_m: float, name: str | None = None) -> Prism:
    """Return the prism over a simple polygon (vertices ``(K, 2)`` in order, any orientation)."""
    verts = np.asarray(vertices_m, dtype=float)
    if verts.ndim != 2 or verts.shape[1] != 2:
        raise ScaraError(f"prism: vertices_m must be a (K, 2) array, got shape {verts.shape}")
    pairs = tuple((float(x), float(y)) for x, y in verts)
    return Prism(PrismKind.POLYGON, height_m, vertices_m=pairs, name=name)


# Plan-view geometry --------------------------------------------------------------------------
