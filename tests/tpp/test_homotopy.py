"""Homotopy classes: holes, signatures, and paths that are the shortest of their class."""

import math

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st

from tests.scenarios import true_shapes
from tpp import NoPathError, free_space, plan
from tpp.core.holes import holes_of
from tpp.plane.visibility import _convex_vertices, free_region
from tpp.problem.scenario import Circle, MapSpec, Rectangle, Scenario

MAP = MapSpec(size=(0.6, 0.6), resolution_m=0.01)


def scenario(obstacles, start=(0.1, 0.3), goal=(0.5, 0.3), margin=0.02):
    return Scenario(
        map=MAP, safety_margin_m=margin, start=start, goal=goal, obstacles=tuple(obstacles)
    )


def exact_class_lengths(scen):
    """Shortest length per class, exactly: Dijkstra on the visibility graph of the polygonal free
    region, augmented with ray crossings counted here (independently of tpp.core.homotopy)."""
    poly = free_region(scen, _robot())
    holes = holes_of(scen)
    rings = [np.asarray(poly.exterior.coords)[:-1]] + [
        np.asarray(r.coords)[:-1] for r in poly.interiors
    ]
    corners = [_convex_vertices(r, i > 0) for i, r in enumerate(rings)]
    nodes = np.vstack([scen.start, scen.goal, *corners])
    i, j = np.triu_indices(nodes.shape[0], k=1)
    lines = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    visible = shapely.covers(poly.buffer(1e-9, quad_segs=1), lines)
    z = holes.points
    graph = nx.DiGraph()

    def crossing(p, q):
        out = []
        for zx, zy in z:
            if (p[0] < zx) == (q[0] < zx):
                out.append(0)
                continue
            y = p[1] + (zx - p[0]) / (q[0] - p[0]) * (q[1] - p[1])
            out.append(0 if y <= zy else (1 if q[0] < zx else -1))
        return np.array(out)

    states = [
        tuple(c)
        for c in np.array(np.meshgrid(*[range(-2, 3)] * len(holes))).reshape(len(holes), -1).T
    ] or [()]
    for a, b in zip(i[visible], j[visible], strict=True):
        w = float(np.linalg.norm(nodes[a] - nodes[b]))
        cab = crossing(nodes[a], nodes[b])
        for c in states:
            for u, v, d in ((a, b, cab), (b, a, -cab)):
                new = tuple(np.array(c) + d) if c else ()
                if all(abs(k) <= 2 for k in new):
                    graph.add_edge((u, c), (v, new), weight=w)
    dist = nx.single_source_dijkstra_path_length(graph, (0, (0,) * len(holes)))
    phi = holes.cut_angles(np.array([scen.start, scen.goal]))
    out = {}
    for (node, c), d in dist.items():
        if node != 1:
            continue
        sig = holes.signature_of_angles(phi[1] - phi[0] + 2 * math.pi * np.array(c, dtype=float))
        if sig.loop_free:
            out[sig] = min(out.get(sig, math.inf), d)
    return out


def _robot():
    from scara import Scara

    return Scara()


@pytest.mark.parametrize("seed", range(6))
def test_one_free_standing_obstacle_gives_exactly_two_classes(seed):
    rng = np.random.default_rng(seed)
    centre = (0.3 + rng.uniform(-0.03, 0.03), 0.3 + rng.uniform(-0.03, 0.03))
    scen = scenario([Circle(centre, float(rng.uniform(0.02, 0.05)))])
    result = plan(scen, alternatives=6)
    sides = sorted(a.signature.sides for a in result.alternatives)
    assert sides == [("L",), ("R",)]
    exact = exact_class_lengths(scen)
    assert len(exact) == 2
    for alt in result.alternatives:
        assert alt.length <= 1.01 * exact[alt.signature]


def test_two_obstacles_one_after_the_other_give_four_classes():
    scen = scenario([Circle((0.22, 0.3), 0.03), Circle((0.38, 0.3), 0.03)])
    result = plan(scen, alternatives=8)
    assert sorted(a.signature.sides for a in result.alternatives) == [
        ("L", "L"),
        ("L", "R"),
        ("R", "L"),
        ("R", "R"),
    ]


def test_two_obstacles_side_by_side_give_above_between_below_first():
    # #0 above the straight line, #1 below it; travelling +x, "above" leaves an obstacle on the
    # right. The fourth combination (above #0, below #1) only exists as a long detour.
    scen = scenario([Circle((0.3, 0.38), 0.03), Circle((0.3, 0.22), 0.03)])
    alts = plan(scen, alternatives=8).alternatives
    assert {a.signature.sides for a in alts[:3]} == {("L", "R"), ("R", "R"), ("L", "L")}
    assert alts[0].signature.sides == ("L", "R")  # between them: the shortest
    assert all(a.length > 1.5 * alts[0].length for a in alts[3:])


@pytest.mark.parametrize("seed", range(8))
def test_each_alternative_is_within_one_percent_of_the_exact_shortest_of_its_class(seed):
    rng = np.random.default_rng(100 + seed)
    obstacles = [
        Circle((float(rng.uniform(0.2, 0.4)), float(rng.uniform(0.2, 0.4))), 0.03),
        Rectangle(
            (float(rng.uniform(0.2, 0.4)), float(rng.uniform(0.2, 0.4))),
            (0.06, 0.03),
            float(rng.uniform(0, math.pi)),
        ),
    ]
    scen = scenario(obstacles)
    result = plan(scen, alternatives=6)
    exact = exact_class_lengths(scen)
    assert len(result.alternatives) == min(6, len(exact))
    for alt in result.alternatives:
        assert alt.signature in exact
        assert alt.length <= 1.01 * exact[alt.signature] + 1e-9, (seed, str(alt.signature))
        assert alt.length >= exact[alt.signature] - 1e-6  # (the exact one is exact)


@pytest.mark.slow
def test_alternatives_over_generated_scenarios_are_distinct_free_and_in_their_class(generated):
    for scen in generated[:60]:
        result = plan(scen, alternatives=5)
        default = plan(scen)
        np.testing.assert_array_equal(result.points, default.points)
        sigs = [a.signature for a in result.alternatives]
        assert len(set(sigs)) == len(sigs)
        assert result.alternatives[0].signature == result.holes.signature(default.points)
        lengths = [a.length for a in result.alternatives[1:]]
        assert lengths == sorted(lengths)
        shapes = true_shapes(scen)
        checker = free_space(scen).checker
        for alt in result.alternatives:
            assert checker.polyline_free(alt.points)
            clear = shapely.distance(shapes, shapely.LineString(alt.points)) if shapes else 1.0
            assert clear >= scen.safety_margin_m - 1e-5
            assert result.holes.signature(alt.points) == alt.signature
            assert alt.signature.loop_free


@given(st.lists(st.tuples(st.floats(0.05, 0.55), st.floats(0.05, 0.55)), min_size=0, max_size=12))
def test_ray_crossings_add_up_to_the_swept_angle(middle):
    scen = scenario([Circle((0.3, 0.3), 0.03), Circle((0.2, 0.45), 0.02)])
    holes = holes_of(scen)
    path = np.array([scen.start, *middle, scen.goal])
    v = path[None] - holes.points[:, None]
    hits = np.linalg.norm(v, axis=-1) < 1e-6
    if hits.any():
        return
    counts = holes.crossings(path[:-1], path[1:]).sum(axis=0)
    np.testing.assert_allclose(
        holes.angles_from_crossings(path[-1], counts), holes.swept(path), atol=1e-9
    )


def test_a_signature_prints_and_parses_back_and_bad_text_names_the_holes():
    scen = scenario([Circle((0.22, 0.3), 0.03, id="left-post"), Circle((0.38, 0.3), 0.03)])
    result = plan(scen, alternatives=4)
    holes = result.holes
    assert holes.names == ("left-post", "#1")
    for alt in result.alternatives:
        assert holes.parse(str(alt.signature)) == alt.signature
    with pytest.raises(ValueError, match="left-post"):
        holes.parse("#1:L")
    with pytest.raises(ValueError, match="expected L, R"):
        holes.parse("left-post:X,#1:L")


def test_a_required_class_and_a_required_side_are_honoured():
    scen = scenario([Circle((0.22, 0.3), 0.03, id="a"), Circle((0.38, 0.3), 0.03, id="b")])
    every = plan(scen, alternatives=8).alternatives
    for alt in every:
        forced = plan(scen, required=str(alt.signature))
        assert forced.signature == alt.signature
        np.testing.assert_allclose(forced.length, alt.length, rtol=1e-9)
    left = plan(scen, sides={"b": "left"})
    assert left.signature.side_of("b") == "left"
    assert left.length == min(a.length for a in every if a.signature.side_of("b") == "left")
    with pytest.raises(ValueError, match="no obstacle 'c'"):
        plan(scen, sides={"c": "left"})


def test_an_obstacle_touching_the_map_side_is_no_hole():
    scen = scenario([Circle((0.3, 0.59), 0.05, id="wall"), Circle((0.3, 0.3), 0.03)])
    holes = holes_of(scen)
    assert holes.names == ("#1",)
    with pytest.raises(ValueError, match="no hole"):
        plan(scen, sides={"wall": "left"})


def test_two_merged_obstacles_are_one_hole():
    scen = scenario([Circle((0.28, 0.3), 0.03, id="a"), Circle((0.33, 0.3), 0.03, id="b")])
    assert holes_of(scen).names == ("a+b",)


def test_a_class_that_winds_round_a_hole_has_no_path():
    scen = scenario([Circle((0.3, 0.3), 0.03, id="post")])
    with pytest.raises(NoPathError, match=r"in class post:L2"):
        plan(scen, required="post:L2")
