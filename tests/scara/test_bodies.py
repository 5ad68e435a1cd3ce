"""The version-2 bodies: hand-computed distances, shapely's exact 2-D distance, invariants, inputs.

Drake's scene graph is the cross-check in ``test_drake_scene.py``; these tests need no Drake.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from scara import Scara, ScaraError, fk, inverse_dynamics
from scara.bodies import (
    MOVING_BODIES,
    ArmBodies,
    Body,
    Prism,
    PrismKind,
    base_clearance,
    body_distances,
    check_base_clear,
    circle_prism,
    clearance,
    lipschitz_bounds,
    polygon_prism,
    rectangle_prism,
)
from scara.dynamics import STANDARD_GRAVITY_M_S2, inverse_dynamics_v2

ROBOT = Scara()
#: An L-shaped (non-convex) polygon whose notch holds the tool point (0.65, 0) of q = (0, 0, d3);
#: its convex hull contains that point.
L_SHAPE = [(0.60, -0.06), (0.72, -0.06), (0.72, 0.06), (0.69, 0.06), (0.69, -0.03), (0.60, -0.03)]


def random_scene(rng: np.random.Generator, count: int = 8) -> list[Prism]:
    """Circles, rotated rectangles, convex and non-convex polygons, kept off the base column."""
    prisms: list[Prism] = []
    kinds = ["circle", "rectangle", "convex", "star"]
    while len(prisms) < count:
        kind = kinds[len(prisms) % 4]
        radius = rng.uniform(0.18, 0.7)
        angle = rng.uniform(-math.pi, math.pi)
        c = radius * np.array([math.cos(angle), math.sin(angle)])
        h = rng.uniform(0.02, 0.5)
        size = rng.uniform(0.015, 0.08)
        if kind == "circle":
            p = circle_prism(c, size, height_m=h)
        elif kind == "rectangle":
            p = rectangle_prism(c, rng.uniform(0.02, 0.16, 2), rng.uniform(-3, 3), height_m=h)
        else:
            n = int(rng.integers(3, 8)) if kind == "convex" else int(rng.integers(5, 10))
            ang = np.sort(rng.uniform(0, 2 * math.pi, n))
            rad = size if kind == "convex" else rng.uniform(0.3, 1.0, n) * 2 * size
            pts = c + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
            try:
                p = polygon_prism(pts, height_m=h)
            except ScaraError:  # nearly coincident angles: draw again
                continue
        if base_clearance(ROBOT, [p])[0] > 1e-3:
            prisms.append(p)
    return prisms


def random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    """Configurations within the joint limits, d3 in [0, d3_max]."""
    return np.column_stack(
        [rng.uniform(ROBOT.q_lower(), ROBOT.q_upper(), (n, 2)), rng.uniform(0, 0.2, n)]
    )


# Hand-computed cases ---------------------------------------------------------------------------
# q = (0, 0, d3): link 1 spans x in [0, 0.35], link 2 x in [0.35, 0.65], the quill stands at
# (0.65, 0); radii 0.05, 0.04, 0.015; bottoms 0.38, 0.32 and 0.22 - d3.
HAND_CASES = [
    # A tall column beside link 2: plan-view gaps only (every body's bottom is below its top).
    pytest.param(
        circle_prism((0.5, 0.2), 0.05, height_m=0.5),
        0.0,
        {"link1": 0.25 - 0.10, "link2": 0.2 - 0.09, "quill": 0.25 - 0.065},
        id="column-beside-link2",
    ),
    # A low block under link 1: link 1 clears it by its height, link 2 diagonally.
    pytest.param(
        rectangle_prism((0.2, 0.0), (0.1, 0.1), height_m=0.30),
        0.0,
        {"link1": 0.08, "link2": math.hypot(0.06, 0.02), "quill": 0.4 - 0.015},
        id="low-block-under-link1",
    ),
    # The quill above a block lower than the tool tip (z_tip = 0.12).
    pytest.param(
        rectangle_prism((0.65, 0.0), (0.04, 0.04), height_m=0.05),
        0.10,
        {"link1": math.hypot(0.23, 0.33), "link2": 0.27, "quill": 0.07},
        id="quill-above-low-block",
    ),
    # The quill fully down into the same block: it would have to rise 0.03 (less than the
    # plan-view depth 0.02 + 0.015), so -0.03.
    pytest.param(
        rectangle_prism((0.65, 0.0), (0.04, 0.04), height_m=0.05),
        0.20,
        {"link1": math.hypot(0.23, 0.33), "link2": 0.27, "quill": -0.03},
        id="quill-into-low-block",
    ),
    # A thin tall column on the tool axis: the plan-view depth 0.01 + 0.015 is the shorter way.
    pytest.param(
        circle_prism((0.65, 0.0), 0.01, height_m=0.45),
        0.0,
        {"link1": 0.30 - 0.06, "link2": -0.05, "quill": -0.025},
        id="column-through-tool-axis",
    ),
    # Beyond link 1's rounded end: the gap is measured from the joint-2 axis diagonally.
    pytest.param(
        circle_prism((0.35 + 0.06, 0.08 + 0.0), 0.02, height_m=0.42),
        0.0,
        {"link1": 0.1 - 0.07, "link2": 0.08 - 0.06, "quill": math.hypot(0.24, 0.08) - 0.035},
        id="link1-end-cap",
    ),
    # The quill in the L's notch, 0.03 above its lower arm (0.04 from the other arm); link 2,
    # wider, dips 0.01 into the lower arm in plan view and is below the top (0.32 < 0.4).
    pytest.param(
        polygon_prism(L_SHAPE, height_m=0.4),
        0.0,
        {"link1": math.hypot(0.25, 0.03) - 0.05, "link2": -0.01, "quill": 0.015},
        id="quill-in-non-convex-notch",
    ),
]


@pytest.mark.parametrize(("prism", "d3", "expected"), HAND_CASES)
def test_distances_match_hand_computed_cases(
    prism: Prism, d3: float, expected: dict[str, float]
) -> None:
    got = body_distances(ROBOT, [0.0, 0.0, d3], [prism])
    for name in MOVING_BODIES:
        assert got[name].shape == (1,)
        assert got[name][0] == pytest.approx(expected[name], abs=1e-12), name


def test_non_convex_polygon_is_cut_into_triangles_covering_it() -> None:
    prism = polygon_prism(L_SHAPE, height_m=0.1)
    pieces = prism.convex_pieces
    assert len(pieces) == len(L_SHAPE) - 2
    area = sum(shapely.Polygon(p).area for p in pieces)
    assert area == pytest.approx(shapely.Polygon(L_SHAPE).area, rel=1e-12)
    assert len(rectangle_prism((0, 0.3), (0.1, 0.2), 0.4, height_m=0.1).convex_pieces) == 1


def test_rectangle_vertices_follow_the_scenario_convention() -> None:
    p = rectangle_prism((0.3, 0.4), (0.2, 0.1), math.pi / 2, height_m=0.1)
    expected = [[0.35, 0.3], [0.35, 0.5], [0.25, 0.5], [0.25, 0.3]]
    np.testing.assert_allclose(p.vertices(), expected, atol=1e-15)


# Shapely's exact plan-view distance ------------------------------------------------------------
coord = st.floats(-0.7, 0.7)


@st.composite
def polygons(draw: st.DrawFn, center: np.ndarray | None = None) -> np.ndarray:
    """Convex (on a circle) or star-shaped non-convex polygons, about ``center`` or anywhere."""
    c = np.array([draw(coord), draw(coord)]) if center is None else center
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi), min_size=3, max_size=8)))
    scale = draw(st.floats(0.01, 0.12))
    radii = [scale * draw(st.floats(0.3, 1.0)) for _ in angles]
    if draw(st.booleans()):
        radii = [scale] * len(angles)
    pts = c + np.array(
        [[r * math.cos(a), r * math.sin(a)] for r, a in zip(radii, angles, strict=True)]
    )
    return pts


@settings(max_examples=300)
@given(polygons(), st.floats(-2.6, 2.6), st.floats(-2.5, 2.5), st.floats(0.0, 0.2))
def test_plan_view_distance_equals_shapely_for_random_shapes(
    pts: np.ndarray, t1: float, t2: float, d3: float
) -> None:
    try:
        prism = polygon_prism(pts, height_m=0.5)  # taller than every body: d = plan-view gap
    except ScaraError:
        assume(False)
    q = np.array([t1, t2, d3])
    joint2 = ROBOT.l1_m * np.array([math.cos(t1), math.sin(t1)])
    tip = fk(ROBOT, q[:2])
    poly = shapely.Polygon(pts)
    segments = {
        "link1": shapely.LineString([(0.0, 0.0), joint2]),
        "link2": shapely.LineString([joint2, tip]),
        "quill": shapely.Point(tip),
    }
    got = body_distances(ROBOT, q, [prism])
    for body in ROBOT.bodies.moving():
        expected = segments[body.name].distance(poly) - body.radius_m
        case = f"{body.name}, q = {q.tolist()}, vertices = {pts.tolist()}"
        if expected > 0:
            assert got[body.name][0] == pytest.approx(expected, abs=1e-12), case
        else:
            assert got[body.name][0] <= 0.0, case


def dense_penetration(a: np.ndarray, b: np.ndarray, r: float, poly: np.ndarray) -> float:
    """Penetration depth of a stadium and a convex polygon: min overlap over 200 000 directions."""
    theta = np.linspace(0.0, math.pi, 200_000, endpoint=False)
    n = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    sa, sb, pp = n @ a, n @ b, poly @ n.T
    overlap = np.minimum(
        np.maximum(sa, sb) + r - pp.min(axis=0), pp.max(axis=0) - np.minimum(sa, sb) + r
    )
    return float(overlap.min())


@settings(max_examples=300)
@given(st.data(), st.floats(-2.6, 2.6), st.floats(-2.5, 2.5), st.floats(0, 1))
def test_penetration_depth_matches_a_dense_search_over_directions(
    data: st.DataObject, t1: float, t2: float, s: float
) -> None:
    q = np.array([t1, t2, 0.0])
    joint2 = ROBOT.l1_m * np.array([math.cos(t1), math.sin(t1)])
    near = joint2 + s * (fk(ROBOT, q[:2]) - joint2)  # a polygon about a point of link 2's axis
    pts = data.draw(
        polygons(near + data.draw(st.tuples(st.floats(-0.04, 0.04), st.floats(-0.04, 0.04))))
    )
    hull_shape = shapely.MultiPoint(pts).convex_hull
    assume(isinstance(hull_shape, shapely.Polygon))
    hull = np.asarray(hull_shape.exterior.coords)[:-1]
    try:
        prism = polygon_prism(hull, height_m=0.5)
    except ScaraError:
        assume(False)
    got = body_distances(ROBOT, q, [prism])["link2"][0]
    assume(-0.18 < got < 0)  # the plan-view depth is the shorter way out (zb - h = -0.18)
    expected = dense_penetration(joint2, fk(ROBOT, q[:2]), 0.04, hull)
    # The exact minimum lies on a candidate axis; the dense search overshoots by O(dtheta).
    assert -got <= expected + 1e-12
    assert expected + got <= 2e-5


# Invariants ------------------------------------------------------------------------------------
def rotated(prism: Prism, phi: float) -> Prism:
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -s], [s, c]])
    if prism.kind is PrismKind.CIRCLE:
        return circle_prism(rot @ prism.center_m, prism.radius_m, height_m=prism.height_m)
    if prism.kind is PrismKind.RECTANGLE:
        return rectangle_prism(
            rot @ prism.center_m, prism.size_m, prism.angle_rad + phi, height_m=prism.height_m
        )
    return polygon_prism(prism.vertices() @ rot.T, height_m=prism.height_m)


@pytest.mark.parametrize("seed", [3, 41])
def test_turning_the_scene_and_joint_1_together_changes_nothing(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    q = random_q(rng, 500)
    phi = 0.7
    turned = [rotated(p, phi) for p in scene]
    q_turned = q + np.array([phi, 0.0, 0.0])
    before = body_distances(ROBOT, q, scene)
    after = body_distances(ROBOT, q_turned, turned)
    for name in MOVING_BODIES:
        np.testing.assert_allclose(after[name], before[name], rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", [5, 77])
def test_distances_change_no_faster_than_the_lipschitz_bound(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    q = random_q(rng, 4000)
    dq = rng.normal(size=q.shape) * np.array([0.02, 0.02, 0.01])
    bounds = lipschitz_bounds(ROBOT)
    d0, d1 = clearance(ROBOT, q, scene), clearance(ROBOT, q + dq, scene)
    for name in MOVING_BODIES:
        allowed = np.abs(dq) @ bounds[name]
        change = np.abs(d1[name] - d0[name])
        assert np.all(change <= allowed + 1e-12), name
        assert np.max(change / allowed) > 0.5  # and the bound is not wildly loose


def test_lipschitz_bounds_are_the_documented_radii() -> None:
    b = lipschitz_bounds(ROBOT)
    np.testing.assert_allclose(b["link1"], [0.40, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(b["link2"], [0.69, 0.34, 0.0], atol=1e-15)
    np.testing.assert_allclose(b["quill"], [0.665, 0.315, 1.0], atol=1e-15)


def test_clearance_is_the_minimum_over_prisms_and_infinite_without_any() -> None:
    rng = np.random.default_rng(8)
    scene = random_scene(rng)
    q = random_q(rng, 50)
    full = body_distances(ROBOT, q, scene)
    near = clearance(ROBOT, q, scene)
    for name in MOVING_BODIES:
        np.testing.assert_array_equal(near[name], full[name].min(axis=1))
        assert full[name].shape == (50, len(scene))
    empty = clearance(ROBOT, q, [])
    assert all(np.all(np.isinf(v)) and v.shape == (50,) for v in empty.values())
    single = clearance(ROBOT, q[0], scene)
    assert all(v.shape == () for v in single.values())


def test_inputs_are_not_modified() -> None:
    rng = np.random.default_rng(1)
    q = random_q(rng, 20)
    copy = q.copy()
    body_distances(ROBOT, q, random_scene(rng, 4))
    np.testing.assert_array_equal(q, copy)


def test_bad_configuration_shape_is_rejected() -> None:
    with pytest.raises(ValueError, match="shape"):
        body_distances(ROBOT, np.zeros((4, 2)), [])


# The base column -------------------------------------------------------------------------------
def test_base_clearance_and_the_static_check() -> None:
    near = circle_prism((0.2, 0.0), 0.05, height_m=0.1, name="post")
    touching = rectangle_prism((0.0, 0.15), (0.1, 0.1), height_m=0.6, name="wall")
    assert base_clearance(ROBOT, [near, touching]) == pytest.approx([0.05, 0.0], abs=1e-15)
    check_base_clear(ROBOT, [near])
    with pytest.raises(ScaraError, match=r"prisms\[1\] \(wall\) touches the base column"):
        check_base_clear(ROBOT, [near, touching])


# Bad inputs ------------------------------------------------------------------------------------
BAD_PRISMS = [
    (lambda: circle_prism((0.3, 0.0), -0.01, height_m=0.1), "radius_m"),
    (lambda: circle_prism((0.3, 0.0), 0.05, height_m=0.0), "height_m"),
    (lambda: circle_prism((0.3, 0.0), 0.05, height_m=float("nan")), "height_m"),
    (lambda: circle_prism((0.3, float("inf")), 0.05, height_m=0.1), "center_m"),
    (lambda: circle_prism((0.3, 0.0, 0.1), 0.05, height_m=0.1), "center_m"),
    (lambda: rectangle_prism((0.3, 0.0), (0.1, -0.1), height_m=0.1), r"size_m\[1\]"),
    (lambda: rectangle_prism((0.3, 0.0), (0.1, 0.1), float("nan"), height_m=0.1), "angle_rad"),
    (lambda: polygon_prism([(0, 0), (1, 0)], height_m=0.1), "vertices_m"),
    (lambda: polygon_prism([(0, 0), (1, 0), (2, 0)], height_m=0.1), "vertices_m enclose zero area"),
    (
        lambda: polygon_prism([(0, 0), (1, 1), (1, 0), (0, 1.5)], height_m=0.1),
        "vertices_m must form a simple polygon",
    ),
    (
        lambda: polygon_prism([(0, 0), (1, 0), (1, 0), (0, 1)], height_m=0.1),
        r"vertices_m\[1\] repeats",
    ),
    (lambda: polygon_prism([(0, 0), (1, 0), (0, 1)], height_m=-1.0), "height_m"),
    (
        lambda: polygon_prism([(0, 0), (1, 0), (1, 1), (1, 2), (1, 1.5), (0, 1)], height_m=0.1),
        r"vertices_m\[3\] is the tip of a zero-width spike",
    ),
    (lambda: Prism("circle", 0.1, radius_m=0.1), "kind"),  # type: ignore[arg-type]
    (lambda: Prism(PrismKind.CIRCLE, 0.1, radius_m=0.1, size_m=(1, 1)), "size_m is not used"),
    (lambda: Prism(PrismKind.POLYGON, 0.1, center_m=(1, 0)), "center_m is not used"),
    (lambda: Body("link1", 0.0, (0.3, 0.4)), r"bodies\.link1\.radius_m"),
    (lambda: Body("link2", 0.04, (0.4, 0.3)), r"bodies\.link2\.z_range_m"),
    (lambda: Body("quill", 0.015, (-0.1, 0.3)), r"bodies\.quill\.z_range_m"),
    (lambda: ArmBodies(link1=Body("link2", 0.05, (0.38, 0.44))), r"bodies\.link1\.name"),
    (lambda: Scara(d3_velocity=-0.3), r"robot\.d3_velocity"),
    (lambda: Scara(d3_force=0.0), r"robot\.d3_force"),
    (lambda: Scara(d3_jerk=float("inf")), r"robot\.d3_jerk"),
    (lambda: Scara(m3_kg=5.0), r"robot\.m3_kg"),
    (lambda: Scara(payload_kg=-1.0), r"robot\.payload_kg"),
    (lambda: Scara(d3_max_m=0.25), r"robot\.d3_max_m"),
    (lambda: Scara(bodies="none"), r"robot\.bodies"),  # type: ignore[arg-type]
]


@pytest.mark.parametrize(("build", "field"), BAD_PRISMS)
def test_bad_inputs_raise_one_line_errors_naming_the_field(
    build: Callable[[], object], field: str
) -> None:
    with pytest.raises(ScaraError, match=field) as info:
        build()
    assert "\n" not in str(info.value)


# Robot fields and version-2 dynamics ----------------------------------------------------------
def test_version_1_limits_are_unchanged_and_version_2_adds_joint_3() -> None:
    v1 = ROBOT.limits_dict()
    assert v1 == {
        "velocity": [math.radians(50.0)] * 2,
        "acceleration": [math.radians(100.0)] * 2,
        "jerk": [math.radians(500.0)] * 2,
        "torque": [2.0, 0.8],
    }
    v2 = ROBOT.limits_dict_v2()
    assert {k: v[:2] for k, v in v2.items()} == v1
    assert [v2[k][2] for k in ("velocity", "acceleration", "jerk", "torque")] == [
        0.30,
        2.0,
        20.0,
        60.0,
    ]
    assert ROBOT.m3_kg == 1.0 and ROBOT.payload_kg == 0.0 and ROBOT.d3_max_m == 0.20
    np.testing.assert_allclose(ROBOT.z_tip([0.0, 0.2]), [0.22, 0.02], atol=1e-15)


def test_v2_dynamics_hold_the_quill_against_gravity() -> None:
    q = np.array([[0.3, -1.0, 0.1]])
    zero = np.zeros((1, 3))
    for payload in (0.0, 1.0, 2.0):
        robot = dataclasses.replace(ROBOT, payload_kg=payload)
        tau = inverse_dynamics_v2(robot, q, zero, zero)
        np.testing.assert_allclose(tau[0], [0.0, 0.0, -(1.0 + payload) * 9.81], atol=1e-12)
        override = inverse_dynamics_v2(ROBOT, q, zero, zero, payload_kg=payload)
        np.testing.assert_array_equal(override, tau)
    assert STANDARD_GRAVITY_M_S2 == 9.81


def test_v2_dynamics_add_the_payload_to_m2_for_joints_1_and_2() -> None:
    rng = np.random.default_rng(12)
    q, qd, qdd = (rng.uniform(-2, 2, size=(100, 3)) for _ in range(3))
    tau = inverse_dynamics_v2(ROBOT, q, qd, qdd, payload_kg=1.5)
    heavier = dataclasses.replace(ROBOT, m2_kg=ROBOT.m2_kg + 1.5)
    np.testing.assert_array_equal(
        tau[:, :2], inverse_dynamics(heavier, q[:, :2], qd[:, :2], qdd[:, :2])
    )
    np.testing.assert_allclose(tau[:, 2], 2.5 * (qdd[:, 2] - 9.81), rtol=1e-15)
    single = inverse_dynamics_v2(ROBOT, q[0], qd[0], qdd[0])
    assert single.shape == (3,)


def test_v2_dynamics_reject_bad_payload_and_shapes() -> None:
    zero = np.zeros(3)
    with pytest.raises(ScaraError, match="payload_kg"):
        inverse_dynamics_v2(ROBOT, zero, zero, zero, payload_kg=-0.1)
    with pytest.raises(ValueError, match="shape"):
        inverse_dynamics_v2(ROBOT, np.zeros(2), np.zeros(2), np.zeros(2))
