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

import functools
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.prisms import Prism, PrismKind, circle_prism, polygon_prism, rectangle_prism
from scara.robot import MOVING_BODIES, ArmBodies, Body, Scara, ScaraError

if TYPE_CHECKING:
    from scara.distance_kernel import PackedPrisms

__all__ = [
    "MOVING_BODIES",
    "ArmBodies",
    "Body",
    "Prism",
    "PrismKind",
    "base_clearance",
    "base_touches",
    "body_distances",
    "body_rows",
    "check_base_clear",
    "circle_prism",
    "clearance",
    "clearance_bounds",
    "lipschitz_bounds",
    "packed_prisms",
    "polygon_prism",
    "rectangle_prism",
]

FloatArray = NDArray[np.float64]

#: :func:`check_base_clear` needs exact distances only where a prism may touch the column.
_TOUCH_M = 1e-9


def _point_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance from points ``p`` to segments ``[a, b]``; all ``(..., 2)``, broadcast."""
    # By components: this is the innermost loop of every distance (no (..., 2) temporaries).
    ax, ay = a[..., 0], a[..., 1]
    abx, aby = b[..., 0] - ax, b[..., 1] - ay
    apx, apy = p[..., 0] - ax, p[..., 1] - ay
    den = abx * abx + aby * aby
    t = apx * abx + apy * aby
    t = np.where(den > 0, np.clip(t / np.where(den > 0, den, 1.0), 0.0, 1.0), 0.0)
    return np.asarray(np.hypot(apx - t * abx, apy - t * aby), dtype=float)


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


def _solid_distance(
    sd_xy: FloatArray, z_bottom: FloatArray, height: float | FloatArray
) -> FloatArray:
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


def body_distances(
    robot: Scara, q: ArrayLike, prisms: Sequence[Prism], *, exact_below_m: float = np.inf
) -> dict[str, FloatArray]:
    """Return the signed distance between each moving body and each prism.

    Parameters
    ----------
    robot : Scara
        Link lengths and :attr:`Scara.bodies`.
    q : (N, 3) or (3,) array_like
        ``[theta1, theta2, d3]`` [rad, rad, m]; joint limits are not checked.
    prisms : sequence of Prism
    exact_below_m : float
        Where a prism's bounding disk (:func:`clearance_bounds`) is at least this far from a
        body, the value is that lower bound instead of the exact distance; default: exact
        everywhere. With many prisms and a small ``exact_below_m`` (a margin), only the few
        near prisms cost an exact distance.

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
    bounded = bool(np.isfinite(exact_below_m)) and len(prisms) > 0
    disks = _disks(prisms) if bounded else None
    for name, (a, b, r, zb) in _footprints(robot, q2).items():
        if disks is None:
            cols = [_solid_distance(_segment_prism_xy(a, b, p) - r, zb, p.height_m) for p in prisms]
            d = np.stack(cols, axis=1) if cols else np.zeros((q2.shape[0], 0))
        else:
            d = _disk_distances(a, b, r, zb, disks)
            for k in np.nonzero(np.any(d < exact_below_m, axis=0))[0].tolist():
                prism = prisms[k]
                if prism.kind is not PrismKind.CIRCLE:  # a circle's disk is exact already
                    sd = _segment_prism_xy(a, b, prism) - r
                    d[:, k] = _solid_distance(sd, zb, prism.height_m)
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


@functools.lru_cache(maxsize=4096)
def _bounding_circle(prism: Prism) -> tuple[FloatArray, float]:
    """A disk that holds the prism's footprint: centre ``(2,)`` and radius [m]."""
    if prism.kind is PrismKind.CIRCLE:
        return np.asarray(prism.center_m, dtype=float), prism.radius_m
    v = prism.vertices()
    c = 0.5 * (v.min(axis=0) + v.max(axis=0))
    return c, float(np.max(np.hypot(*(v - c).T)))


def _disks(prisms: Sequence[Prism]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The prisms' bounding disks and heights: centres ``(M, 2)``, radii and tops ``(M,)``."""
    circle, rectangle = PrismKind.CIRCLE, PrismKind.RECTANGLE
    centers = np.array([p.center_m for p in prisms], dtype=float).reshape(-1, 2)
    radii = np.array(
        [
            p.radius_m if p.kind is circle else 0.5 * math.hypot(*p.size_m)  # circumcircle
            for p in prisms
        ],
        dtype=float,
    )
    for k, prism in enumerate(prisms):
        if prism.kind is not circle and prism.kind is not rectangle:
            centers[k], radii[k] = _bounding_circle(prism)
    return centers, radii, np.array([p.height_m for p in prisms], dtype=float)


def _disk_distances(
    a: FloatArray,
    b: FloatArray,
    r: float,
    zb: FloatArray,
    disks: tuple[FloatArray, FloatArray, FloatArray],
) -> FloatArray:
    """Lower bounds ``(N, M)`` on one body's distances to the prisms of ``disks`` (exact for
    circles): the body's segments ``[a, b]`` ``(N, 2)``, radius ``r``, bottoms ``zb``."""
    centers, radii, heights = disks
    low_xy = _point_segment(centers[None, :, :], a[:, None, :], b[:, None, :]) - radii - r
    return _solid_distance(low_xy, zb[:, None], heights[None, :])


def clearance_bounds(
    robot: Scara,
    q: ArrayLike,
    prisms: Sequence[Prism],
    *,
    exact_below_m: float,
    which: Mapping[str, Sequence[int]] | None = None,
) -> dict[str, FloatArray]:
    """Per body, a lower bound on its distance to the nearest prism that is exact wherever it
    is below ``exact_below_m``, ``(N,)`` each [m].

    Each prism is first bounded by a disk that holds its footprint (the distance to the disk
    is a lower bound on the distance to the prism); the exact distance (:func:`body_distances`)
    is computed only for the configurations where that bound is below ``exact_below_m`` (a
    circle's disk is its footprint: there the bound is the exact distance already). The loop is
    compiled (:mod:`scara.distance_kernel`), the same arithmetic as :func:`body_distances`'.
    ``which`` limits each body to some prisms (indices; default all; ``+inf`` with none) and
    leaves out the bodies it does not name.
    """
    # Imported here: numba's import costs a third of a second that the plane never needs.
    from scara.distance_kernel import arm_bounds

    q2, _ = _configurations(q)
    mask = np.zeros((len(MOVING_BODIES), len(prisms)), dtype=bool)
    for row, name in enumerate(MOVING_BODIES):
        if which is None:
            mask[row] = True
        elif name in which:
            mask[row, list(which[name])] = True
    bounds = arm_bounds(
        q2,
        (robot.l1_m, robot.l2_m),
        body_rows(robot),
        mask,
        exact_below_m,
        packed_prisms(tuple(prisms)),
    )
    return {
        name: bounds[:, row]
        for row, name in enumerate(MOVING_BODIES)
        if which is None or name in which
    }


def body_rows(robot: Scara) -> FloatArray:
    """Per moving body, its radius and bottom [m] (the quill's at ``d3 = 0``), ``(3, 2)``."""
    bodies = robot.bodies
    return np.array(
        [
            [bodies.link1.radius_m, bodies.link1.z_range_m[0]],
            [bodies.link2.radius_m, bodies.link2.z_range_m[0]],
            [bodies.quill.radius_m, bodies.tip_height_m],
        ]
    )


@functools.lru_cache(maxsize=256)
def packed_prisms(prisms: tuple[Prism, ...]) -> PackedPrisms:
    """The prisms with their bounding disks as the compiled loop reads them, made once."""
    from scara.distance_kernel import PackedPrisms

    return PackedPrisms(prisms, [_bounding_circle(p) for p in prisms])


def base_clearance(
    robot: Scara, prisms: Sequence[Prism], *, exact_below_m: float = np.inf
) -> FloatArray:
    """Return the signed distance between the fixed base column and each prism, ``(M,)`` [m].

    The column (:attr:`ArmBodies.base`) stands on the table like the prisms, so the value is the
    plan-view signed distance (negative: overlap; its depth capped by the prism's height).
    ``exact_below_m`` as in :func:`body_distances`: a prism whose bounding disk is at least that
    far gets the disk's distance, a lower bound.
    """
    if not prisms:
        return np.zeros(0)
    base = robot.bodies.base
    origin = np.zeros((1, 2))
    zb = np.full(1, base.z_range_m[0])
    d = _disk_distances(origin, origin, base.radius_m, zb, _disks(prisms))[0]
    for k in np.nonzero(d < exact_below_m)[0].tolist():
        if prisms[k].kind is not PrismKind.CIRCLE:
            sd = _segment_prism_xy(origin, origin, prisms[k]) - base.radius_m
            d[k] = _solid_distance(sd, zb, prisms[k].height_m)[0]
    return np.asarray(d, dtype=float)


def base_touches(robot: Scara, prisms: Sequence[Prism]) -> list[tuple[int, float]]:
    """The prisms that touch or overlap the fixed base column: ``(index, signed distance)``."""
    d = base_clearance(robot, prisms, exact_below_m=_TOUCH_M)
    return [(int(k), float(d[k])) for k in np.nonzero(d <= 0.0)[0]]


def check_base_clear(robot: Scara, prisms: Sequence[Prism]) -> None:
    """Raise :class:`ScaraError` naming the first prism that touches or overlaps the base column.

    Such an obstacle is bad input: the arm could never be collision-free.
    """
    for i, d in base_touches(robot, prisms)[:1]:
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
