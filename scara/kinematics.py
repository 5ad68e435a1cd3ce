"""Forward and inverse kinematics of the SCARA's two planar joints (paper Eq. 1-4).

Arrays broadcast over leading dimensions: ``q`` is ``(..., 2)`` [rad], points are ``(..., 2)``
``(x, y)`` [m] in the base frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.robot import Scara, UnreachableError

__all__ = [
    "fk",
    "ik",
    "ik_path",
    "jacobian",
    "jacobian_dot",
    "reachable",
    "tip_points",
]

#: Tolerance on joint limits and reach used by IK and the reachability test [rad] / [m].
LIMIT_TOL = 1e-9


def fk(robot: Scara, q: ArrayLike) -> NDArray[np.float64]:
    """Return the tool point ``(x, y)`` for joint angles ``q`` (Eq. 1-2).

    Parameters
    ----------
    robot : Scara
    q : (..., 2) array_like
        ``[theta1, theta2]`` [rad].

    Returns
    -------
    (..., 2) ndarray
        Tool position in the base frame [m].
    """
    q = np.asarray(q, dtype=float)
    t1, t12 = q[..., 0], q[..., 0] + q[..., 1]
    x = robot.l1_m * np.cos(t1) + robot.l2_m * np.cos(t12)
    y = robot.l1_m * np.sin(t1) + robot.l2_m * np.sin(t12)
    return np.stack([x, y], axis=-1)


def jacobian(robot: Scara, q: ArrayLike) -> NDArray[np.float64]:
    """Return ``d(x, y)/d(theta1, theta2)``, shape ``(..., 2, 2)`` [m/rad]."""
    q = np.asarray(q, dtype=float)
    t1, t12 = q[..., 0], q[..., 0] + q[..., 1]
    l1, l2 = robot.l1_m, robot.l2_m
    j = np.empty((*q.shape[:-1], 2, 2))
    j[..., 0, 0] = -l1 * np.sin(t1) - l2 * np.sin(t12)
    j[..., 0, 1] = -l2 * np.sin(t12)
    j[..., 1, 0] = l1 * np.cos(t1) + l2 * np.cos(t12)
    j[..., 1, 1] = l2 * np.cos(t12)
    return j


def jacobian_dot(robot: Scara, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Return the time derivative of :func:`jacobian`, shape ``(..., 2, 2)`` [m/(rad s)]."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    t1, t12 = q[..., 0], q[..., 0] + q[..., 1]
    w1, w12 = qd[..., 0], qd[..., 0] + qd[..., 1]
    l1, l2 = robot.l1_m, robot.l2_m
    jd = np.empty((*np.broadcast_shapes(q.shape, qd.shape)[:-1], 2, 2))
    jd[..., 0, 0] = -l1 * np.cos(t1) * w1 - l2 * np.cos(t12) * w12
    jd[..., 0, 1] = -l2 * np.cos(t12) * w12
    jd[..., 1, 0] = -l1 * np.sin(t1) * w1 - l2 * np.sin(t12) * w12
    jd[..., 1, 1] = -l2 * np.sin(t12) * w12
    return jd


def _ik_both(
    robot: Scara, points: NDArray[np.float64], elbow: int
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """IK on one branch for many points: joint angles and a mask of the valid ones."""
    x, y = points[..., 0], points[..., 1]
    l1, l2 = robot.l1_m, robot.l2_m
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    in_reach = np.abs(c2) <= 1.0 + LIMIT_TOL
    t2 = elbow * np.arccos(np.clip(c2, -1.0, 1.0))
    # Eq. 3 written with atan2 so that every quadrant is right.
    t1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2))
    t1 = (t1 + np.pi) % (2.0 * np.pi) - np.pi
    q = np.stack([t1, t2], axis=-1)
    lo, hi = robot.q_lower(), robot.q_upper()
    within = np.all((q >= lo - LIMIT_TOL) & (q <= hi + LIMIT_TOL), axis=-1)
    return q, in_reach & within


def reachable(robot: Scara, points: ArrayLike, *, elbow: int | None = None) -> NDArray[np.bool_]:
    """Return whether each point is the image of the joint box on either elbow branch.

    Parameters
    ----------
    points : (..., 2) array_like
        ``(x, y)`` [m].
    elbow : {1, -1} or None, keyword-only
        Only this branch (the sign of theta2); None: either.

    Returns
    -------
    (...) ndarray of bool
    """
    p = np.asarray(points, dtype=float)
    if elbow is not None:
        if elbow not in (1, -1):
            raise ValueError(f"elbow must be 1 or -1, got {elbow!r}")
        return _ik_both(robot, p, elbow)[1]
    return _ik_both(robot, p, +1)[1] | _ik_both(robot, p, -1)[1]


def ik(robot: Scara, point: ArrayLike, *, elbow: int = 1) -> NDArray[np.float64]:
    """Return ``[theta1, theta2]`` that put the tool at ``point`` (Eq. 3-4, with atan2).

    Parameters
    ----------
    point : (2,) array_like
        ``(x, y)`` [m].
    elbow : {1, -1}
        Sign of theta2: the elbow branch.

    Raises
    ------
    UnreachableError
        If the point is out of reach or needs a joint beyond its limits on that branch.
    """
    if elbow not in (1, -1):
        raise ValueError(f"elbow must be 1 or -1, got {elbow!r}")
    p = np.asarray(point, dtype=float)
    if p.shape != (2,):
        raise ValueError(f"point must have shape (2,), got {p.shape}")
    q, ok = _ik_both(robot, p, elbow)
    if not ok:
        r = float(np.hypot(*p))
        if not robot.r_min_m - LIMIT_TOL <= r <= robot.r_max_m + LIMIT_TOL:
            raise UnreachableError(
                f"point ({p[0]:.6g}, {p[1]:.6g}) m is at radius {r:.6g} m, outside the reach "
                f"[{robot.r_min_m:.6g}, {robot.r_max_m:.6g}] m"
            )
        raise UnreachableError(
            f"point ({p[0]:.6g}, {p[1]:.6g}) m needs joints ({q[0]:.6g}, {q[1]:.6g}) rad on "
            f"elbow {elbow:+d}, beyond the joint limits"
        )
    return q


def ik_path(
    robot: Scara, points: ArrayLike, *, elbow: int | None = None, reach_tol_m: float = 0.0
) -> NDArray[np.float64]:
    """Return joint angles for a whole path on one elbow branch (no flips between samples).

    Parameters
    ----------
    points : (N, 2) array_like
        Tool positions along the path [m].
    elbow : {1, -1} or None
        Branch to use; ``None`` picks the branch that reaches every point, preferring the one
        with the smaller total joint travel (ties go to ``+1``).
    reach_tol_m : float, keyword-only
        A point at most this far outside the reach annulus ``[r_min, r_max]`` is taken as its
        radial projection onto it (a tolerance of the workspace's edge, as a scenario's ends
        may have one); default 0: none.

    Returns
    -------
    (N, 2) ndarray
        ``[theta1, theta2]`` per point [rad].

    Raises
    ------
    UnreachableError
        If no single branch reaches every point; names the first failing index.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), got {p.shape}")
    if reach_tol_m > 0.0:
        r = np.hypot(p[:, 0], p[:, 1])
        lo, hi = robot.r_min_m, robot.r_max_m
        near = ((r > hi) & (r <= hi + reach_tol_m)) | ((r < lo) & (r >= lo - reach_tol_m) & (r > 0))
        if np.any(near):
            p = p.copy()
            p[near] *= (np.clip(r[near], lo, hi) / r[near])[:, None]
    branches = (elbow,) if elbow is not None else (1, -1)
    best: NDArray[np.float64] | None = None
    best_travel = np.inf
    first_bad: dict[int, int] = {}
    for branch in branches:
        if branch not in (1, -1):
            raise ValueError(f"elbow must be 1 or -1, got {branch!r}")
        q, ok = _ik_both(robot, p, branch)
        if not np.all(ok):
            first_bad[branch] = int(np.argmin(ok))
            continue
        travel = float(np.sum(np.abs(np.diff(q, axis=0))))
        if travel < best_travel - 1e-12:
            best, best_travel = q, travel
    if best is None:
        detail = ", ".join(f"elbow {b:+d} fails at index {i}" for b, i in first_bad.items())
        raise UnreachableError(f"no elbow branch reaches the whole path ({detail})")
    return best


def tip_points(robot: Scara, q: ArrayLike) -> NDArray[np.float64]:
    """The tool tip ``[x, y, z]`` at joint configurations ``(N, 3)`` ``[theta1, theta2, d3]``
    [m]: the plan-view position by :func:`fk`, the height ``bodies.tip_height_m - d3``."""
    qq = np.asarray(q, dtype=float)
    return np.column_stack([fk(robot, qq[:, :2]), robot.z_tip(qq[:, 2])])
