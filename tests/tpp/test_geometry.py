"""Exact distances and segment tests against independent shapely (GEOS) geometry."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely

from scara import Scara
from tpp.generate.plane import random_scenarios
from tpp.plane.geometry import ObstacleField, point_segment_distance
from tpp.plane.space import free_space
from tpp.problem.scenario import Circle, MapSpec, Polygon, Scenario

ROBOT = Scara()


def _scenarios() -> list[Scenario]:
    """Generated scenes plus one with a non-convex polygon, a concave dent and a sliver."""
    odd = Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=0.03,
        start=(0.15, 0.15),
        goal=(0.5, 0.45),
        obstacles=(
            Polygon(((0.30, 0.30), (0.50, 0.30), (0.50, 0.50), (0.47, 0.50), (0.47, 0.33))),
            Polygon(((0.2, 0.4), (0.28, 0.4), (0.24, 0.43), (0.28, 0.46), (0.2, 0.46))),
            Circle((0.42, 0.18), 0.03),
        ),
        name="non-convex",
    )
    return [*random_scenarios(12, 31), odd]


def _reference(field: ObstacleField, p: np.ndarray) -> np.ndarray:
    """Distance to the obstacles, one shapely query per shape."""
    d = np.full(p.shape[0], np.inf)
    for poly in field.parts:
        d = np.minimum(d, shapely.distance(poly, shapely.points(p)))
    for c, r in zip(field.centers, field.radii, strict=True):
        d = np.minimum(d, np.maximum(np.hypot(*(p - c).T) - r, 0.0))
    return d


@pytest.mark.parametrize("scenario", _scenarios(), ids=lambda s: str(s.name))
def test_point_distances_match_geos(scenario: Scenario) -> None:
    field = ObstacleField.from_scenario(scenario)
    rng = np.random.default_rng(1)
    for n in (1, 7, 300, 5000):  # small batches and the obstacle-by-obstacle path
        p = rng.uniform(-0.05, 0.65, (n, 2))
        np.testing.assert_allclose(field.distance(p), _reference(field, p), rtol=0, atol=1e-12)
    p = rng.uniform(0, 0.6, (400, 2))
    per_shape = field.shape_distances(p)
    assert per_shape.shape == (field.radii.size + field.parts.size, p.shape[0])
    circles = zip(field.centers, field.radii, strict=True)
    expect = [np.maximum(np.hypot(*(p - c).T) - r, 0.0) for c, r in circles]
    expect += [shapely.distance(poly, shapely.points(p)) for poly in field.parts]
    np.testing.assert_allclose(per_shape, np.array(expect), rtol=0, atol=1e-12)


@pytest.mark.parametrize("scenario", _scenarios(), ids=lambda s: str(s.name))
def test_grid_distances_are_the_two_nearest_shapes(scenario: Scenario) -> None:
    field = ObstacleField.from_scenario(scenario)
    xs = (np.arange(60) + 0.5) * 0.01
    ys = (np.arange(48) + 0.5) * 0.0125
    cap = 0.06
    d1, d2 = field.two_nearest_on_grid(xs, ys, max_distance=cap)
    p = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    each = np.sort(field.shape_distances(p), axis=0).reshape(-1, ys.size, xs.size)
    for got, want in ((d1, each[0]), (d2, each[1])):
        near = want < cap
        np.testing.assert_allclose(got[near], want[near], rtol=0, atol=1e-12)
        assert np.all(got[~near] >= cap - 1e-12)


@pytest.mark.parametrize("scenario", _scenarios(), ids=lambda s: str(s.name))
def test_segment_test_matches_an_independent_check(scenario: Scenario) -> None:
    checker = free_space(scenario, ROBOT).checker
    rng = np.random.default_rng(2)
    for n, spread in itertools.product((1, 40, 2000), (0.005, 0.05)):
        a = rng.uniform(0, 0.6, (n, 2))
        b = a + rng.normal(0, spread, (n, 2))
        lo, hi = checker.bounds
        ok = np.all((a >= lo) & (a <= hi) & (b >= lo) & (b <= hi), axis=1)
        ok &= (np.hypot(*a.T) <= ROBOT.r_max_m + 1e-6) & (np.hypot(*b.T) <= ROBOT.r_max_m + 1e-6)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        for poly in checker.field.parts:
            ok &= shapely.distance(poly, lines) >= scenario.safety_margin_m
        for c, r in zip(checker.field.centers, checker.field.radii, strict=True):
            ok &= point_segment_distance(c, a, b) >= r + scenario.safety_margin_m
        ok &= point_segment_distance(np.zeros(2), a, b) >= ROBOT.r_min_m - 1e-6
        np.testing.assert_array_equal(checker.segments_free(a, b), ok)
