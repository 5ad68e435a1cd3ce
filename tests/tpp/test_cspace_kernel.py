"""The compiled rooms and segment proofs of the arm's checker against the numpy code they
replace (kept here as the reference), bit for bit: every room and every verdict."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scara import Scara
from scara.bodies import MOVING_BODIES
from scara.kinematics import fk
from tests.scara.test_distance_kernel import reference_bounds
from tpp.cspace.checker import EXACT_WITHIN_M, MAX_SPLITS, SAMPLE_STEP_RAD, ArmChecker
from tpp.generate.arm import random_scenarios3d
from tpp.tolerances import HARD_TOL_M, PLAN_BUFFER_M

ROBOT = Scara()
_TIP = 3


def reference_rooms(checker: ArmChecker, q: np.ndarray, known: dict | None = None) -> np.ndarray:
    """ArmChecker.rooms in numpy (before the compiled loop)."""
    q2 = np.atleast_2d(np.asarray(q, dtype=float))
    known = known or {}
    relevant = checker.relevant
    which = {
        name: np.flatnonzero(relevant[name]).tolist() for name in MOVING_BODIES if name not in known
    }
    full = np.column_stack([q2, np.full(q2.shape[0], checker.d3_m)])
    reach = checker.margin_m + PLAN_BUFFER_M
    exact = reach + EXACT_WITHIN_M
    link1 = which.pop("link1", None) if q2.shape[0] > 256 else None
    bounds = reference_bounds(checker.robot, full, checker.prisms, exact_below_m=exact, which=which)
    if link1 is not None:
        theta1, back = np.unique(q2[:, 0], return_inverse=True)
        rows = np.column_stack([theta1, np.zeros((theta1.size, 2))])
        one = reference_bounds(
            checker.robot, rows, checker.prisms, exact_below_m=exact, which={"link1": link1}
        )
        bounds["link1"] = one["link1"][back.reshape(-1)]
    cols = [known[n] if n in known else bounds[n] - reach for n in MOVING_BODIES]
    tip = fk(checker.robot, q2)
    cols.append(np.minimum(tip - checker.map_lo, checker.map_hi - tip).min(axis=1) + HARD_TOL_M)
    cols.append(
        checker.elbow * q2[:, 1] if checker.elbow is not None else np.full(q2.shape[0], np.inf)
    )
    out = np.column_stack(cols)
    lo, hi = checker.robot.q_lower(), checker.robot.q_upper()
    out[~np.all((q2 >= lo - 1e-12) & (q2 <= hi + 1e-12), axis=1)] = -np.inf
    return out


def reference_segments_free(checker: ArmChecker, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """ArmChecker.segments_free in numpy (before the compiled loop)."""
    n = a.shape[0]
    ok = np.ones(n, dtype=bool)
    if n == 0:
        return ok
    pieces = np.maximum(1, np.ceil(np.abs(b - a).max(axis=1) / SAMPLE_STEP_RAD)).astype(int)
    owner = np.repeat(np.arange(n), pieces + 1)
    first = np.repeat(np.cumsum(pieces + 1) - (pieces + 1), pieces + 1)
    frac = (np.arange(owner.size) - first) / pieces[owner]
    points = a[owner] + frac[:, None] * (b - a)[owner]
    rooms = reference_rooms(checker, points)
    ok[np.unique(owner[~np.all(rooms >= 0.0, axis=1)])] = False
    last = np.ones(owner.size, dtype=bool)
    last[:-1] = owner[1:] != owner[:-1]
    i = np.nonzero(~last & ok[owner])[0]
    owner, pa, pb, ra, rb = owner[i], points[i], points[i + 1], rooms[i], rooms[i + 1]
    l1, l2 = checker.robot.l1_m, checker.robot.l2_m
    for _ in range(MAX_SPLITS + 1):
        step = pb - pa
        by_column = ra + rb >= np.abs(step) @ checker.speeds.T
        bow = (l1 * step[:, 0] ** 2 + l2 * (step[:, 0] + step[:, 1]) ** 2) / 8.0
        by_column[:, _TIP] |= np.minimum(ra[:, _TIP], rb[:, _TIP]) >= bow
        proven = np.all(by_column, axis=1)
        owner, pa, pb, ra, rb = (x[~proven] for x in (owner, pa, pb, ra, rb))
        if owner.size == 0:
            break
        mid = 0.5 * (pa + pb)
        rm = reference_rooms(checker, mid)
        ok[owner[~np.all(rm >= 0.0, axis=1)]] = False
        keep = ok[owner]
        owner, pa, pb, ra, rb, mid, rm = (x[keep] for x in (owner, pa, pb, ra, rb, mid, rm))
        owner = np.concatenate([owner, owner])
        pa, pb = np.vstack([pa, mid]), np.vstack([mid, pb])
        ra, rb = np.vstack([ra, rm]), np.vstack([rm, rb])
    ok[np.unique(owner)] = False
    return ok


def _checkers(count: int, seed: int) -> list[ArmChecker]:
    out = []
    for k, scenario in enumerate(random_scenarios3d(count, seed=seed)):
        checker = ArmChecker.from_scenario(scenario, ROBOT, 0.02 + 0.04 * (k % 4))
        out.append(checker)
    return out


@pytest.mark.parametrize("n", [1, 2, 5, 255, 257, 3000])
def test_rooms_equal_the_numpy_code(n: int) -> None:
    rng = np.random.default_rng(n)
    for checker in _checkers(8, seed=n):
        q = np.column_stack([rng.uniform(-2.7, 2.7, n), rng.uniform(-2.6, 2.6, n)])
        want = reference_rooms(checker, q)
        np.testing.assert_array_equal(checker.rooms(q), want, strict=True)
        known = {"link1": want[:, 0], "link2": want[:, 1]}
        np.testing.assert_array_equal(checker.rooms(q, known=known), want, strict=True)


def test_rooms_with_a_fixed_elbow_and_the_joint_limits() -> None:
    scenario = random_scenarios3d(1, seed=5)[0]
    rng = np.random.default_rng(5)
    q = np.column_stack([rng.uniform(-3.0, 3.0, 400), rng.uniform(-3.0, 3.0, 400)])
    for elbow in (1, -1):
        checker = ArmChecker.from_scenario(scenario, ROBOT, 0.05)
        checker = ArmChecker(
            checker.robot,
            checker.prisms,
            checker.margin_m,
            checker.d3_m,
            checker.map_lo,
            checker.map_hi,
            elbow=elbow,
        )
        got = checker.rooms(q)
        np.testing.assert_array_equal(got, reference_rooms(checker, q), strict=True)
        assert np.isneginf(got).any(), "no configuration outside the joint limits was tried"


@pytest.mark.parametrize("scale", [0.01, 0.1, 0.6])
def test_segment_proofs_equal_the_numpy_code(scale: float) -> None:
    rng = np.random.default_rng(int(scale * 100))
    free = total = 0
    for checker in _checkers(10, seed=3):
        for n in (1, 2, 40):
            a = np.column_stack([rng.uniform(-2.5, 2.5, n), rng.uniform(-2.4, 2.4, n)])
            b = a + rng.normal(scale=scale, size=(n, 2))
            want = reference_segments_free(checker, a, b)
            np.testing.assert_array_equal(checker.segments_free(a, b), want)
            free, total = free + int(want.sum()), total + n
    assert 0 < free < total, "every segment free or none: the comparison proves little"


def test_skipping_far_cells_changes_only_their_body_columns() -> None:
    checker = _checkers(1, seed=9)[0]
    rng = np.random.default_rng(9)
    q = np.column_stack([rng.uniform(-2.6, 2.6, 2000), rng.uniform(-2.5, 2.5, 2000)])
    full = checker.rooms(q)
    far = math.radians(3.0)
    skipped = checker.rooms(q, skip_below_rad=-far)
    cheap = checker.room_rad(np.column_stack([np.full((q.shape[0], 3), np.inf), full[:, 3:]]))
    left_out = cheap <= -far
    assert left_out.any() and not left_out.all()
    np.testing.assert_array_equal(skipped[~left_out], full[~left_out])
    assert np.all(np.isinf(skipped[left_out, :3]))
    np.testing.assert_array_equal(skipped[:, 3:], full[:, 3:])


def test_room_rad_is_numpys_minimum_over_the_columns() -> None:
    from tpp.cspace.kernel import room_rad

    rng = np.random.default_rng(2)
    rooms = rng.normal(size=(5000, 5))
    rooms[rng.random(rooms.shape) < 0.05] = np.inf
    rooms[rng.random(rooms.shape) < 0.05] = -np.inf
    rooms[rng.random(rooms.shape) < 0.01] = np.nan
    norms = rng.uniform(0.3, 1.2, 5)
    np.testing.assert_array_equal(room_rad(rooms, norms), np.min(rooms / norms, axis=1))


def test_obstacle_counts_on_the_free_cells_box_equal_the_whole_grids() -> None:
    """tpp_roadmap counts obstacles on the free cells' box and a ring around it only."""
    from scipy import ndimage

    from tpp.core.roadmap import _obstacle_count, _obstacle_count_at_free

    rng = np.random.default_rng(3)
    for k in range(800):
        rows, cols = rng.integers(1, 40, 2)
        free = rng.random((rows, cols)) < rng.uniform(0.2, 1.0)
        if k % 2:  # free cells in a sub-box only, as in configuration space
            r0, r1 = sorted(rng.integers(0, rows, 2))
            c0, c1 = sorted(rng.integers(0, cols, 2))
            box = np.zeros_like(free)
            box[r0 : r1 + 1, c0 : c1 + 1] = True
            free &= box
        if k % 3 == 0:
            free = ndimage.binary_opening(free)
        half = int(rng.integers(0, 8))
        whole = np.where(free, _obstacle_count(free, half), 0)
        np.testing.assert_array_equal(_obstacle_count_at_free(free, half), whole)


def test_a_grid_memo_changes_no_room_from_one_quill_position_to_the_next() -> None:
    """The elbows, tips and the quill's plan-view distances kept between the layers of a grid:
    every layer's rooms equal those measured from scratch, whatever the order of the layers."""
    rng = np.random.default_rng(6)
    for base in _checkers(4, seed=6):
        q = np.column_stack([rng.uniform(-2.6, 2.6, 3000), rng.uniform(-2.5, 2.5, 3000)])
        memo = base.grid_memo(q)
        for d3 in (0.12, 0.0, 0.05, 0.12, 0.19):
            checker = base.at(d3)
            want = checker.rooms(q, skip_below_rad=-0.05)
            got = checker.rooms(q, skip_below_rad=-0.05, memo=memo)
            np.testing.assert_array_equal(got, want, strict=True)
        assert np.isfinite(memo.quill).any(), "the memo kept nothing"
