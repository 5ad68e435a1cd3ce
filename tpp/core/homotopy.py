"""Homotopy classes of paths among the holes of the free space (the H-signature).

A **hole** is a connected piece of the obstacle set grown by the safety margin that the free
space surrounds: obstacles whose grown shapes merge form one hole; shapes that touch the map sides
or the reach limits belong to the free space's outer boundary and are no holes (every path passes
them on the same side). This module needs only a point inside each hole, so it serves any
planning space of two coordinates; the plane's holes are found by :mod:`tpp.core.holes`.

The **signature** of a path from start to goal is, for each hole, the angle ``alpha_h`` the path
sweeps around a point ``z_h`` inside the hole (counter-clockwise positive). All paths in one class
sweep the same angles, and two paths are in one class exactly when they do: ``alpha_h`` differs
between classes by whole turns, ``alpha_h = alpha0_h + 2 pi k_h`` with ``alpha0_h`` the angle seen
along the straight line. This is Bhattacharya's H-signature (homology classes; for paths that do
not wind around holes they are the homotopy classes a person enumerates), stored as the integers
``k_h``. Printed, each hole shows the side the path passes it on: ``L`` when the hole is on the
tool's left (``alpha_h > 0``, counter-clockwise), ``R`` on its right; a path that winds a whole
turn more shows ``L2``, ``R2``, ... The planner keeps loops out: its search never lets a path
turn a full circle around any hole (``|alpha_h| < 2 pi`` all along), so each hole is passed once,
on one side.

For graph search the signature is additive over edges: the ray from ``z_h`` straight up (+y) is
crossed counter-clockwise (right to left) or clockwise; with ``phi_h`` the polar angle around
``z_h`` cut along that ray, ``alpha_h = phi_h(goal) - phi_h(start) + 2 pi c_h`` where ``c_h`` is
the net count of counter-clockwise crossings (:meth:`Holes.crossings`).

References
----------
S. Bhattacharya, M. Likhachev, V. Kumar, "Topological constraints in search-based robot path
planning", Autonomous Robots 33 (2012) 273-290.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tpp.problem.scene import Scene
from tpp.problem.shapes import obstacle_name

__all__ = [
    "TWO_PI",
    "Hole",
    "Holes",
    "Side",
    "Signature",
    "class_constraints",
    "describe_constraints",
    "principal_angle",
]

Array = NDArray[np.float64]
TWO_PI = 2.0 * math.pi
#: A loop around a point counts when its winding is this far from zero (it is an integer).
_WINDING_TOL = 0.5


@dataclass(frozen=True)
class Hole:
    """One hole of the free space.

    Attributes
    ----------
    name : str
        The ids (else ``#index``) of its obstacles joined by ``+``; ``image`` for map-image pixels.
    obstacles : tuple of int
        Indices into ``scenario.obstacles``.
    point : (x, y)
        A point inside it, ``z_h`` [m].
    outline : (K, 2) ndarray
        Its boundary (the grown shapes' outline) [m], for drawing.
    """

    name: str
    obstacles: tuple[int, ...]
    point: tuple[float, float]
    outline: Array = field(repr=False, compare=False)


Side = str  # "left" or "right"


def _token(alpha: float) -> str:
    turns = max(1, math.ceil(abs(alpha) / TWO_PI - 1e-9))
    return ("L" if alpha > 0 else "R") + (str(turns) if turns > 1 else "")


@dataclass(frozen=True)
class Signature:
    """The class of a path: per hole the whole turns ``k_h`` (module docstring).

    Two signatures are equal when their holes and turns are; ``angles_rad`` (the swept angles
    ``alpha_h``) and the printed form follow from them.
    """

    holes: tuple[str, ...]
    windings: tuple[int, ...]
    angles_rad: tuple[float, ...] = field(compare=False)

    @property
    def sides(self) -> tuple[str, ...]:
        """Per hole ``L``, ``R`` (or ``L2``, ``R2``, ... for extra turns)."""
        return tuple(_token(a) for a in self.angles_rad)

    def side_of(self, hole: str) -> Side:
        """``left`` when the path passes ``hole`` with it on the tool's left, else ``right``."""
        return "left" if self.angles_rad[self.holes.index(hole)] > 0 else "right"

    @property
    def loop_free(self) -> bool:
        """True when the path turns less than a full circle around every hole."""
        return all(abs(a) < TWO_PI for a in self.angles_rad)

    def __str__(self) -> str:
        if not self.holes:
            return "-"
        return ",".join(f"{h}:{s}" for h, s in zip(self.holes, self.sides, strict=True))


def principal_angle(a: Array, b: Array) -> Array:
    """Signed angle from vectors ``a`` to ``b`` (``(..., 2)``), in ``(-pi, pi]``."""
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    return np.asarray(np.arctan2(cross, dot))


@dataclass(frozen=True)
class Holes:
    """The holes of one scenario's free space, for signatures of paths from start to goal."""

    holes: tuple[Hole, ...]
    points: Array  # (H, 2) the z_h
    start: Array  # (2,)
    goal: Array  # (2,)
    base_angles: Array  # (H,) alpha0_h: the angle swept along the straight line

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(h.name for h in self.holes)

    def __len__(self) -> int:
        return len(self.holes)

    # Signatures ----------------------------------------------------------------------------
    def swept(self, points: ArrayLike) -> Array:
        """The angle each hole's point sees the polyline ``(N, 2)`` sweep, ``(H,)`` [rad]."""
        p = np.asarray(points, dtype=float)
        v = p[None, :, :] - self.points[:, None, :]  # (H, N, 2)
        return np.asarray(principal_angle(v[:, :-1], v[:, 1:]).sum(axis=1))

    def signature_of_angles(self, alpha: ArrayLike) -> Signature:
        """The signature of a path from start to goal that sweeps ``alpha`` ``(H,)``."""
        a = np.asarray(alpha, dtype=float).reshape(-1)
        turns = np.rint((a - self.base_angles) / TWO_PI).astype(int)
        exact = self.base_angles + TWO_PI * turns  # the class's angles, free of rounding noise
        return Signature(self.names, tuple(int(k) for k in turns), tuple(float(x) for x in exact))

    def signature(self, points: ArrayLike) -> Signature:
        """The signature of a polyline ``(N, 2)`` from start to goal that avoids the holes."""
        return self.signature_of_angles(self.swept(points))

    def cut_angles(self, points: ArrayLike) -> Array:
        """``phi_h`` of points ``(N, 2)``: polar angle about ``z_h`` in ``(-3 pi / 2, pi / 2]``,
        cut along the upward ray, ``(N, H)``."""
        v = np.asarray(points, dtype=float)[:, None, :] - self.points[None, :, :]
        phi = np.arctan2(v[..., 1], v[..., 0])
        return np.where(phi > math.pi / 2, phi - TWO_PI, phi)

    def crossings(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.int8]:
        """Net counter-clockwise crossings of each hole's upward ray by segments ``a -> b``.

        ``(E, H)`` of -1, 0, +1. A point with ``x == z_x`` counts as right of the ray, the same
        convention as :meth:`cut_angles`, so the counts add up exactly along any polyline.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 1, 2)
        z = self.points[None, :, :]
        left_a, left_b = a[..., 0] < z[..., 0], b[..., 0] < z[..., 0]
        across = left_a != left_b
        dx = b[..., 0] - a[..., 0]
        t = np.where(across, (z[..., 0] - a[..., 0]) / np.where(across, dx, 1.0), 0.0)
        above = a[..., 1] + t * (b[..., 1] - a[..., 1]) > z[..., 1]
        hit = across & above
        return np.asarray(np.where(hit, np.where(left_b, 1, -1), 0), dtype=np.int8)

    def angles_from_crossings(self, end: ArrayLike, counts: ArrayLike) -> Array:
        """Swept angles ``(H,)`` of a path from start to ``end`` with net ray ``counts``."""
        pts = np.vstack([self.start, np.asarray(end, dtype=float)])
        phi = self.cut_angles(pts)
        return np.asarray(phi[1] - phi[0] + TWO_PI * np.asarray(counts, dtype=float))

    # Class-preserving changes of a path (waypoints.ClassGuard) --------------------------------
    def shortcut_mask(self, raw: Array, i: int, later: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Whether replacing ``raw[i..j]`` by the segment ``raw[i] -> raw[j]`` keeps the class,
        for each ``j`` in ``later``."""
        if not self.holes:
            return np.ones(later.size, dtype=bool)
        v = raw[None, i:, :] - self.points[:, None, :]  # (H, n - i, 2)
        steps = principal_angle(v[:, :-1], v[:, 1:])
        along = np.concatenate([np.zeros((len(self), 1)), np.cumsum(steps, axis=1)], axis=1)
        j = later - i
        chord = principal_angle(v[:, :1], v[:, j])
        return np.asarray(np.all(np.abs(along[:, j] - chord) < math.pi, axis=0))

    def loops_free(self, loops: Array) -> NDArray[np.bool_]:
        """Whether each closed polygon ``(M, L, 2)`` winds around no hole's point."""
        if not self.holes:
            return np.ones(loops.shape[0], dtype=bool)
        closed = np.concatenate([loops, loops[:, :1]], axis=1)
        v = closed[:, None, :, :] - self.points[None, :, None, :]  # (M, H, L + 1, 2)
        winding = principal_angle(v[..., :-1, :], v[..., 1:, :]).sum(axis=-1) / TWO_PI
        return np.asarray(np.all(np.abs(winding) < _WINDING_TOL, axis=1))

    # Constraints ----------------------------------------------------------------------------
    def parse(self, text: str) -> Signature:
        """Read a signature as printed (``name:L,name:R``); ValueError naming what is wrong."""
        given: dict[str, str] = {}
        if text.strip() not in ("", "-"):
            for item in text.split(","):
                name, sep, token = item.strip().rpartition(":")
                if not sep or not name:
                    raise ValueError(f"expected NAME:SIDE items such as '#0:L', got {item!r}")
                given[name] = token.strip().upper()
        unknown = sorted(set(given) - set(self.names))
        missing = [n for n in self.names if n not in given]
        if unknown or missing:
            raise ValueError(
                f"the holes of this scenario are {', '.join(self.names) or 'none'}"
                + (f"; unknown {', '.join(unknown)}" if unknown else "")
                + (f"; missing {', '.join(missing)}" if missing else "")
            )
        turns = []
        for name, base in zip(self.names, self.base_angles, strict=True):
            token = given[name]
            match = [k for k in range(-8, 9) if _token(float(base) + TWO_PI * k) == token]
            if not match:
                raise ValueError(f"{name}: expected L, R, L2, R2, ..., got {token!r}")
            turns.append(match[0])
        return self.signature_of_angles(self.base_angles + TWO_PI * np.asarray(turns))

    def hole_of(self, scenario: Scene, ident: str) -> int:
        """The index of the hole that holds the obstacle with ``id`` (or ``#index``)."""
        names = [obstacle_name(scenario, i) for i in range(len(scenario.obstacles))]
        if ident not in names:
            known = ", ".join(names) or "none"
            raise ValueError(f"no obstacle {ident!r} in the scenario (obstacles: {known})")
        index = names.index(ident)
        for h, hole in enumerate(self.holes):
            if index in hole.obstacles:
                return h
        raise ValueError(
            f"obstacle {ident!r} is no hole of the free space (it touches the map side, the reach "
            "limits or an obstacle that does): every path passes it on the same side"
        )

    def matcher(
        self,
        scenario: Scene,
        *,
        required: Signature | None = None,
        sides: Mapping[str, Side] | None = None,
    ) -> Callable[[Signature], bool]:
        """A test of signatures: equal to ``required``, and passing each obstacle of ``sides``
        (id -> ``left`` or ``right``) on that side."""
        wanted: list[tuple[int, Side]] = []
        for ident, side in (sides or {}).items():
            if side not in ("left", "right"):
                raise ValueError(f"{ident}: the side must be left or right, got {side!r}")
            wanted.append((self.hole_of(scenario, ident), side))

        def accept(sig: Signature) -> bool:
            if required is not None and sig != required:
                return False
            return all(sig.side_of(sig.holes[h]) == side for h, side in wanted)

        return accept


# The class options, as a result file and a message name them -----------------------------------
def describe_constraints(required: Signature | str | None, sides: Mapping[str, Side] | None) -> str:
    """The class constraints in words, for messages ("" when none is given)."""
    parts = [f"in class {required}"] if required is not None else []
    parts += [f"passing {k} on the {v}" for k, v in sorted((sides or {}).items())]
    return " and ".join(parts)


def class_constraints(
    alternatives: int, required: Signature | str | None, sides: Mapping[str, Side] | None
) -> dict[str, Any]:
    """The ``parameters`` entries of the class options that were given."""
    out: dict[str, Any] = {}
    if alternatives > 1:
        out["alternatives"] = alternatives
    if required is not None:
        out["class"] = str(required)
    if sides:
        out["pass"] = {k: sides[k] for k in sorted(sides)}
    return out
