"""Bridge cells in configuration space (:mod:`tpp.cspace.bridges`): necks narrower than a cell of
the arm's grid are opened where the true geometry leaves them open, and nothing else changes."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import tpp.cspace.planner as plan3d
from scara import Scara, ik
from scara.bodies import body_distances
from scara.kinematics import fk
from tests.arm_scenes import MAP, column_under_link2, low_block, tall_under_link1
from tpp.core.bridges import in_necks as _in_necks
from tpp.core.graph import connected_in_free_space
from tpp.core.plan import PlanStatus
from tpp.core.roadmap import grid_edges
from tpp.cspace.bridges import neck_candidates
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.planner import layers_of, plan_arm_path
from tpp.cspace.space import DEFAULT_RESOLUTION_RAD, arm_space, grid_angles
from tpp.generate.arm import random_scenarios3d
from tpp.problem.scenario import Rectangle
from tpp.problem.scenario3d import Scenario3D
from tpp.tolerances import HARD_TOL_M

ROBOT = Scara()
RES = DEFAULT_RESOLUTION_RAD
ONE_DEGREE = math.radians(1.0)
WALL_DEG = 45.0
MARGIN = 0.02
#: The slot leaves the tool tip this much room across it [m] (quill radius plus margin and the
#: planner's buffer on both sides taken off the gap).
SLOT_ROOM_M = 0.0016


def _slot_radius() -> float:
    """The tip's radius at which theta2 lies a quarter degree from the 1-degree grid's centres
    and three quarters of one from the 2-degree grid's (about 0.452 m): the slot's band of
    theta2 (about 0.4 degrees wide) then holds no cell centre of either grid."""
    _, origin, _ = grid_angles(ROBOT, RES)
    theta2 = origin[1] + 237.25 * ONE_DEGREE  # 92.25 degrees
    l1, l2 = ROBOT.l1_m, ROBOT.l2_m
    return math.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(theta2))


def slot_wall() -> Scenario3D:
    """A wall along the 45-degree ray from the base out past the map, 0.25 m tall (the quill,
    whose bottom is at most 0.22 m up, cannot clear it; the links, 0.32 m up and higher, pass
    over it), with one slot across it: the tool tip must pass the slot to get from start (20
    degrees, 0.33 m out) to goal (70 degrees, 0.58 m out)."""
    r_mid = _slot_radius()
    gap = SLOT_ROOM_M + 2.0 * (ROBOT.bodies.quill.radius_m + MARGIN + 1e-5)
    a = math.radians(WALL_DEG)
    u = np.array([math.cos(a), math.sin(a)])
    walls = []
    for lo, hi in ((0.17, r_mid - gap / 2.0), (r_mid + gap / 2.0, 1.05)):
        c = u * (lo + hi) / 2.0
        walls.append(
            Rectangle((float(c[0]), float(c[1])), (hi - lo, 0.02), a, height_m=0.25, id="wall")
        )

    def at(deg: float, r: float) -> tuple[float, float, float]:
        t = math.radians(deg)
        return (round(r * math.cos(t), 6), round(r * math.sin(t), 6), 0.1)

    return Scenario3D(
        map=MAP,
        safety_margin_m=MARGIN,
        start=at(20.0, 0.33),
        goal=at(70.0, 0.58),
        obstacles=tuple(walls),
        name="slot",
    )


def _ends(s: Scenario3D) -> list[tuple[np.ndarray, np.ndarray]]:
    """Start and goal configurations on every pair of elbow branches."""
    qs = [ik(ROBOT, s.start[:2], elbow=e) for e in (1, -1)]
    qg = [ik(ROBOT, s.goal[:2], elbow=e) for e in (1, -1)]
    return [(a, b) for a in qs for b in qg]


def _free_dense(s: Scenario3D, q: np.ndarray, step: float = 2e-4) -> float:
    """Independently of the checker: the smallest clearance over the bodies (exact distances, no
    planning buffer) at points ``step`` apart along the joint polyline ``q`` ``(N, 3)``, and
    ``-inf`` if a joint leaves its limits or the tool tip leaves the map."""
    pieces = []
    for a, b in itertools.pairwise(q):
        k = max(2, math.ceil(np.abs(b - a).max() / step) + 1)
        pieces.append(a + np.outer(np.linspace(0.0, 1.0, k), b - a))
    return _clearance(s, np.vstack(pieces))


def _clearance(s: Scenario3D, dense: np.ndarray) -> float:
    """The smallest clearance at configurations ``(N, 3)`` (as :func:`_free_dense`)."""
    lo, hi = ROBOT.q_lower(), ROBOT.q_upper()
    if np.any(dense[:, :2] < lo - 1e-12) or np.any(dense[:, :2] > hi + 1e-12):
        return -math.inf
    tip = fk(ROBOT, dense[:, :2])
    low = np.asarray(s.map.origin)
    if np.any(tip < low - HARD_TOL_M) or np.any(tip > low + np.asarray(s.map.size) + HARD_TOL_M):
        return -math.inf
    dist = body_distances(ROBOT, dense, list(prisms_of(s)))
    return min(float(d.min(initial=math.inf)) for d in dist.values()) - s.safety_margin_m


@pytest.fixture(scope="module")
def slot() -> Scenario3D:
    return slot_wall()


def test_a_slot_narrower_than_a_cell_is_crossed_through_bridge_cells(slot, monkeypatch):
    d3 = float(ROBOT.d3_of_z_tip(slot.start[2]))
    for res in (RES, ONE_DEGREE):  # no cell centre of either grid lies in the slot
        plain = arm_space(slot, ROBOT, d3, resolution_rad=res, make_bridges=False)
        assert not any(connected_in_free_space(plain, a, b) for a, b in _ends(slot))
    space = arm_space(slot, ROBOT, d3)
    assert space.bridges.any()
    assert all(connected_in_free_space(space, a, b) for a, b in _ends(slot))

    result = plan_arm_path(slot)
    assert result.status is PlanStatus.OK
    assert result.resolution_rad == ONE_DEGREE  # the last grid tried, the one with bridges
    assert _free_dense(slot, result.q) >= 0.0
    # The tool tip crosses the wall's ray inside the slot.
    tip = fk(ROBOT, result.q[:, :2])
    angle = np.degrees(np.arctan2(tip[:, 1], tip[:, 0]))
    k = int(np.flatnonzero(np.diff(np.sign(angle - WALL_DEG)))[0])
    dense = result.q[k] + np.outer(np.linspace(0.0, 1.0, 2001), result.q[k + 1] - result.q[k])
    at = fk(ROBOT, dense[:, :2])
    cross = np.argmin(np.abs(np.degrees(np.arctan2(at[:, 1], at[:, 0])) - WALL_DEG))
    assert abs(float(np.hypot(*at[cross])) - _slot_radius()) < SLOT_ROOM_M

    # Without bridge cells no grid finds the slot.
    original = plan3d.arm_space
    monkeypatch.setattr(
        plan3d, "arm_space", lambda *a, **k: original(*a, **{**k, "make_bridges": False})
    )
    assert plan_arm_path(slot).status is PlanStatus.NO_PATH


def _maps() -> list[tuple[Scenario3D, float]]:
    """The slot's first layer and the first layers of generated scenarios that have necks."""
    out = [(slot_wall(), float(ROBOT.d3_of_z_tip(0.1)))]
    for s in random_scenarios3d(6, 2023):
        out.append((s, float(ROBOT.d3_of_z_tip(layers_of(s, ROBOT)[0]))))
    return out


def test_bridge_nodes_are_free_points_of_their_cells_and_nothing_else_changes():
    made = 0
    for s, d3 in _maps():
        space = arm_space(s, ROBOT, d3)
        plain = arm_space(s, ROBOT, d3, make_bridges=False)
        bridges = space.bridges
        made += int(bridges.sum())
        centres = space.grid.centers()
        checker = ArmChecker.from_scenario(s, ROBOT, d3).at(d3)
        room = checker.room_rad(checker.rooms(centres.reshape(-1, 2))).reshape(bridges.shape)
        candidates = np.zeros_like(bridges)
        cells = neck_candidates(plain.free, room, RES)
        candidates[cells[:, 0], cells[:, 1]] = True
        assert not np.any(bridges & plain.free)
        assert not np.any(bridges & ~candidates)
        np.testing.assert_array_equal(space.free, plain.free | bridges)
        np.testing.assert_array_equal(space.moved, bridges)
        # Every other cell is as it was: centre node, room to spare.
        np.testing.assert_array_equal(space.node_xy[~bridges], centres[~bridges])
        np.testing.assert_array_equal(space.spare[~bridges], plain.spare[~bridges])
        # Bridge nodes lie inside their cells and are free (exact distances, no buffer).
        nodes = space.node_xy[bridges]
        assert np.all(np.abs(nodes - centres[bridges]) < RES / 2.0)
        if nodes.size:
            q = np.column_stack([nodes, np.full(nodes.shape[0], d3)])
            assert _clearance(s, q) >= 1e-5 - 1e-12  # the planner's buffer
            rad = checker.room_rad(checker.rooms(nodes))
            np.testing.assert_allclose(
                space.spare[bridges], np.minimum(rad, math.sqrt(2.0) * RES), rtol=0, atol=0
            )
        # Deterministic.
        again = arm_space(s, ROBOT, d3)
        np.testing.assert_array_equal(again.node_xy, space.node_xy)
    assert made > 0


def test_every_graph_edge_at_a_bridge_node_is_free():
    """Seeded property: the grid edges that touch a bridge node (as the roadmaps build them, with
    and without exact checks) are free at 200 points each, exact body distances."""
    checked = 0
    for s, d3 in _maps() + [(s, 0.0) for s in random_scenarios3d(4, 11)]:
        space = arm_space(s, ROBOT, d3)
        if not space.bridges.any():
            continue
        # The bridges and their free neighbours hold every edge that touches a bridge.
        pad = np.pad(space.bridges, 1)
        near = np.zeros_like(pad)
        for dr, dc in itertools.product((-1, 0, 1), repeat=2):
            near |= np.roll(np.roll(pad, dr, axis=0), dc, axis=1)
        mask = near[1:-1, 1:-1] & space.free
        for exact in (True, False):
            (src, dst, w), cells = grid_edges(mask, space, exact=exact)
            xy = space.nodes(cells)
            at_bridge = space.bridges[cells[:, 0], cells[:, 1]]
            pick = at_bridge[src] | at_bridge[dst]
            a, b = xy[src[pick]], xy[dst[pick]]
            np.testing.assert_allclose(w[pick], np.linalg.norm(b - a, axis=1), rtol=1e-12)
            t = np.linspace(0.0, 1.0, 200)
            for qa, qb in zip(a, b, strict=True):
                q = qa + np.outer(t, qb - qa)
                assert _clearance(s, np.column_stack([q, np.full(t.size, d3)])) >= 0.0
            checked += int(pick.sum())
    assert checked > 0


@pytest.mark.parametrize(
    "scene", [low_block(0.04), low_block(0.19), column_under_link2(), tall_under_link1()]
)
def test_without_necks_no_bridge_is_made_and_the_plan_is_unchanged(scene, monkeypatch):
    for z in layers_of(scene, ROBOT):
        assert not arm_space(scene, ROBOT, float(ROBOT.d3_of_z_tip(z))).bridges.any()
    with_bridges = plan_arm_path(scene)
    original = plan3d.arm_space
    monkeypatch.setattr(
        plan3d, "arm_space", lambda *a, **k: original(*a, **{**k, "make_bridges": False})
    )
    without = plan_arm_path(scene)
    assert with_bridges.status is without.status is PlanStatus.OK
    np.testing.assert_array_equal(with_bridges.q, without.q)


def _room_of(free: np.ndarray, ridge: dict[tuple[int, int], float]) -> np.ndarray:
    """A synthetic room map: +1 on free cells, -1 on the others but ``ridge``'s."""
    room = np.where(free, 1.0, -1.0)
    for cell, value in ridge.items():
        room[cell] = value
    return room


def test_candidates_are_cells_between_free_cells_that_are_apart():
    res = 1.0
    free = np.zeros((7, 9), dtype=bool)
    free[:, :3] = True
    free[:, 6:] = True
    # A chain of three cells across the wall between the two free halves, its room peaking
    # across it (rows 2 and 4 lower): all three are searched.
    chain = {(3, 3): -0.05, (3, 4): -0.02, (3, 5): -0.05, (2, 4): -0.5, (4, 4): -0.5}
    cells = {tuple(c) for c in neck_candidates(free, _room_of(free, chain), res).tolist()}
    assert cells == {(3, 3), (3, 4), (3, 5)}
    # The same chain along the rim of one free half only (the other half is not free): none.
    one = free.copy()
    one[:, 6:] = False
    assert neck_candidates(one, _room_of(one, chain), res).size == 0
    # A peak across the chain too low for a neck (below -0.1 cells), or too little room for a
    # free point in the cells (below minus the half-diagonal): none.
    for drop in (0.1, 0.7):
        low = {c: v - drop for c, v in chain.items()}
        assert neck_candidates(free, _room_of(free, low), res).size == 0
    # One cell between free cells on two sides (two runs of its ring) is searched; with the
    # free cells touching at a corner (one run, 8-connected) it is not.
    free = np.zeros((5, 5), dtype=bool)
    free[2, 1] = free[2, 3] = True
    room = _room_of(free, {(2, 2): -0.3})
    assert neck_candidates(free, room, res).tolist() == [[2, 2]]
    free = np.zeros((5, 5), dtype=bool)
    free[1, 2] = free[2, 3] = True
    room = _room_of(free, {(2, 2): -0.3, (1, 3): -0.9})
    assert [2, 2] not in neck_candidates(free, room, res).tolist()


def test_only_groups_between_free_cells_that_are_apart_are_kept():
    free = np.zeros((6, 9), dtype=bool)
    free[:, :3] = True
    free[:, 6:] = True
    found = np.zeros_like(free)
    found[1, 3:6] = True  # spans the wall: a neck
    found[4, 3:5] = True  # a peninsula off the left half: the rim, not a neck
    kept = _in_necks(found, free)
    np.testing.assert_array_equal(kept[1], found[1])
    assert not kept[4].any()
