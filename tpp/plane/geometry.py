"""Exact distances to the obstacles' true shapes.

Circles are handled analytically; rectangles, polygons and the map image's pixel squares are exact
polygons in shapely (GEOS). Nothing here depends on the raster resolution.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from tpp.problem.scenario import Circle, Polygon, Rectangle, Scenario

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


@dataclass(frozen=True)
class _Edges:
    """The edges of several simple polygons end to end, for batched exact distances.

    Arrays are columns ``(E, 1)``: the work runs over ``(E, N)`` arrays whose rows are long and
    contiguous (numpy is slow on a short inner axis).
    """

    ax: NDArray[np.float64]  # first end of each edge
    ay: NDArray[np.float64]
    ex: NDArray[np.float64]  # edge vector
    ey: NDArray[np.float64]
    inv_len2: NDArray[np.float64]  # 1 / |e|^2
    by: NDArray[np.float64]  # ay + ey
    slope: NDArray[np.float64]  # ex / ey (0 for horizontal edges)
    starts: NDArray[np.intp]  # (P,) index of each polygon's first edge

    @classmethod
    def of(cls, polygons: tuple[NDArray[np.float64], ...]) -> _Edges:
        a = np.vstack(polygons)
        sizes = np.array([v.shape[0] for v in polygons])
        starts = np.cumsum(sizes) - sizes
        following = np.arange(a.shape[0]) + 1
        following[starts + sizes - 1] = starts
        e = a[following] - a
        ey = e[:, 1:2]
        flat = ey == 0
        return cls(
            ax=a[:, 0:1].copy(),
            ay=a[:, 1:2].copy(),
            ex=e[:, 0:1].copy(),
            ey=ey.copy(),
            inv_len2=1.0 / np.einsum("ij,ij->i", e, e)[:, None],
            by=a[:, 1:2] + ey,
            slope=np.where(flat, 0.0, e[:, 0:1] / np.where(flat, 1.0, ey)),
            starts=starts,
        )

    def part(self, k: int) -> _Edges:
        """The edges of polygon ``k`` alone (views)."""
        lo = int(self.starts[k])
        hi = int(self.starts[k + 1]) if k + 1 < self.starts.size else self.ax.shape[0]
        rows = slice(lo, hi)
        return _Edges(
            ax=self.ax[rows],
            ay=self.ay[rows],
            ex=self.ex[rows],
            ey=self.ey[rows],
            inv_len2=self.inv_len2[rows],
            by=self.by[rows],
            slope=self.slope[rows],
            starts=np.zeros(1, dtype=np.intp),
        )

    def convex(self) -> bool:
        """Whether every polygon turns one way only at all its vertices."""
        ex, ey = self.ex[:, 0], self.ey[:, 0]
        sizes = np.diff(np.append(self.starts, ex.shape[0])).astype(np.intp)
        nxt = np.arange(ex.shape[0]) + 1
        nxt[np.asarray(self.starts + sizes - 1, dtype=np.intp)] = self.starts
        turn = ex * ey[nxt] - ey * ex[nxt]
        left = np.add.reduceat((turn > 0).astype(np.intp), self.starts)
        right = np.add.reduceat((turn < 0).astype(np.intp), self.starts)
        return bool(np.all((left == 0) | (right == 0)))

    def distances(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact distance from points ``(N, 2)`` to each polygon, 0 inside it, ``(P, N)``."""
        return self.distances_xy(p[:, 0], p[:, 1])

    def distances_xy(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        """As :meth:`distances` for points given as coordinate arrays ``(N,)``."""
        rx, ry = x - self.ax, y - self.ay  # (E, N)
        t = (rx * self.ex + ry * self.ey) * self.inv_len2
        np.clip(t, 0.0, 1.0, out=t)
        dx, dy = rx - t * self.ex, ry - t * self.ey
        dx *= dx
        dy *= dy
        dx += dy
        # Even-odd rule: does the ray to +x cross an odd number of a polygon's edges?
        hit = (self.ay > y) != (self.by > y)
        hit &= rx < ry * self.slope
        if self.starts.size == 1:  # one polygon: plain reductions are much cheaper
            d2 = dx.min(axis=0, keepdims=True)
            inside = np.logical_xor.reduce(hit, axis=0, keepdims=True)
        else:
            d2 = np.minimum.reduceat(dx, self.starts, axis=0)
            inside = np.logical_xor.reduceat(hit, self.starts, axis=0)
        d2[inside] = 0.0
        return np.sqrt(d2, out=d2)


#: Above this many points, distances are taken obstacle by obstacle (bounded memory).
_BATCH_POINTS = 4096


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
    parts : (P,) ndarray of shapely Polygon
        The polygonal obstacles one by one (rectangles, polygons, then the map image's pieces).
    shape_vertices : tuple of (K, 2) ndarray
        The vertices of the rectangles and polygons [m].
    image_polygons : shapely geometry or None
        The map image's dark pixels as polygons, or None.
    """

    centers: NDArray[np.float64]
    radii: NDArray[np.float64]
    parts: NDArray[np.object_]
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
        parts = np.array([shapely.Polygon(v) for v in verts] + image, dtype=object)
        image_geom = shapely.union_all(image) if image else None
        if image_geom is not None:
            shapely.prepare(image_geom)
        return cls(
            centers=np.array([c.center for c in circles], dtype=float).reshape(-1, 2),
            radii=np.array([c.radius_m for c in circles], dtype=float),
            parts=parts,
            shape_vertices=verts,
            image_polygons=image_geom,
        )

    @functools.cached_property
    def polygons(self) -> Any:
        """Union of the polygonal obstacles (rectangles, polygons, image pixels), or None."""
        if self.parts.size == 0:
            return None
        union = shapely.union_all(self.parts)
        shapely.prepare(union)
        return union

    @functools.cached_property
    def _cx(self) -> NDArray[np.float64]:
        return self.centers[:, 0:1].copy()

    @functools.cached_property
    def _cy(self) -> NDArray[np.float64]:
        return self.centers[:, 1:2].copy()

    @functools.cached_property
    def _r(self) -> NDArray[np.float64]:
        return self.radii[:, None].copy()

    @functools.cached_property
    def _polygon_edges(self) -> tuple[_Edges, ...]:
        edges = self._edges
        return () if edges is None else tuple(edges.part(k) for k in range(edges.starts.size))

    @functools.cached_property
    def _edges(self) -> _Edges | None:
        return _Edges.of(self.shape_vertices) if self.shape_vertices else None

    def shape_distances(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance from points ``(N, 2)`` to each circle, then each polygon, ``(C + P, N)`` [m].

        The map image's pixels are not included.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        dc = np.hypot(p[:, 0] - self._cx, p[:, 1] - self._cy)
        parts = [np.maximum(dc - self._r, 0.0)]
        if self._edges is not None:
            parts.append(self._edges.distances(p))
        return np.vstack(parts)

    def self_necks(self, margin_m: float) -> bool:
        """Whether an obstacle grown by ``margin_m`` may pinch the free space on its own.

        Only a non-convex shape can: one whose grown shape does not cover its convex hull (a
        pocket deeper than the margin), or the map image. The test uses shapely's polygonal
        buffer, a hair smaller than the true one, so it errs toward True.
        """
        if self.image_polygons is not None:
            return True
        if self._edges is None or self._edges.convex():
            return False
        for v in self.shape_vertices:
            poly = shapely.Polygon(v)
            if not poly.buffer(margin_m).covers(poly.convex_hull):
                return True
        return False

    @property
    def empty(self) -> bool:
        """True when there is no obstacle at all."""
        return self.radii.size == 0 and self.parts.size == 0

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
        if flat.shape[0] <= _BATCH_POINTS:
            if self.radii.size:
                dc = np.hypot(flat[:, 0] - self._cx, flat[:, 1] - self._cy)
                d = np.maximum(dc - self._r, 0.0).min(axis=0)
            if self._edges is not None:
                d = np.minimum(d, self._edges.distances(flat).min(axis=0))
        else:
            for center, radius in zip(self.centers, self.radii, strict=True):
                near = _near_box(flat, center - radius, center + radius, max_distance)
                q = flat[near]
                dc = np.hypot(q[:, 0] - center[0], q[:, 1] - center[1]) - radius
                d[near] = np.minimum(d[near], np.maximum(dc, 0.0))
            for verts, edges in zip(self.shape_vertices, self._polygon_edges, strict=True):
                near = _near_box(flat, verts.min(axis=0), verts.max(axis=0), max_distance)
                d[near] = np.minimum(d[near], edges.distances(flat[near])[0])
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
        return self.two_nearest_on_grid(xs, ys, max_distance=max_distance)[0]

    def two_nearest_on_grid(
        self, xs: NDArray[np.float64], ys: NDArray[np.float64], *, max_distance: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Distances to the nearest and to the second nearest obstacle on the grid points.

        As :meth:`distance_on_grid`; each shape counts once (the map image counts as one).
        """
        d = np.full((ys.size, xs.size), np.inf)
        d2 = np.full((ys.size, xs.size), np.inf)

        def block(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> tuple[slice, slice]:
            c0, c1 = np.searchsorted(xs, [lo[0] - max_distance, hi[0] + max_distance])
            r0, r1 = np.searchsorted(ys, [lo[1] - max_distance, hi[1] + max_distance], "right")
            return slice(int(r0), int(r1)), slice(int(c0), int(c1))

        def points(rs: slice, cs: slice) -> NDArray[np.float64]:
            x, y = np.meshgrid(xs[cs], ys[rs])
            return np.stack([x.ravel(), y.ravel()], axis=1)

        def coordinates(rs: slice, cs: slice) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            x, y = xs[cs], ys[rs]
            return np.tile(x, y.size), np.repeat(y, x.size)

        def add(rs: slice, cs: slice, new: NDArray[np.float64]) -> None:
            near = d[rs, cs]
            d2[rs, cs] = np.minimum(d2[rs, cs], np.maximum(near, new))
            d[rs, cs] = np.minimum(near, new)

        for center, radius in zip(self.centers, self.radii, strict=True):
            rs, cs = block(center - radius, center + radius)
            r = np.hypot(xs[cs] - center[0], (ys[rs] - center[1])[:, None])
            add(rs, cs, np.maximum(r - radius, 0.0))
        for verts, edges in zip(self.shape_vertices, self._polygon_edges, strict=True):
            rs, cs = block(verts.min(axis=0), verts.max(axis=0))
            shape = d[rs, cs].shape
            add(rs, cs, edges.distances_xy(*coordinates(rs, cs))[0].reshape(shape))
        if self.image_polygons is not None:
            b = self.image_polygons.bounds
            rs, cs = block(np.array(b[:2]), np.array(b[2:]))
            shape = d[rs, cs].shape
            dist = shapely.distance(self.image_polygons, shapely.points(points(rs, cs)))
            add(rs, cs, np.asarray(dist).reshape(shape))
        return d, d2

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
        if a.shape[0]:
            d = np.minimum(d, self.polygon_segment_distance(a, b))
        return d

    def polygon_segment_distance(
        self, a: NDArray[np.float64], b: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Smallest distance to the polygonal obstacles (not circles) along ``[a_k, b_k]`` [m]."""
        if self.polygons is None:
            return np.full(a.shape[0], np.inf)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        d = np.asarray(shapely.distance(self.polygons, lines), dtype=float)
        return d

    def polyline_distance(self, points: ArrayLike) -> float:
        """Return the smallest distance to the obstacles along a polyline ``(N, 2)`` [m]."""
        p = np.asarray(points, dtype=float)
        if p.shape[0] < 2:
            return float(self.distance(p).min()) if p.size else float("inf")
        return float(self.segment_distance(p[:-1], p[1:]).min())
