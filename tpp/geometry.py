"""Exact distances to the obstacles' true shapes.

Circles are handled analytically; rectangles, polygons and the map image's pixel squares are exact
polygons in shapely (GEOS). Nothing here depends on the raster resolution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from tpp.scenario import Circle, Polygon, Rectangle, Scenario

__all__ = ["ObstacleField", "point_segment_distance"]


def point_segment_distance(
    p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the distance from points ``p`` to segments ``[a, b]`` (broadcast, ``(..., 2)``)."""
    ab = b - a
    ap = p - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.where(denom > 0, np.einsum("...i,...i->...", ap, ab) / np.where(denom > 0, denom, 1), 0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.asarray(np.linalg.norm(p - closest, axis=-1), dtype=float)


def _near_box(
    p: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64], pad: float
) -> NDArray[np.bool_]:
    """Mask of points within ``pad`` of the box ``[lo, hi]`` in each axis (all if pad is inf)."""
    if not np.isfinite(pad):
        return np.ones(p.shape[0], dtype=bool)
    return np.all((p >= lo - pad) & (p <= hi + pad), axis=1)


def _polygon_distance(p: NDArray[np.float64], verts: NDArray[np.float64]) -> NDArray[np.float64]:
    """Exact distance from points ``(N, 2)`` to a simple polygon ``(K, 2)``, 0 inside."""
    ax, ay = verts[:, 0], verts[:, 1]
    b = np.concatenate([verts[1:], verts[:1]])
    ex, ey = b[:, 0] - ax, b[:, 1] - ay  # (K,) edges
    x, y = p[:, 0:1], p[:, 1:2]  # (N, 1) against (K,)
    t = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    dx, dy = x - (ax + t * ex), y - (ay + t * ey)
    d2 = (dx * dx + dy * dy).min(axis=1)
    # Even-odd rule: how many edges does a ray to +x cross?
    crosses = (ay > y) != (b[:, 1] > y)
    safe_ey = np.where(ey == 0, 1.0, ey)
    x_cross = ax + (y - ay) * ex / safe_ey
    inside = (np.count_nonzero(crosses & (x < x_cross), axis=1) % 2).astype(bool)
    return np.where(inside, 0.0, np.sqrt(d2))


def _image_polygons(scenario: Scenario) -> list[Any]:
    occ = scenario.occupancy
    if occ is None or not occ.any():
        return []
    res = scenario.map.resolution_m
    ox, oy = scenario.map.origin
    rows = occ.shape[0]
    r_idx, c_idx = np.nonzero(occ)
    # Row 0 is the top of the image (largest y).
    x0 = ox + c_idx * res
    y0 = oy + (rows - 1 - r_idx) * res
    boxes = shapely.box(x0, y0, x0 + res, y0 + res)
    return list(shapely.get_parts(shapely.union_all(boxes)))


@dataclass(frozen=True)
class ObstacleField:
    """The obstacle set of a scenario, for exact distance queries.

    Attributes
    ----------
    centers : (C, 2) ndarray
        Circle centres [m].
    radii : (C,) ndarray
        Circle radii [m].
    polygons : shapely geometry or None
        Union of the polygonal obstacles (rectangles, polygons, image pixels), or None.
    """

    centers: NDArray[np.float64]
    radii: NDArray[np.float64]
    polygons: Any
    shape_vertices: tuple[NDArray[np.float64], ...] = ()
    image_polygons: Any = None

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> ObstacleField:
        """Collect the scenario's shapes and its map image into one field."""
        circles = [o for o in scenario.obstacles if isinstance(o, Circle)]
        verts = tuple(
            o.vertices() for o in scenario.obstacles if isinstance(o, Rectangle | Polygon)
        )
        image = _image_polygons(scenario)
        polys = [shapely.Polygon(v) for v in verts] + image
        geom = shapely.union_all(polys) if polys else None
        image_geom = shapely.union_all(image) if image else None
        for g in (geom, image_geom):
            if g is not None:
                shapely.prepare(g)
        return cls(
            centers=np.array([c.center for c in circles], dtype=float).reshape(-1, 2),
            radii=np.array([c.radius_m for c in circles], dtype=float),
            polygons=geom,
            shape_vertices=verts,
            image_polygons=image_geom,
        )

    @property
    def empty(self) -> bool:
        """True when there is no obstacle at all."""
        return self.radii.size == 0 and self.polygons is None

    def distance(self, points: ArrayLike, *, max_distance: float = np.inf) -> NDArray[np.float64]:
        """Return the Euclidean distance from each point to the nearest obstacle [m].

        Parameters
        ----------
        points : (..., 2) array_like
            ``(x, y)`` [m].
        max_distance : float, keyword-only
            Distances below this are exact; larger ones may be returned as any value
            ``>= max_distance`` (lets grids skip far cells). Default: all exact.

        Returns
        -------
        (...) ndarray
            0 inside an obstacle, ``inf`` when there are no obstacles.
        """
        p = np.asarray(points, dtype=float)
        flat = p.reshape(-1, 2)
        d = np.full(flat.shape[0], np.inf)
        if self.radii.size:
            for center, radius in zip(self.centers, self.radii, strict=True):
                near = _near_box(flat, center - radius, center + radius, max_distance)
                q = flat[near]
                dc = np.hypot(q[:, 0] - center[0], q[:, 1] - center[1]) - radius
                d[near] = np.minimum(d[near], np.maximum(dc, 0.0))
        for verts in self.shape_vertices:
            near = _near_box(flat, verts.min(axis=0), verts.max(axis=0), max_distance)
            d[near] = np.minimum(d[near], _polygon_distance(flat[near], verts))
        if self.image_polygons is not None:
            lo = np.array(self.image_polygons.bounds[:2])
            hi = np.array(self.image_polygons.bounds[2:])
            near = _near_box(flat, lo, hi, max_distance)
            d[near] = np.minimum(
                d[near], shapely.distance(self.image_polygons, shapely.points(flat[near]))
            )
        return d.reshape(p.shape[:-1])

    def distance_on_grid(
        self, xs: NDArray[np.float64], ys: NDArray[np.float64], *, max_distance: float
    ) -> NDArray[np.float64]:
        """Return :meth:`distance` at the grid points ``(xs[c], ys[r])``, shape ``(rows, cols)``.

        Same contract as :meth:`distance` with ``max_distance``, but each obstacle only touches
        the block of grid points within ``max_distance`` of its bounding box, so large grids cost
        in proportion to the obstacles' neighbourhoods rather than the whole map.
        """
        d = np.full((ys.size, xs.size), np.inf)

        def block(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> tuple[slice, slice]:
            c0, c1 = np.searchsorted(xs, [lo[0] - max_distance, hi[0] + max_distance])
            r0, r1 = np.searchsorted(ys, [lo[1] - max_distance, hi[1] + max_distance], "right")
            return slice(int(r0), int(r1)), slice(int(c0), int(c1))

        def points(rs: slice, cs: slice) -> NDArray[np.float64]:
            x, y = np.meshgrid(xs[cs], ys[rs])
            return np.stack([x.ravel(), y.ravel()], axis=1)

        for center, radius in zip(self.centers, self.radii, strict=True):
            rs, cs = block(center - radius, center + radius)
            x, y = np.meshgrid(xs[cs] - center[0], ys[rs] - center[1])
            d[rs, cs] = np.minimum(d[rs, cs], np.maximum(np.hypot(x, y) - radius, 0.0))
        for verts in self.shape_vertices:
            rs, cs = block(verts.min(axis=0), verts.max(axis=0))
            sub = d[rs, cs]
            d[rs, cs] = np.minimum(sub, _polygon_distance(points(rs, cs), verts).reshape(sub.shape))
        if self.image_polygons is not None:
            b = self.image_polygons.bounds
            rs, cs = block(np.array(b[:2]), np.array(b[2:]))
            sub = d[rs, cs]
            dist = shapely.distance(self.image_polygons, shapely.points(points(rs, cs)))
            d[rs, cs] = np.minimum(sub, np.asarray(dist).reshape(sub.shape))
        return d

    def segment_distance(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
        """Return the smallest distance to the obstacles along each segment ``[a_k, b_k]`` [m].

        Parameters
        ----------
        a, b : (N, 2) array_like
            Segment end points [m].

        Returns
        -------
        (N,) ndarray
        """
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        d = np.full(a.shape[0], np.inf)
        if self.radii.size:
            dc = (
                point_segment_distance(self.centers[None, :, :], a[:, None, :], b[:, None, :])
                - self.radii[None, :]
            )
            d = np.minimum(d, np.maximum(dc, 0.0).min(axis=1))
        if self.polygons is not None and a.shape[0]:
            lines = shapely.linestrings(np.stack([a, b], axis=1))
            d = np.minimum(d, shapely.distance(self.polygons, lines))
        return d

    def polyline_distance(self, points: ArrayLike) -> float:
        """Return the smallest distance to the obstacles along a polyline ``(N, 2)`` [m]."""
        p = np.asarray(points, dtype=float)
        if p.shape[0] < 2:
            return float(self.distance(p).min()) if p.size else float("inf")
        return float(self.segment_distance(p[:-1], p[1:]).min())
