"""Planner properties over many generated scenarios, checked with geometry independent of ours."""

import dataclasses
import math

import networkx as nx
import numpy as np
import pytest
import shapely
from scipy import ndimage

from scara import Scara, reachable
from tests.scenarios import spec_example, true_shapes
from tpp import (
    Method,
    NoPathError,
    PlanStatus,
    PrmFailedError,
    free_space,
    plan,
    plan_path,
    roadmap_networkx,
    skeleton_roadmap,
    tpp_roadmap,
)
from tpp.plane.visibility import shortest_path
from tpp.problem.scenario import Circle, MapSpec, Rectangle, Scenario

ROBOT = Scara()
METHODS = [Method.TPP, Method.TPP_STAR, Method.PRM]


def solve(scenario: Scenario, method: Method, **options):
    """Plan; None only when PRM's samples failed to connect (data, not an error)."""
    result = plan_path(scenario, method, **options)
    if method is Method.PRM and result.status is PlanStatus.PRM_FAILED:
        return None
    assert result.ok, (scenario.name, method, result.message)
    return result


def check_path(scenario: Scenario, points: np.ndarray, tol_m: float = 1e-3) -> None:
    assert points.shape[1] == 2 and points.shape[0] >= 2
    np.testing.assert_array_equal(points[0], scenario.start)
    np.testing.assert_array_equal(points[-1], scenario.goal)
    line = shapely.LineString(points)
    clearance = shapely.distance(true_shapes(scenario), line)
    assert clearance >= scenario.safety_margin_m - tol_m, (scenario.name, clearance)
    # Reachable along the whole length, sampled every 0.5 mm.
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    for a, b, length in zip(points[:-1], points[1:], lengths, strict=True):
        s = np.linspace(0, 1, max(2, math.ceil(length / 5e-4) + 1))[:, None]
        samples = a + s * (b - a)
        assert reachable(ROBOT, samples).all(), (scenario.name, a, b)
        lo, hi = np.array(scenario.map.origin), np.add(scenario.map.origin, scenario.map.size)
        assert np.all((samples >= lo - 1e-6) & (samples <= hi + 1e-6))


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.value)
def test_paths_are_free_exact_at_the_ends_and_repeatable(method, generated):
    failures = 0
    for scenario in generated:
        first = solve(scenario, method)
        if first is None:
            failures += 1
            continue
        check_path(scenario, first.points)
        again = solve(scenario, method)
        np.testing.assert_array_equal(first.points, again.points, err_msg=scenario.name)
        assert first.length == pytest.approx(
            float(np.sum(np.linalg.norm(np.diff(first.points, axis=0), axis=1))), rel=1e-12
        )
    assert failures <= len(generated) // 20  # PRM with 500 samples may miss a narrow passage


@pytest.mark.slow
@pytest.mark.parametrize("waypoints", ["paper", "raw"])
def test_other_waypoint_modes_are_free_too(waypoints, generated):
    for scenario in generated[:40]:
        for method in METHODS:
            result = solve(scenario, method, waypoints=waypoints)
            if result is not None:
                check_path(scenario, result.points)


def test_paper_mode_spaces_points_like_the_paper(generated):
    counts, lengths = [], []
    for scenario in generated[:40]:
        result = plan(scenario, Method.TPP, waypoints="paper")
        counts.append(result.points.shape[0])
        lengths.append(result.length)
        assert np.all(np.linalg.norm(np.diff(result.points, axis=0), axis=1) <= 0.035 + 1e-9)
    # The paper: 13.4 points for 42.9 cm, i.e. about one point per 3.3 cm.
    per_point = np.sum(lengths) / (np.sum(counts) - len(counts))
    assert 0.025 <= per_point <= 0.035


@pytest.mark.slow
def test_every_path_is_no_shorter_than_the_exact_optimum(generated):
    for scenario in generated[:15]:
        optimum, _ = shortest_path(scenario, ROBOT)
        for method in METHODS:
            # The reference's circles are inscribed polygons: it can only be shorter.
            result = solve(scenario, method)
            if result is not None:
                assert result.length >= optimum * (1 - 1e-6), scenario.name


def test_prm_is_repeatable_for_a_seed_and_varies_with_it(generated):
    differs = 0
    for scenario in generated[:20]:
        a = plan_path(scenario, Method.PRM, seed=3)
        b = plan_path(scenario, Method.PRM, seed=3)
        c = plan_path(scenario, Method.PRM, seed=4)
        assert a.status == b.status
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.prm_nodes, b.prm_nodes)
        differs += not np.array_equal(a.prm_nodes, c.prm_nodes)
    assert differs == 20


def test_alpha_zero_is_exactly_tpp_star_and_roadmaps_grow_with_alpha(generated):
    alphas = [0.0, 0.25, 0.5, 1.0, 2.0, 3.5, 4.0, 8.0, 20.0]
    for scenario in generated[:40]:
        space = free_space(scenario, ROBOT)
        skeleton = skeleton_roadmap(space)
        np.testing.assert_array_equal(tpp_roadmap(space, 0.0), skeleton)
        previous = skeleton
        for alpha in alphas:
            roadmap = tpp_roadmap(space, alpha)
            assert not np.any(roadmap & ~space.free), scenario.name
            assert not np.any(previous & ~roadmap), (scenario.name, alpha)
            previous = roadmap
        np.testing.assert_array_equal(tpp_roadmap(space, math.inf), space.free)
        star = plan(scenario, Method.TPP_STAR)
        zero = plan(scenario, Method.TPP, alpha=0.0)
        np.testing.assert_array_equal(star.points, zero.points)


def _holes(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """Label the 4-connected components of the complement, the map border included."""
    padded = np.pad(~mask, 1, constant_values=True)
    return ndimage.label(padded)


def test_every_roadmap_keeps_the_holes_of_the_free_space(generated):
    for scenario in generated[:40]:
        space = free_space(scenario, ROBOT)
        free_labels, n_free = _holes(space.free)
        for alpha in (0.0, 1.0, 4.0):
            road_labels, _ = _holes(tpp_roadmap(space, alpha))
            # Two different holes of the free space never merge in the roadmap's complement.
            owner = {}
            for hole in range(1, n_free + 1):
                ids = np.unique(road_labels[free_labels == hole])
                assert ids.size == 1
                assert owner.setdefault(int(ids[0]), hole) == hole, (scenario.name, alpha)


@pytest.mark.slow
def test_graph_path_length_never_grows_with_alpha(generated):
    for scenario in generated[:60]:
        space = free_space(scenario, ROBOT)
        lengths = []
        for alpha in (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0):
            r = plan_path(scenario, Method.TPP, alpha=alpha, space=space, waypoints="raw")
            assert r.ok
            lengths.append(r.length)
        assert np.all(np.diff(lengths) <= 1e-12), (scenario.name, lengths)


def test_our_dijkstra_matches_networkx_on_the_roadmap(generated):
    from scipy.sparse.csgraph import dijkstra

    from tpp.core.roadmap import grid_graph

    for scenario in generated[:5]:
        space = free_space(scenario, ROBOT)
        roadmap = tpp_roadmap(space, 4.0)
        graph, cells = grid_graph(roadmap, space)
        g = roadmap_networkx(space, roadmap)
        source = (int(cells[0, 0]), int(cells[0, 1]))
        ours = dijkstra(graph, directed=False, indices=0)
        theirs = nx.single_source_dijkstra_path_length(g, source)
        for i in range(0, cells.shape[0], 7):
            key = (int(cells[i, 0]), int(cells[i, 1]))
            if key in theirs:
                assert ours[i] == pytest.approx(theirs[key], abs=1e-12)
            else:
                assert math.isinf(ours[i])


def example(**changes) -> Scenario:
    return dataclasses.replace(spec_example(), **changes)


def test_empty_map_gives_the_straight_line():
    scenario = example(obstacles=(), goal=(0.40, 0.45))
    for method in METHODS:
        result = plan(scenario, method)
        np.testing.assert_array_equal(result.points, [scenario.start, scenario.goal])


def test_a_walled_off_goal_raises_no_path_for_every_method():
    wall = Circle((0.42, 0.33), 0.09)  # goal sits in a ring-shaped pocket? no: inside a moat
    ring = tuple(
        Circle((0.42 + 0.1 * math.cos(a), 0.33 + 0.1 * math.sin(a)), 0.02)
        for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
    )
    scenario = example(obstacles=ring)
    del wall
    for method in METHODS:
        result = plan_path(scenario, method)
        assert result.status is PlanStatus.NO_PATH
        with pytest.raises(NoPathError) as info:
            plan(scenario, method)
        assert not isinstance(info.value, PrmFailedError)
        assert not isinstance(info.value, ValueError)


def test_prm_failure_is_reported_as_prm_failed():
    # A single narrow door: PRM with few samples rarely gets through; TPP does.
    # Walls x in [0.29, 0.31], y < 0.25 and y > 0.34: the door is 1 cm wide after the margins.
    door = (Rectangle((0.30, 0.025), (0.02, 0.45), 0.0), Rectangle((0.30, 0.47), (0.02, 0.26), 0.0))
    scenario = example(obstacles=door, goal=(0.45, 0.25))
    assert plan(scenario, Method.TPP).ok
    statuses = {plan_path(scenario, Method.PRM, seed=s).status for s in range(10)}
    assert PlanStatus.PRM_FAILED in statuses
    assert PlanStatus.NO_PATH not in statuses


def test_start_exactly_on_the_margin_is_planned():
    # Start 4 cm from a circle's edge: exactly on the margin, which counts as free.
    scenario = example(obstacles=(Circle((0.15, 0.25), 0.06),))
    for method in METHODS:
        check_path(scenario, plan(scenario, method).points)


def test_planning_does_not_modify_the_scenario():
    scenario = example()
    snapshot = dataclasses.replace(scenario)
    plan(scenario, Method.TPP)
    assert scenario == snapshot


def test_bad_parameters_raise_value_errors():
    scenario = example()
    with pytest.raises(ValueError, match="alpha"):
        plan(scenario, Method.TPP, alpha=-1.0)
    with pytest.raises(ValueError, match="alpha"):
        plan(scenario, Method.TPP, alpha=float("nan"))
    with pytest.raises(ValueError):
        plan(scenario, "rrt")
    with pytest.raises(ValueError, match="waypoints"):
        plan(scenario, Method.TPP, waypoints="dense")


def test_fine_grid_gives_a_path_as_good():
    scenario = example(map=MapSpec(size=(0.60, 0.60), resolution_m=0.002))
    coarse = plan(example(), Method.TPP)
    fine = plan(scenario, Method.TPP)
    check_path(scenario, fine.points)
    assert fine.length <= coarse.length * 1.01
