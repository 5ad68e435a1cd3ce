"""The compiled bodies of :meth:`tpp.cspace.checker.ArmChecker.rooms` and
:meth:`~tpp.cspace.checker.ArmChecker.segments_free`.

``rooms``: per configuration, the bodies' clearances (:mod:`scara.distance_kernel`), the tool
tip's room in the map rectangle, the elbow's sign and the joint limits, in one pass.
``segments_free``: the checker's proof of straight joint-space segments (its docstring), every
batch of configurations measured as the numpy code measured it. Both give the numpy code's
results bit for bit (the tests compare them): the same arithmetic, and the same batches, since a
batch's size decides how numpy rounds (:func:`scara.distance_primitives.numpy_rounding`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from scara.distance_kernel import PackedPrisms, arm_ends
from scara.distance_primitives import numpy_rounding
from tpp.cspace.rooms_kernel import room_rad, rooms_of
from tpp.cspace.segments_kernel import segments_free as prove_segments

__all__ = ["GridMemo", "RoomsKernel", "room_rad"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_NONE = np.zeros(0)


@dataclass(frozen=True)
class GridMemo:
    """What the rooms of a grid's cells keep from one quill position to the next: the elbow
    and tip of each cell ``(N, 4)`` (:func:`scara.distance_kernel.arm_ends`) and, NaN until
    measured, the plan-view parts of the quill's distances ``(N, 3, M)``
    (:func:`scara.distance_kernel.arm_bounds_compiled`)."""

    ends: FloatArray
    quill: FloatArray

    @classmethod
    def of(cls, q: FloatArray, lengths: FloatArray, prisms: int) -> GridMemo:
        q = np.ascontiguousarray(q, dtype=np.float64)
        return cls(arm_ends(q, lengths), np.full((q.shape[0], 3, prisms), np.nan))

    @classmethod
    def empty(cls, prisms: int) -> GridMemo:
        return cls(np.zeros((0, 4)), np.zeros((0, 3, prisms)))


@dataclass(frozen=True)
class RoomsKernel:
    """What the compiled rooms need of an :class:`~tpp.cspace.checker.ArmChecker`, packed once:
    ``lengths`` ``(l1, l2)``; ``bodies`` ``(3, 2)`` (:func:`scara.bodies.body_rows`);
    ``relevant`` ``(3, M)``: the prisms each body is measured against; ``exact_below_m`` and
    ``reach_m`` (the margin plus the plan buffer); ``box`` rows: the map's low corner, its high
    corner and (first column) the tip's tolerance; ``elbow`` NaN when free; ``limits``: the
    joint box, widened by the checker's tolerance; ``speeds`` ``(5, 2)`` and their ``norms``
    (``room_rad``'s divisors); ``unique_from``: from how many configurations link 1 is measured
    once per distinct theta1."""

    d3_m: float
    lengths: FloatArray
    bodies: FloatArray
    relevant: BoolArray
    exact_below_m: float
    packed: PackedPrisms
    reach_m: float
    box: FloatArray
    elbow: float
    limits: FloatArray
    speeds: FloatArray
    norms: FloatArray
    unique_from: int

    def rooms(
        self,
        q: FloatArray,
        given: dict[str, FloatArray],
        skip_below: float = -math.inf,
        memo: GridMemo | None = None,
    ) -> FloatArray:
        """:meth:`~tpp.cspace.checker.ArmChecker.rooms` ``(N, 5)`` of configurations ``q``
        ``(N, 2)``: the bodies' columns ``given`` (by name), the others measured. Rows whose
        tip and elbow columns alone give a room of at most ``skip_below`` [rad] get no body
        distances: their body columns are ``inf`` (rows outside the joint limits get none
        either: every column there is ``-inf``). ``memo``: what does not depend on ``d3`` at
        these ``q``, kept between calls at other ``d3`` (:class:`GridMemo`)."""
        p = self.packed
        memo = memo or GridMemo.empty(len(p.disks))
        return np.asarray(
            rooms_of(
                np.ascontiguousarray(q, dtype=np.float64),
                self.d3_m,
                self.lengths,
                self.bodies,
                self.relevant,
                self.exact_below_m,
                p.disks,
                p.pieces,
                p.verts,
                p.axes,
                self.reach_m,
                _column(given, "link1"),
                _column(given, "link2"),
                _column(given, "quill"),
                self.box,
                self.elbow,
                self.limits,
                self.norms,
                float(skip_below),
                np.array(numpy_rounding(), dtype=np.int64),
                self.unique_from,
                memo.quill,
                memo.ends,
            ),
            dtype=np.float64,
        )

    def segments_free(
        self, a: FloatArray, b: FloatArray, sample_step: float, max_splits: int
    ) -> BoolArray:
        """:meth:`~tpp.cspace.checker.ArmChecker.segments_free` of segments ``[a_k, b_k]``."""
        p = self.packed
        return np.asarray(
            prove_segments(
                np.ascontiguousarray(a, dtype=np.float64),
                np.ascontiguousarray(b, dtype=np.float64),
                float(sample_step),
                int(max_splits),
                self.speeds,
                self.d3_m,
                self.lengths,
                self.bodies,
                self.relevant,
                self.exact_below_m,
                p.disks,
                p.pieces,
                p.verts,
                p.axes,
                self.reach_m,
                self.box,
                self.elbow,
                self.limits,
                self.norms,
                np.array(numpy_rounding(), dtype=np.int64),
                self.unique_from,
            ),
            dtype=np.bool_,
        )


def _column(given: dict[str, FloatArray], name: str) -> FloatArray:
    """A body's given column, or an empty one (measured)."""
    return np.ascontiguousarray(given.get(name, _NONE), dtype=np.float64)
