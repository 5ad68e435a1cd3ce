"""A chain of free disks around the planner's path: the region the refined motion must stay in.

Each disk is made for a point ``c`` of the (densified) path, with radius

    r(c) = min(clearance(c) - safety_margin, distance to the map edge,
               r_max - |c|, |c| - r_min) - epsilon

so every point of every disk is at least ``safety_margin + epsilon`` from the obstacles' true
shapes (the distance is 1-Lipschitz), ``epsilon`` inside the map rectangle and inside the reachable
annulus. Consecutive disks overlap: their centres are at most ``overlap`` (default 1.4) times the
smaller radius apart, so the segment between the centres lies in the union with a depth of at
least ``(1 - overlap / 2)`` times the smaller radius. Every vertex of the path gets a disk, and
where the disks are centred on the path, the path between two consecutive centres is the segment
between them, hence covered. Any curve inside the chain is collision-free; one that visits the
disks in order is homotopic to the path (the chain stays within ``path_tolerance_m``, a quarter
of the margin by default, of the path, so no obstacle fits between them).

Where the path comes close to the margin (a taut, shortcut path touches it at the obstacles'
corners), a disk centred on the path would shrink to nothing. There the centre is pushed along the
gradient of ``r`` away from the nearest limit, to the largest disk on that ray (up to
``push_radius_m``, tried on a fine ladder of distances) that still holds the path point, so that
in a narrow passage the disks fill its width and neighbours overlap; and the chain is refined
until the path midway between two disks' points is within ``path_tolerance_m`` of one of them:
the chain then runs beside the path's contact points. Finally disks made redundant by their
neighbours are dropped (the same rules hold for the thinned chain), so that the refinement gets
few, large steps. The joint-angle limits (the theta1 wedge behind the base) are not part of
``r``; the refinement enforces them in joint space.

A corridor with a disk below ``min_radius_m`` somewhere is returned with
``status = CorridorStatus.TOO_THIN`` (and where), not raised.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.corridor import CorridorStatus
from scara import Scara
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario

__all__ = ["CorridorStatus", "DiskCorridor", "build_corridor"]

#: Finite-difference step for the gradient of the radius function [m].
_GRAD_STEP_M = 1e-6
#: Shortest path interval that is still subdivided to make two disks overlap [m].
_MIN_INTERVAL_M = 1e-4
#: Number of push distances tried for a disk pushed off the path.
_PUSH_STEPS = 64


@dataclass(frozen=True)
class DiskCorridor:
    """A chain of disks of the tool point in free space, in path order (a
    :class:`~optimization.core.corridor.Corridor`).

    Attributes
    ----------
    centers : (K, 2) ndarray
        Disk centres ``(x, y)`` [m].
    radii : (K,) ndarray
        Disk radii [m] (already reduced by ``epsilon_m``).
    path_params_m : (K,) ndarray, optional
        Arc length along the input path of the point each disk was made for [m], increasing
        (default: along the centres).
    path_points : (K, 2) ndarray, optional
        That path point [m] (equal to the centre unless the disk was pushed off the path;
        default: the centres).
    epsilon_m : float, optional
        Extra clearance subtracted from every radius [m] (default 0).
    status : CorridorStatus
    detail : str
        Where and why the corridor is too thin; empty when OK.
    """

    centers: NDArray[np.float64]
    radii: NDArray[np.float64]
    path_params_m: NDArray[np.float64] | None = None
    path_points: NDArray[np.float64] | None = None
    epsilon_m: float = 0.0
    status: CorridorStatus = CorridorStatus.OK
    detail: str = ""

    def __post_init__(self) -> None:
        centers = np.asarray(self.centers, dtype=float).reshape(-1, 2)
        radii = np.asarray(self.radii, dtype=float).reshape(-1)
        if radii.shape[0] != centers.shape[0]:
            raise ValueError(f"{centers.shape[0]} centres but {radii.shape[0]} radii")
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "radii", radii)
        if self.path_points is None:
            object.__setattr__(self, "path_points", centers.copy())
        if self.path_params_m is None:
            steps = np.linalg.norm(np.diff(centers, axis=0), axis=1)
            object.__setattr__(self, "path_params_m", np.concatenate([[0.0], np.cumsum(steps)]))

    @property
    def ok(self) -> bool:
        """True when the chain is usable."""
        return self.status is CorridorStatus.OK

    @property
    def num_disks(self) -> int:
        """Number of disks ``K``."""
        return int(self.radii.shape[0])

    @property
    def num_regions(self) -> int:
        """The regions of the chain: its disks."""
        return self.num_disks

    @property
    def min_radius_m(self) -> float:
        """Smallest disk radius [m] (``-inf`` for an empty chain)."""
        return float(self.radii.min()) if self.radii.size else -math.inf

    def depth(self, points: ArrayLike) -> NDArray[np.float64]:
        """Return how deep each point lies inside the union of disks [m] (negative outside).

        Parameters
        ----------
        points : (..., 2) array_like
            ``(x, y)`` [m].

        Returns
        -------
        (...) ndarray
            ``max_k (r_k - |p - c_k|)``; 1-Lipschitz in ``p``.
        """
        p = np.asarray(points, dtype=float)
        flat = p.reshape(-1, 2)
        out = np.full(flat.shape[0], -np.inf)
        for start in range(0, self.num_disks, 64):
            c = self.centers[start : start + 64]
            r = self.radii[start : start + 64]
            d = np.hypot(flat[:, None, 0] - c[None, :, 0], flat[:, None, 1] - c[None, :, 1])
            out = np.maximum(out, (r[None, :] - d).max(axis=1))
        return out.reshape(p.shape[:-1])

    def contains(self, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Return whether each point lies in the union of disks grown by ``tol`` [m]."""
        return np.asarray(self.depth(points) >= -tol)

    def region_of(self, points: ArrayLike) -> NDArray[np.intp]:
        """Return the index of the disk each point lies deepest in, or -1 outside all disks.

        Parameters
        ----------
        points : (..., 2) array_like

        Returns
        -------
        (...) ndarray of int
        """
        p = np.asarray(points, dtype=float)
        flat = p.reshape(-1, 2)
        d = np.hypot(
            flat[:, None, 0] - self.centers[None, :, 0], flat[:, None, 1] - self.centers[None, :, 1]
        )
        slack = self.radii[None, :] - d
        idx = np.argmax(slack, axis=1)
        best = slack[np.arange(flat.shape[0]), idx]
        return np.where(best >= 0.0, idx, -1).reshape(p.shape[:-1])

    def centre_polyline(self, start: ArrayLike, goal: ArrayLike) -> NDArray[np.float64]:
        """Return ``start``, the disk centres in order and ``goal``, without repeated points.

        The segment between two consecutive centres lies inside the chain (see the module notes),
        so this polyline is a collision-free route through the corridor.

        Returns
        -------
        (M, 2) ndarray [m]
        """
        pts = np.vstack([np.asarray(start, dtype=float), self.centers, np.asarray(goal, float)])
        keep = np.ones(pts.shape[0], dtype=bool)
        keep[1:] = np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-12
        return np.asarray(pts[keep])


class _RadiusField:
    """The radius function ``r(c)`` of the module notes, vectorised over points."""

    def __init__(
        self, scenario: Scenario, field: ObstacleField, robot: Scara, epsilon_m: float
    ) -> None:
        self.margin = scenario.safety_margin_m
        self.lo = np.asarray(scenario.map.origin, dtype=float)
        self.hi = self.lo + np.asarray(scenario.map.size, dtype=float)
        self.field = field
        self.r_min = robot.r_min_m
        self.r_max = robot.r_max_m
        self.eps = epsilon_m

    def __call__(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        p = np.atleast_2d(points)
        obstacle = self.field.distance(p) - self.margin
        rect = np.minimum(p - self.lo, self.hi - p).min(axis=1)
        rho = np.hypot(p[:, 0], p[:, 1])
        annulus = np.minimum(self.r_max - rho, rho - self.r_min)
        return np.asarray(np.minimum(np.minimum(obstacle, rect), annulus) - self.eps)

    def gradient(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        h = _GRAD_STEP_M
        n = points.shape[0]
        dx, dy = np.array([h, 0.0]), np.array([0.0, h])
        probes = np.concatenate([points + dx, points - dx, points + dy, points - dy])
        v = self(probes)
        g = np.stack([v[:n] - v[n : 2 * n], v[2 * n : 3 * n] - v[3 * n :]], axis=1) / (2 * h)
        return np.asarray(g)


def _disks(
    rf: _RadiusField, points: NDArray[np.float64], push_radius_m: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centres and radii of the disks made for ``points`` (pushed where they are small)."""
    centers = points.copy()
    radii = rf(points)
    small = np.nonzero(radii < push_radius_m)[0]
    if small.size == 0:
        return centers, radii
    grad = rf.gradient(points[small])
    norm = np.linalg.norm(grad, axis=1)
    # Candidate push distances, as fractions of ``push_radius - base``: a fine uniform ladder
    # (a halving search jumped between 1.25 and 2.5 mm in a 5 mm passage, so neighbouring disks
    # got radii 0.85 and 2.2 mm and no longer overlapped).
    fractions = np.arange(1, _PUSH_STEPS + 1) / _PUSH_STEPS
    for j, i in enumerate(small):
        if not norm[j] > 1e-9:
            continue
        direction = grad[j] / norm[j]
        base = radii[i]
        steps = (push_radius_m - base) * fractions
        c = points[i][None, :] + steps[:, None] * direction[None, :]
        r = rf(c)
        # Keep the path point at least as deep inside as it was in the centred disk; of the
        # admissible pushes take the largest disk (the shortest push on a tie).
        ok = (r - steps >= min(base, 0.0) - 1e-12) & (r > base)
        if ok.any():
            k = int(np.argmax(np.where(ok, r, -np.inf)))
            centers[i], radii[i] = c[k], r[k]
    return centers, radii


def _thin_chain(
    u: NDArray[np.float64],
    centers: NDArray[np.float64],
    radii: NDArray[np.float64],
    point_at: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    overlap: float,
    tol: float,
) -> NDArray[np.intp]:
    """Indices of a sub-chain with the same guarantees, found greedily from the start.

    From a kept disk ``i`` the next kept one is the farthest ``j`` such that ``i`` and ``j``
    overlap by the ``overlap`` rule and the path between their points (sampled every 1 mm) is
    held by the two of them to ``tol`` (or as well as by the full chain, where that is worse);
    the end disks stay.
    """
    n = u.size
    keep = [0]
    i = 0
    while i < n - 1:
        best = i + 1
        for j in range(i + 2, n):
            gap = float(np.linalg.norm(centers[j] - centers[i]))
            if gap > overlap * min(radii[i], radii[j]):
                break
            m = max(math.ceil((u[j] - u[i]) / 1e-3), 2)
            p = point_at(np.linspace(u[i], u[j], m + 1))
            pair = np.maximum(
                radii[i] - np.linalg.norm(p - centers[i], axis=1),
                radii[j] - np.linalg.norm(p - centers[j], axis=1),
            )
            d = np.hypot(
                p[:, None, 0] - centers[None, i : j + 1, 0],
                p[:, None, 1] - centers[None, i : j + 1, 1],
            )
            full = (radii[None, i : j + 1] - d).max(axis=1)
            if np.any(pair < np.minimum(full, -tol) - 1e-12):
                break
            best = j
        keep.append(best)
        i = best
    return np.asarray(keep, dtype=np.intp)


def build_corridor(
    path_points: ArrayLike,
    scenario: Scenario,
    *,
    field: ObstacleField | None = None,
    robot: Scara | None = None,
    epsilon_m: float = 5e-4,
    overlap: float = 1.4,
    max_spacing_m: float = 0.03,
    push_radius_m: float = 0.01,
    min_radius_m: float = 5e-4,
    max_disks: int = 2000,
    thin: bool = True,
    path_tolerance_m: float | None = None,
) -> DiskCorridor:
    """Build the chain of free disks around a planned path.

    Parameters
    ----------
    path_points : (N, 2) array_like
        The planner's waypoints [m], first = start, last = goal, N >= 2.
    scenario : Scenario
        Map rectangle and safety margin.
    field : ObstacleField, optional
        Exact obstacle distances; built from ``scenario`` when omitted.
    robot : Scara, optional
        For the reachable annulus ``[r_min_m, r_max_m]``; default ``Scara()``.
    epsilon_m : float, keyword-only
        Extra clearance taken off every radius [m].
    overlap : float, keyword-only
        Largest centre distance as a multiple of the smaller radius of two consecutive disks,
        in ``(0, 2)``.
    max_spacing_m : float, keyword-only
        Largest arc length between two consecutive disks' path points [m].
    push_radius_m : float, keyword-only
        Disks smaller than this are pushed off the path towards free space [m].
    min_radius_m : float, keyword-only
        Below this radius somewhere the corridor is ``TOO_THIN`` [m].
    max_disks : int, keyword-only
        Upper bound on the chain length (a corridor that would need more is ``TOO_THIN``).
    thin : bool, keyword-only
        Drop disks that their neighbours make redundant (see :func:`_thin_chain`): fewer, larger
        steps for the refinement.
    path_tolerance_m : float, keyword-only
        How far the path may run outside the chain (where disks were pushed off it, or between
        two kept disks) [m]; default a quarter of the safety margin, small enough that no
        obstacle fits between the path and the chain.

    Returns
    -------
    DiskCorridor

    Raises
    ------
    ValueError
        If ``path_points`` is not a finite ``(N, 2)`` array with ``N >= 2`` or an option is out of
        range.
    """
    path = np.asarray(path_points, dtype=float)
    if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2:
        raise ValueError(f"path_points must have shape (N, 2) with N >= 2, got {path.shape}")
    if not np.all(np.isfinite(path)):
        raise ValueError("path_points must be finite")
    if not 0.0 < overlap < 2.0:
        raise ValueError(f"overlap must lie in (0, 2), got {overlap!r}")
    if not (epsilon_m >= 0 and max_spacing_m > 0 and min_radius_m > 0):
        raise ValueError("epsilon_m must be >= 0, max_spacing_m and min_radius_m > 0")
    field = field if field is not None else ObstacleField.from_scenario(scenario)
    robot = robot if robot is not None else Scara()
    rf = _RadiusField(scenario, field, robot, epsilon_m)
    tol = 0.25 * scenario.safety_margin_m if path_tolerance_m is None else float(path_tolerance_m)

    # Drop repeated vertices; the arc length parametrises the path.
    keep = np.ones(path.shape[0], dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-12
    path = path[keep]
    if path.shape[0] < 2:
        raise ValueError("path_points must contain two distinct points")
    seg_len = np.linalg.norm(np.diff(path, axis=0), axis=1)
    vertex_u = np.concatenate([[0.0], np.cumsum(seg_len)])

    def point_at(u: NDArray[np.float64]) -> NDArray[np.float64]:
        seg = np.clip(np.searchsorted(vertex_u, u, side="right") - 1, 0, len(seg_len) - 1)
        lam = (u - vertex_u[seg]) / seg_len[seg]
        return np.asarray(path[seg] + lam[:, None] * (path[seg + 1] - path[seg]))

    # Vertices plus even subdivisions of every segment.
    us: list[float] = []
    for k, length in enumerate(seg_len):
        n = max(1, math.ceil(length / max_spacing_m))
        us.extend(vertex_u[k] + length * np.arange(n) / n)
    us.append(float(vertex_u[-1]))
    u = np.asarray(us)
    centers, radii = _disks(rf, point_at(u), push_radius_m)

    # Subdivide until consecutive disks overlap enough and hold the path between their points
    # (to the tolerance: pushed disks only graze the path where it touches the margin).
    for _ in range(64):
        gap = np.linalg.norm(np.diff(centers, axis=0), axis=1)
        need = gap > overlap * np.minimum(radii[:-1], radii[1:])
        mid = point_at(0.5 * (u[:-1] + u[1:]))
        held = np.maximum(
            radii[:-1] - np.linalg.norm(mid - centers[:-1], axis=1),
            radii[1:] - np.linalg.norm(mid - centers[1:], axis=1),
        )
        need |= held < -tol
        need &= np.diff(u) > _MIN_INTERVAL_M
        if not need.any() or u.size >= max_disks:
            break
        idx = np.nonzero(need)[0]
        u_new = 0.5 * (u[idx] + u[idx + 1])
        c_new, r_new = _disks(rf, point_at(u_new), push_radius_m)
        u = np.insert(u, idx + 1, u_new)
        centers = np.insert(centers, idx + 1, c_new, axis=0)
        radii = np.insert(radii, idx + 1, r_new)

    if thin and np.all(radii >= min_radius_m):
        keep = _thin_chain(u, centers, radii, point_at, overlap, tol)
        u, centers, radii = u[keep], centers[keep], radii[keep]

    pts = point_at(u)
    status, detail = CorridorStatus.OK, ""
    gap = np.linalg.norm(np.diff(centers, axis=0), axis=1)
    broken = np.nonzero(gap > overlap * np.minimum(radii[:-1], radii[1:]))[0]
    small = np.nonzero(radii < min_radius_m)[0]
    if small.size:
        i = int(small[np.argmin(radii[small])])
        status = CorridorStatus.TOO_THIN
        detail = (
            f"disk {i} at path arc length {u[i]:.6g} m, point ({pts[i, 0]:.6g}, "
            f"{pts[i, 1]:.6g}) m, has radius {radii[i]:.3g} m < {min_radius_m:.3g} m"
        )
    elif broken.size:
        i = int(broken[0])
        status = CorridorStatus.TOO_THIN
        detail = (
            f"disks {i} and {i + 1} (path arc length {u[i]:.6g} m) do not overlap: centres "
            f"{gap[i]:.3g} m apart, radii {radii[i]:.3g} and {radii[i + 1]:.3g} m"
        )
    return DiskCorridor(
        centers=centers,
        radii=radii,
        path_params_m=u,
        path_points=pts,
        epsilon_m=float(epsilon_m),
        status=status,
        detail=detail,
    )
