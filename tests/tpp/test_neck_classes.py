"""Classes through necks: two circles a narrow gap apart, every loop-free class found and taut.

The reference is computed here, independently of the planner: the shortest path of each class
among two grown circles is made of tangent segments and arcs, so Dijkstra on the graph of the
tangent points (start, goal and the circles' common tangents; arcs between tangent points on one
circle) with the angles swept around each hole's point carried along gives each class's exact
shortest length.
"""

import dataclasses
import heapq
import itertools
import math

import numpy as np
import pytest

from scara import Scara
from tpp.core.holes import holes_of
from tpp.core.plan import PlanStatus
from tpp.plane.planner import plan_path
from tpp.problem.scenario import Circle, MapSpec, Scenario

TWO_PI = 2.0 * math.pi
RADIUS_M = 0.035
MARGIN_M = 0.02


def neck_scene(
    gap_m, *, centre=(0.30, 0.25), angle_rad=0.0, along_m=0.15, skew_m=0.03, cell_m=0.01
):
    """Two circles whose grown shapes are ``gap_m`` apart, the gap's line across the line from
    start to goal (turned by ``angle_rad``), start and goal ``along_m`` before and after it."""
    c = np.asarray(centre)
    u = np.array([math.cos(angle_rad), math.sin(angle_rad)])  # start -> goal
    n = np.array([-u[1], u[0]])
    half = RADIUS_M + MARGIN_M + gap_m / 2.0
    circles = [c - half * n, c + half * n]
    return Scenario(
        map=MapSpec(size=(0.5, 0.5), resolution_m=cell_m),
        safety_margin_m=MARGIN_M,
        start=tuple(float(v) for v in c - along_m * u - skew_m * n),
        goal=tuple(float(v) for v in c + along_m * u + skew_m * n),
        obstacles=tuple(Circle(tuple(float(v) for v in p), RADIUS_M) for p in circles),
    )


# The exact reference ---------------------------------------------------------------------------
def _angle(a, b):
    """Signed angle from vector a to vector b, in (-pi, pi]."""
    return math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])


def _segment_clear(p, q, centres, radii):
    """The smallest distance from segment pq to a circle's centre, less its radius."""
    d = q - p
    worst = math.inf
    for c, r in zip(centres, radii, strict=True):
        t = 0.0 if not d.any() else min(1.0, max(0.0, float(np.dot(c - p, d) / np.dot(d, d))))
        worst = min(worst, float(np.linalg.norm(p + t * d - c)) - r)
    return worst


def _tangent_points(p, c, r):
    """The two points where lines through p touch the circle (c, r)."""
    v = p - c
    d = float(np.linalg.norm(v))
    base, beta = math.atan2(v[1], v[0]), math.acos(r / d)
    return [
        c + r * np.array([math.cos(base + s * beta), math.sin(base + s * beta)]) for s in (1, -1)
    ]


def _common_tangents(c1, r1, c2, r2):
    """Tangent points (on 1, on 2) of the four common tangents of two disjoint circles."""
    dvec = c2 - c1
    d = float(np.linalg.norm(dvec))
    e, perp = dvec / d, np.array([-dvec[1], dvec[0]]) / d
    out = []
    for s1, s2 in ((1, 1), (1, -1)):
        k = (s1 * r1 - s2 * r2) / d
        for sign in (1, -1):
            normal = k * e + sign * math.sqrt(1.0 - k * k) * perp
            out.append((c1 + s1 * r1 * normal, c2 + s2 * r2 * normal))
    return out


def exact_class_paths(scen, points):
    """Per loop-free class (windings around the hole points ``points`` (H, 2)) its exact
    shortest length among the grown circles and the path (arcs as fine polylines): paths whose
    swept angle around every hole point stays within a full turn all along."""
    centres = [np.asarray(o.center, dtype=float) for o in scen.obstacles]
    radii = [o.radius_m + scen.safety_margin_m for o in scen.obstacles]
    start, goal = np.asarray(scen.start, float), np.asarray(scen.goal, float)
    nodes = [start, goal]
    on_circle = {i: [] for i in range(len(centres))}  # circle -> node indices
    edges = []

    def add(point, circle):
        nodes.append(point)
        on_circle[circle].append(len(nodes) - 1)
        return len(nodes) - 1

    def segment(a, b):
        if _segment_clear(nodes[a], nodes[b], centres, radii) >= -1e-9:
            edges.append((a, b, None))

    segment(0, 1)
    for end in (0, 1):
        for i, (c, r) in enumerate(zip(centres, radii, strict=True)):
            for t in _tangent_points(nodes[end], c, r):
                segment(end, add(t, i))
    for i, j in itertools.combinations(range(len(centres)), 2):
        for ti, tj in _common_tangents(centres[i], radii[i], centres[j], radii[j]):
            segment(add(ti, i), add(tj, j))
    for i, members in on_circle.items():
        order = sorted(members, key=lambda k: math.atan2(*(nodes[k] - centres[i])[::-1]))
        for a, b in zip(order, order[1:] + order[:1], strict=True):
            edges.append((a, b, i))  # counter-clockwise from a to b
    z = np.asarray(points, dtype=float)

    def trace(a, b, circle):
        """Length and polyline (K, 2) of an edge from a to b."""
        p, q = nodes[a], nodes[b]
        if circle is None:
            return float(np.linalg.norm(q - p)), np.array([p, q])
        c, r = centres[circle], radii[circle]
        t0 = math.atan2(*(p - c)[::-1])
        turn = (math.atan2(*(q - c)[::-1]) - t0) % TWO_PI
        ts = t0 + np.linspace(0.0, turn, 65)
        return r * turn, c + r * np.stack([np.cos(ts), np.sin(ts)], axis=1)

    def swept(line):
        return np.array(
            [sum(_angle(u - zz, v - zz) for u, v in itertools.pairwise(line)) for zz in z]
        )

    adjacent = {}
    for a, b, circle in edges:
        length, line = trace(a, b, circle)
        adjacent.setdefault(a, []).append((b, length, swept(line), line))
        adjacent.setdefault(b, []).append((a, length, -swept(line), line[::-1]))
    base = np.array([_angle(start - zz, goal - zz) for zz in z])
    best, out = {}, {}
    heap = [(0.0, 0, 0, np.zeros(len(z)), (start[None],))]
    tie = itertools.count(1)
    while heap:
        dist, _, v, alpha, pieces = heapq.heappop(heap)
        straight = np.array([_angle(start - zz, nodes[v] - zz) for zz in z])
        key = (v, tuple(int(k) for k in np.rint((alpha - straight) / TWO_PI)))
        if key in best:
            continue
        best[key] = dist
        if v == 1:
            turns = tuple(int(k) for k in np.rint((alpha - base) / TWO_PI))
            if dist < out.get(turns, (math.inf,))[0]:
                out[turns] = (dist, np.vstack(pieces))
        for w, length, sweep, line in adjacent.get(v, ()):
            nxt = alpha + sweep
            if np.all(np.abs(nxt) < TWO_PI):
                heapq.heappush(heap, (dist + length, next(tie), w, nxt, (*pieces, line[1:])))
    return out


def exact_class_lengths(scen, points):
    """:func:`exact_class_paths`' lengths."""
    return {turns: length for turns, (length, _) in exact_class_paths(scen, points).items()}


# The tests -----------------------------------------------------------------------------------
def _clearance(points, scen):
    centres = [np.asarray(o.center, dtype=float) for o in scen.obstacles]
    radii = [o.radius_m + scen.safety_margin_m for o in scen.obstacles]
    p = np.asarray(points, dtype=float)
    return min(_segment_clear(a, b, centres, radii) for a, b in itertools.pairwise(p))


def test_the_reference_of_the_issue_scene_has_four_classes_and_the_weave_is_long():
    scen = neck_scene(0.01)
    exact = exact_class_lengths(scen, holes_of(scen).points)
    assert len(exact) == 4
    straight = math.dist(scen.start, scen.goal)
    assert min(exact.values()) == pytest.approx(straight)  # through the gap, straight
    assert max(exact.values()) > 1.5 * straight  # the weave: under one, back through, over


NECKS = [
    dict(gap_m=0.01),  # the issue's scene: 1 cm between the grown circles
    dict(gap_m=0.012, angle_rad=0.4, centre=(0.32, 0.24)),
    dict(gap_m=0.015, angle_rad=-0.5, centre=(0.30, 0.28)),
    dict(gap_m=0.02, angle_rad=1.2, centre=(0.28, 0.30), skew_m=0.0),
    dict(gap_m=0.01, along_m=0.10, skew_m=0.12, angle_rad=0.3),  # start and goal off to the sides
    dict(gap_m=0.006, cell_m=0.005),
    dict(gap_m=0.006, angle_rad=0.7, centre=(0.31, 0.26)),  # narrower than a cell: bridge cells
]


@pytest.mark.parametrize("params", NECKS, ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
def test_the_neck_classes_every_loop_free_class_found_within_one_percent(params):
    scen = neck_scene(**params)
    result = plan_path(scen, alternatives=5)
    assert result.status is PlanStatus.OK
    exact = exact_class_lengths(scen, result.holes.points)
    found = {alt.signature.windings: alt for alt in result.alternatives}
    assert sorted(found) == sorted(exact), params
    for turns, alt in found.items():
        assert alt.signature.loop_free
        assert _clearance(alt.points, scen) >= -1e-6, (params, str(alt.signature))
        assert alt.length >= exact[turns] - 1e-6  # the reference is the shortest
        assert alt.length <= 1.01 * exact[turns], (params, str(alt.signature), exact[turns])


def _random_neck(seed):
    rng = np.random.default_rng(seed)
    return dict(
        gap_m=float(rng.choice([0.003, 0.006, 0.008, 0.01, 0.012, 0.015, 0.02])),
        centre=(float(rng.uniform(0.28, 0.33)), float(rng.uniform(0.23, 0.29))),
        angle_rad=float(rng.uniform(-1.2, 1.2)),
        skew_m=float(rng.uniform(-0.05, 0.05)),
        cell_m=float(rng.choice([0.01, 0.005])),
    )


@pytest.mark.parametrize("seed", range(20))
def test_random_neck_scenes_every_loop_free_class_found_within_one_percent(seed):
    test_the_neck_classes_every_loop_free_class_found_within_one_percent(_random_neck(seed))


@pytest.mark.parametrize("params", NECKS[:2] + NECKS[-1:])
def test_a_required_weaving_class_is_planned(params):
    scen = neck_scene(**params)
    holes = holes_of(scen)
    exact = exact_class_lengths(scen, holes.points)
    weave = max(exact, key=exact.get)
    assert weave == (1, -1)
    sig = _weave(holes)
    result = plan_path(scen, required=str(sig))
    assert result.status is PlanStatus.OK, result.message
    assert result.signature == sig
    assert _clearance(result.points, scen) >= -1e-6
    assert result.length <= 1.01 * exact[weave]


def _weave(holes):
    return holes.signature_of_angles(holes.base_angles + TWO_PI * np.array([1, -1]))


def test_a_neck_the_grid_does_not_open_is_named_in_the_message():
    # A joint-1 limit crosses this map, so no bridge cells are made (tpp.plane.bridges): the
    # 4 mm neck holds no free cell and the weave through it has no path.
    scen = dataclasses.replace(
        neck_scene(0.004), map=MapSpec(size=(0.9, 0.5), resolution_m=0.01, origin=(-0.4, 0.0))
    )
    weave = _weave(holes_of(scen))
    result = plan_path(scen, required=str(weave))
    assert result.status is PlanStatus.NO_PATH
    assert result.message == (
        f"no collision-free path in class {weave}: the class passes between #0 and #1 (their "
        "grown shapes 0.0040 m apart), where the free space's grid (cells of 0.01 m) opens no "
        "passage"
    )
    # The same neck 12 mm wide is open: the weave is planned.
    wide = dataclasses.replace(neck_scene(0.012), map=scen.map)
    assert plan_path(wide, required=str(_weave(holes_of(wide)))).status is PlanStatus.OK


def test_a_class_with_no_path_for_another_reason_keeps_the_plain_message():
    scen = neck_scene(0.01)
    holes = holes_of(scen)
    loop = holes.signature_of_angles(holes.base_angles + TWO_PI * np.array([2, 0]))
    result = plan_path(scen, required=str(loop))
    assert result.status is PlanStatus.NO_PATH
    assert result.message == f"no collision-free path in class {loop}"


def test_the_scenes_lie_in_the_reach_annulus_and_the_map():
    robot = Scara()
    for params in NECKS:
        scen = neck_scene(**params)
        for o in scen.obstacles:
            r = math.hypot(*o.center)
            grown = o.radius_m + scen.safety_margin_m
            assert robot.r_min_m + 0.05 < r - grown and r + grown < robot.r_max_m - 0.05
            assert min(o.center) - grown > 0.05 and max(o.center) + grown < 0.45
        for p in (scen.start, scen.goal):
            assert robot.r_min_m < math.hypot(*p) < robot.r_max_m
