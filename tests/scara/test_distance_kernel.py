"""The compiled clearance bounds against the numpy reference they replace, bit for bit.

The reference below is ``scara.bodies.clearance_bounds`` as it was in numpy (the loop over the
prisms with :func:`scara.bodies._segment_prism_xy`); the compiled loop must give the same
doubles, including the rounding of numpy's matrix products, which differs between one row and
several (OpenBLAS's vector and matrix kernels), and must skip no configuration it was asked for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scara import Scara
from scara import bodies as B
from scara.prisms import Prism, PrismKind
from tpp.cspace.checker import ArmChecker
from tpp.cspace.space import arm_space
from tpp.generate.arm import random_scenarios3d

ROBOT = Scara()


def reference_bounds(
    robot: Scara,
    q: np.ndarray,
    prisms: Sequence[Prism],
    *,
    exact_below_m: float,
    which: Mapping[str, Sequence[int]] | None = None,
) -> dict[str, np.ndarray]:
    """The numpy clearance bounds (scara.bodies before the compiled loop)."""
    out = {}
    for name, (a, b, r, zb) in B._footprints(robot, np.atleast_2d(q)).items():
        if which is not None and name not in which:
            continue
        best = np.full(a.shape[0], np.inf)
        for k in which[name] if which is not None else range(len(prisms)):
            prism = prisms[k]
            center, radius = B._bounding_circle(prism)
            low = B._solid_distance(B._point_segment(center, a, b) - radius - r, zb, prism.height_m)
            near = np.nonzero(low < exact_below_m)[0]
            if near.size and prism.kind is not PrismKind.CIRCLE:
                sd = B._segment_prism_xy(a[near], b[near], prism) - r
                low[near] = B._solid_distance(sd, zb[near], prism.height_m)
            np.minimum(best, low, out=best)
        out[name] = best
    return out


def _prisms(seed: int) -> tuple[Prism, ...]:
    scenario = random_scenarios3d(1, seed=seed)[0]
    return ArmChecker.from_scenario(scenario, ROBOT, 0.0).prisms


def _configurations(rng: np.random.Generator, n: int) -> np.ndarray:
    lo, hi = ROBOT.q_lower(), ROBOT.q_upper()
    angles = rng.uniform(lo, hi, size=(n, 2))
    return np.column_stack([angles, rng.uniform(0.0, ROBOT.d3_max_m, n)])


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.sampled_from([1, 2, 3, 7, 64, 600]),
    exact=st.sampled_from([0.0, 0.02, 0.05, 0.3, math.inf]),
)
def test_compiled_bounds_equal_numpys_bit_for_bit(seed: int, n: int, exact: float) -> None:
    prisms = _prisms(seed)
    q = _configurations(np.random.default_rng(seed), n)
    want = reference_bounds(ROBOT, q, prisms, exact_below_m=exact)
    got = B.clearance_bounds(ROBOT, q, prisms, exact_below_m=exact)
    assert got.keys() == want.keys()
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], strict=True)


def test_one_near_configuration_rounds_as_numpys_vector_kernel() -> None:
    """Where one configuration alone is near a polygon, numpy's exact distance had one row, and
    its products rounded the other way (this matters where a body overlaps a polygon): the
    compiled loop must follow. The cases are found by search, so that the test fails if the
    one-row rounding were dropped."""
    rng = np.random.default_rng(5)
    found = 0
    for seed in range(40):
        prisms = _prisms(seed)
        q = _configurations(rng, 200)
        many = reference_bounds(ROBOT, q, prisms, exact_below_m=0.3)
        for i in range(q.shape[0]):
            one = reference_bounds(ROBOT, q[i : i + 1], prisms, exact_below_m=0.3)
            if all(one[n][0] == many[n][i] for n in one):
                continue
            found += 1
            got = B.clearance_bounds(ROBOT, q[i : i + 1], prisms, exact_below_m=0.3)
            for name in one:
                np.testing.assert_array_equal(got[name], one[name], strict=True)
        if found >= 5:
            break
    assert found > 0, "no case where the two roundings differ: the test proves nothing"


def test_which_limits_the_bodies_and_prisms() -> None:
    prisms = _prisms(3)
    q = _configurations(np.random.default_rng(3), 50)
    which = {"link2": [0, 2], "quill": list(range(len(prisms)))}
    want = reference_bounds(ROBOT, q, prisms, exact_below_m=0.1, which=which)
    got = B.clearance_bounds(ROBOT, q, prisms, exact_below_m=0.1, which=which)
    assert set(got) == {"link2", "quill"}
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], strict=True)
    none = B.clearance_bounds(ROBOT, q, prisms, exact_below_m=0.1, which={"link1": []})
    assert np.all(np.isinf(none["link1"]))


@pytest.mark.parametrize("seed", [2023, 7])
def test_a_map_skips_far_cells_and_is_the_same(seed: int) -> None:
    """arm_space leaves out the bodies' distances where the tip alone rules a cell out; the map
    must be the one every distance gives (free cells, spare room, bridges)."""
    scenario = random_scenarios3d(1, seed=seed)[0]
    checker = ArmChecker.from_scenario(scenario, ROBOT, 0.05)
    res = math.radians(2.0)
    space = arm_space(scenario, ROBOT, 0.05, resolution_rad=res, checker=checker)
    centers = space.grid.centers().reshape(-1, 2)
    rooms = checker.rooms(centers)  # every distance
    free = np.all(rooms >= 0.0, axis=1).reshape(space.free.shape)
    assert np.array_equal(space.free & ~space.bridges, free)
    cap = math.sqrt(2.0) * res
    room = checker.room_rad(rooms).reshape(free.shape)
    spare = np.where(space.free & ~space.bridges, np.minimum(room, cap), 0.0)
    plain = ~space.bridges
    np.testing.assert_array_equal(space.spare[plain], spare[plain])
    far = res / math.sqrt(2.0) + math.sqrt(2.0) * res
    skipped = checker.rooms(centers, skip_below_rad=-far)
    left_out = np.all(np.isinf(skipped[:, :3]), axis=1) & np.any(np.isfinite(rooms[:, :3]), axis=1)
    assert left_out.mean() > 0.3, "the map computed the far cells' distances after all"
