"""Exact distances between the arm's bodies and vertical-prism obstacles (version 2).

Every body of the arm (:class:`~scara.robot.ArmBodies`) is a vertical extrusion
``B = F x [zb, zt]`` of a convex plan-view footprint ``F``: the points within ``r`` of a segment
(a stadium; a disk when the segment is a point). Every obstacle is a vertical prism
``O = P x [0, h]`` standing on the table. Both are products of a plan-view set and an interval,
so the Euclidean distance splits exactly::

    dist(B, O) = sqrt(dxy^2 + dz^2),   dxy = max(0, dist(F, P)),   dz = max(0, zb - h)

(``dz`` compares the body's bottom with the prism's top; bodies never reach below the table, so
``zt > 0`` and the top never matters). The plan-view distance is ``dist(F, P) = sd(S, P) - r``,
with ``S`` the footprint's segment and ``sd`` the signed distance between ``S`` and ``P``:

- circle ``P`` (centre ``c``, radius ``R``): ``sd = dist(c, S) - R``;
- convex polygon ``P``: when ``S`` and ``P`` are disjoint, ``sd`` is the smallest of the
  point-segment distances between the endpoints of ``S`` and the edges of ``P`` and between the
  vertices of ``P`` and ``S`` (exact for disjoint segments in the plane); otherwise ``sd`` is
  minus the penetration depth, the smallest overlap of the projections of ``S`` and ``P`` on the
  separating-axis candidates (the edge normals of ``P`` and the normal of ``S``), which is exact
  for convex polygons. Offsetting ``S`` by ``r`` offsets the Minkowski difference by ``r``, so
  ``sd(S, P) - r`` is the footprints' signed distance in every case.

No sampling is involved; everything is vectorised over configurations with numpy.

**Signed distance.** When the footprints overlap (``dist(F, P) <= 0``) and ``zb <= h`` the
solids touch or penetrate, and the value returned is ``max(dist(F, P), zb - h)``: minus the
shortest translation that separates them horizontally or upwards. The downward escape (by
``zt``, through the table) is left out: no body can move there, and it would make the value depend
on the body's top. Drake's signed distance, which does count it, agrees whenever the
downward escape is not the shortest.

**Non-convex polygons** are cut once into triangles (a constrained Delaunay triangulation,
:attr:`Prism.convex_pieces`); the distance to the prism is the minimum over its pieces. That is
exact whenever the result is >= 0 (the distance to a union is the minimum of the distances), and
its sign is always right; when negative its magnitude is the deepest penetration into any one
piece, a lower bound on the translation that clears the whole polygon.

**Speed bound.** :func:`lipschitz_bounds` gives, per body, ``L = (L1, L2, L3)``: no point of the
body moves faster than ``L1`` m per rad of theta1, ``L2`` m per rad of theta2 and ``L3`` m per m of
d3. Along a straight joint-space segment from ``q`` to ``q'`` every point moves at most
``L . |q' - q|``, so every distance (and clearance) returned here changes by at most that much.
"""

from __future__ import annotations

import enum
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.robot import MOVING_BODIES, ArmBodies, Body, Scara, ScaraError

__all__ = [
    "MOVING_BODIES",
    "ArmBodies",
    "Body",
    "Prism",
    "PrismKind",
    "base_clearance",
    "body_distances",
    "check_base_clear",
    "circle_prism",
    "clearance",
    "lipschitz_bounds",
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
        ``tpp.scenario.Rectangle.vertices``). A polygon's are its vertices as given.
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
    edge = np.hypot(*(np.roll(verts, -1, axis=0) - verts).T)
    if np.any(edge == 0):
        i = int(np.argmin(edge))
        raise ScaraError(f"{label}: vertices_m[{i}] repeats the next vertex")
    if _area(verts) == 0:
        raise ScaraError(f"{label}: vertices_m enclose zero area")
    # A vertex whose two edges fold back onto each other is a zero-width spike: self-overlapping
    # in exact arithmetic, though rounding may hide it from the validity test below.
    before = verts - np.roll(verts, 1, axis=0)
    after = np.roll(verts, -1, axis=0) - verts
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    dot = np.sum(before * after, axis=1)
    spike = (np.abs(cross) <= 1e-9 * edge * np.roll(edge, 1)) & (dot < 0)
    if np.any(spike):
        i = int(np.argmax(spike))
        raise ScaraError(f"{label}: vertices_m[{i}] is the tip of a zero-width spike")
    import shapely

    reason = shapely.is_valid_reason(shapely.Polygon(verts))
    if reason != "Valid Geometry":
        raise ScaraError(f"{label}: vertices_m must form a simple polygon ({reason})")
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


def _point_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance from points ``p`` to segments ``[a, b]``; all ``(..., 2)``, broadcast."""
    ab = b - a
    ap = p - a
    den = np.sum(ab * ab, axis=-1)
    safe = np.where(den > 0, den, 1.0)
    t = np.where(den > 0, np.clip(np.sum(ap * ab, axis=-1) / safe, 0.0, 1.0), 0.0)
    d = ap - t[..., None] * ab
    return np.asarray(np.hypot(d[..., 0], d[..., 1]), dtype=float)


def _segment_convex(a: FloatArray, b: FloatArray, poly: FloatArray) -> FloatArray:
    """Signed distance between segments ``[a, b]`` ``(N, 2)`` and a convex CCW polygon ``(K, 2)``.

    Returns ``(N,)``: the distance when disjoint, minus the penetration depth otherwise.
    """
    nxt = np.roll(poly, -1, axis=0)
    edge = nxt - poly
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / np.hypot(*edge.T)[:, None]
    proj = poly @ normal.T  # (K vertices, K normals)
    pmin, pmax = proj.min(axis=0), proj.max(axis=0)
    sa, sb = a @ normal.T, b @ normal.T  # (N, K)
    overlap = np.minimum(np.maximum(sa, sb) - pmin, pmax - np.minimum(sa, sb))
    pen = overlap.min(axis=1)
    ab = b - a
    length = np.hypot(ab[:, 0], ab[:, 1])
    long = length > 0
    u = np.stack([-ab[:, 1], ab[:, 0]], axis=1) / np.where(long, length, 1.0)[:, None]
    c = np.sum(u * a, axis=1)
    pu = u @ poly.T  # (N, K)
    overlap_u = np.minimum(c - pu.min(axis=1), pu.max(axis=1) - c)
    pen = np.where(long, np.minimum(pen, overlap_u), pen)
    # Disjoint: the closest pair involves an endpoint of one segment and an edge of the other.
    an, bn = a[:, None, :], b[:, None, :]
    dist = np.minimum(_point_segment(an, poly, nxt), _point_segment(bn, poly, nxt))
    dist = np.minimum(dist, _point_segment(poly[None, :, :], an, bn))
    return np.where(pen > 0, -pen, dist.min(axis=1))


def _segment_prism_xy(a: FloatArray, b: FloatArray, prism: Prism) -> FloatArray:
    """Plan-view signed distance between segments ``[a, b]`` and a prism's footprint, ``(N,)``."""
    if prism.kind is PrismKind.CIRCLE:
        c = np.asarray(prism.center_m)
        return _point_segment(c, a, b) - prism.radius_m
    out = np.full(a.shape[0], np.inf)
    for piece in prism.convex_pieces:
        out = np.minimum(out, _segment_convex(a, b, piece))
    return out


def _solid_distance(sd_xy: FloatArray, z_bottom: FloatArray, height: float) -> FloatArray:
    """Combine the plan-view signed distance and the heights into the solids' signed distance."""
    dz = z_bottom - height
    apart = (sd_xy > 0) | (dz > 0)
    gap = np.hypot(np.maximum(sd_xy, 0.0), np.maximum(dz, 0.0))
    return np.where(apart, gap, np.maximum(sd_xy, dz))


def _footprints(
    robot: Scara, q: FloatArray
) -> dict[str, tuple[FloatArray, FloatArray, float, FloatArray]]:
    """Per moving body: segment ends ``a``, ``b`` ``(N, 2)``, radius [m], bottom ``(N,)`` [m]."""
    l1, l2 = robot.l1_m, robot.l2_m
    t1, t12 = q[:, 0], q[:, 0] + q[:, 1]
    joint1 = np.zeros((q.shape[0], 2))
    joint2 = np.stack([l1 * np.cos(t1), l1 * np.sin(t1)], axis=1)
    tip = joint2 + np.stack([l2 * np.cos(t12), l2 * np.sin(t12)], axis=1)
    bodies = robot.bodies
    ones = np.ones(q.shape[0])
    return {
        "link1": (joint1, joint2, bodies.link1.radius_m, bodies.link1.z_range_m[0] * ones),
        "link2": (joint2, tip, bodies.link2.radius_m, bodies.link2.z_range_m[0] * ones),
        "quill": (tip, tip, bodies.quill.radius_m, bodies.tip_height_m - q[:, 2]),
    }


def _configurations(q: ArrayLike) -> tuple[FloatArray, bool]:
    arr = np.asarray(q, dtype=float)
    single = arr.ndim == 1
    q2 = np.atleast_2d(arr)
    if q2.ndim != 2 or q2.shape[1] != 3:
        raise ValueError(f"q must have shape (3,) or (N, 3) [theta1, theta2, d3], got {arr.shape}")
    return q2, single


def body_distances(robot: Scara, q: ArrayLike, prisms: Sequence[Prism]) -> dict[str, FloatArray]:
    """Return the signed distance between each moving body and each prism.

    Parameters
    ----------
    robot : Scara
        Link lengths and :attr:`Scara.bodies`.
    q : (N, 3) or (3,) array_like
        ``[theta1, theta2, d3]`` [rad, rad, m]; joint limits are not checked.
    prisms : sequence of Prism

    Returns
    -------
    dict
        ``{"link1": D, "link2": D, "quill": D}`` with ``D`` of shape ``(N, M)`` (``(M,)`` for a
        single ``q``) [m]: the Euclidean distance between the solids when they are apart, and
        ``max(plan-view signed distance, zb - h) <= 0`` when they touch or penetrate (see the
        module docstring; non-convex polygons: minimum over their convex pieces).
    """
    q2, single = _configurations(q)
    out: dict[str, FloatArray] = {}
    for name, (a, b, r, zb) in _footprints(robot, q2).items():
        cols = [_solid_distance(_segment_prism_xy(a, b, p) - r, zb, p.height_m) for p in prisms]
        d = np.stack(cols, axis=1) if cols else np.zeros((q2.shape[0], 0))
        out[name] = d[0] if single else d
    return out


def clearance(robot: Scara, q: ArrayLike, prisms: Sequence[Prism]) -> dict[str, FloatArray]:
    """Return each moving body's signed distance to the nearest prism.

    Returns ``{"link1": d, "link2": d, "quill": d}``, each ``(N,)`` (shape ``()`` for a single
    ``q``) [m]; ``+inf`` when there are no prisms. See :func:`body_distances`.
    """
    return {
        name: np.min(d, axis=-1, initial=np.inf)
        for name, d in body_distances(robot, q, prisms).items()
    }


def base_clearance(robot: Scara, prisms: Sequence[Prism]) -> FloatArray:
    """Return the signed distance between the fixed base column and each prism, ``(M,)`` [m].

    The column (:attr:`ArmBodies.base`) stands on the table like the prisms, so the value is the
    plan-view signed distance (negative: overlap; its depth capped by the prism's height).
    """
    base = robot.bodies.base
    origin = np.zeros((1, 2))
    zb = np.full(1, base.z_range_m[0])
    return np.array(
        [
            _solid_distance(_segment_prism_xy(origin, origin, p) - base.radius_m, zb, p.height_m)[0]
            for p in prisms
        ],
        dtype=float,
    )


def check_base_clear(robot: Scara, prisms: Sequence[Prism]) -> None:
    """Raise :class:`ScaraError` naming the first prism that touches or overlaps the base column.

    Such an obstacle is bad input: the arm could never be collision-free.
    """
    for i, d in enumerate(base_clearance(robot, prisms)):
        if d <= 0:
            name = prisms[i].name
            which = f"prisms[{i}]" + ("" if name is None else f" ({name})")
            raise ScaraError(
                f"{which} touches the base column (signed distance {d:.6g} m, base radius "
                f"{robot.bodies.base.radius_m:.6g} m)"
            )


def lipschitz_bounds(robot: Scara) -> dict[str, FloatArray]:
    """Return how fast each moving body's points can move per unit of each joint.

    For body ``b``, ``L = [L1, L2, L3]`` bounds ``|dx/dtheta1|`` [m/rad], ``|dx/dtheta2|``
    [m/rad] and ``|dx/dd3|`` [m/m] over every point ``x`` of the body and every configuration:

    - theta1 turns every body about the joint-1 axis, so a point moves at its distance from that
      axis: at most ``l1 + r1`` for link 1 and ``l1 + l2 + r`` for link 2 and the quill;
    - theta2 turns link 2 and the quill about the joint-2 axis: at most ``l2 + r``; link 1 not;
    - d3 moves the quill's bottom (all that its distances depend on, see the module docstring)
      down by 1 m per m and nothing else.

    So between ``q`` and ``q'`` on a straight joint-space segment, every point of body ``b``
    moves at most ``L @ |q' - q|`` and every distance of :func:`body_distances` and
    :func:`clearance` for that body changes by at most that much.

    Returns
    -------
    dict
        ``{"link1": L, "link2": L, "quill": L}``, each ``(3,)``.
    """
    l1, l2 = robot.l1_m, robot.l2_m
    r1, r2, r3 = (b.radius_m for b in robot.bodies.moving())
    return {
        "link1": np.array([l1 + r1, 0.0, 0.0]),
        "link2": np.array([l1 + l2 + r2, l2 + r2, 0.0]),
        "quill": np.array([l1 + l2 + r3, l2 + r3, 1.0]),
    }
