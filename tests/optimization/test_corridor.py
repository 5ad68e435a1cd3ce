import itertools

import numpy as np
import pytest

from optimization.core.corridor import CorridorStatus
from optimization.plane.corridor import build_corridor
from scara import Scara
from tests.optimization.cases import (
    EXAMPLE_PATHS,
    channel_scenario,
    example_scenario,
    gap_scenario,
)
from tpp import plan
from tpp.plane.geometry import ObstacleField

ROBOT = Scara()


CASE_NAMES = ["example-roomy", "example-taut", "random-7", "random-11"]


@pytest.mark.parametrize("name", CASE_NAMES)
def test_every_disk_is_free_inside_the_map_and_the_reach(case, name):
    scenario, path = case(name)
    field = ObstacleField.from_scenario(scenario)
    cor = build_corridor(path, scenario, field=field, robot=ROBOT)
    assert cor.ok, cor.detail
    ang = np.linspace(0, 2 * np.pi, 128, endpoint=False)
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    edge = (cor.centers[:, None, :] + cor.radii[:, None, None] * ring[None]).reshape(-1, 2)
    # The distance to any obstacle set is 1-Lipschitz, so every point of disk k is at least
    # distance(c_k) - r_k away.
    slack = field.distance(cor.centers) - cor.radii - scenario.safety_margin_m - cor.epsilon_m
    assert slack.min() >= -1e-12
    assert field.distance(edge).min() >= scenario.safety_margin_m + cor.epsilon_m - 1e-12
    assert np.all(edge >= -1e-12) and np.all(edge <= 0.6 + 1e-12)
    rho = np.hypot(edge[:, 0], edge[:, 1])
    assert rho.min() >= ROBOT.r_min_m - 1e-9
    assert rho.max() <= ROBOT.r_max_m + 1e-9


@pytest.mark.parametrize("name", CASE_NAMES)
def test_consecutive_disks_overlap_and_the_centre_polyline_is_inside(case, name):
    scenario, path = case(name)
    cor = build_corridor(path, scenario)
    gap = np.linalg.norm(np.diff(cor.centers, axis=0), axis=1)
    assert np.all(gap <= 1.4 * np.minimum(cor.radii[:-1], cor.radii[1:]) + 1e-12)
    poly = cor.centre_polyline(scenario.start, scenario.goal)
    lam = np.linspace(0, 1, 50)[:, None]
    inner = np.vstack([a + lam * (b - a) for a, b in itertools.pairwise(poly[1:-1])])
    assert cor.depth(inner).min() >= 0.3 * cor.radii.min() - 1e-12
    assert np.all(np.diff(cor.path_params_m) > 0)


def test_a_path_with_room_is_covered_by_centred_disks():
    scenario, path = example_scenario(), EXAMPLE_PATHS["roomy"]
    seg = np.linspace(0, 1, 400)[:, None]
    dense = np.vstack([a + seg * (b - a) for a, b in itertools.pairwise(path)])
    full = build_corridor(path, scenario, thin=False)
    np.testing.assert_allclose(full.centers, full.path_points, atol=1e-15)  # none pushed
    assert np.all(full.contains(dense))
    for vertex in path:
        assert np.min(np.linalg.norm(full.centers - vertex, axis=1)) < 1e-12
    thin = build_corridor(path, scenario)
    assert thin.num_disks < full.num_disks
    assert np.all(thin.contains(dense, tol=0.25 * scenario.safety_margin_m))


def test_a_taut_path_gets_pushed_disks_that_stay_near_it():
    scenario, path = example_scenario(), EXAMPLE_PATHS["taut"]
    cor = build_corridor(path, scenario, thin=False)
    assert cor.ok
    pushed = np.linalg.norm(cor.centers - cor.path_points, axis=1) > 1e-9
    assert pushed.any()
    assert cor.radii.min() >= 0.005  # pushing grew them well above the 0.2 mm of the path
    # Each disk holds its own path point to epsilon, the path as a whole to the tolerance.
    own = cor.radii - np.linalg.norm(cor.centers - cor.path_points, axis=1)
    assert own.min() >= -cor.epsilon_m - 1e-12
    seg = np.linspace(0, 1, 400)[:, None]
    dense = np.vstack([a + seg * (b - a) for a, b in itertools.pairwise(path)])
    assert np.all(cor.contains(dense, tol=0.25 * scenario.safety_margin_m))
    assert cor.depth(dense).min() < 0  # it does not contain the taut path itself


def test_a_taut_path_through_a_narrow_channel_gets_a_chain_that_fills_the_channel():
    # 4 mm of room in a 10 cm channel, the planner's path touching the margin at both ends: a
    # halving search for the push distance gave neighbouring disks of 0.83 and 2.1 mm whose
    # centres were 1.3 mm apart, so the chain broke (TOO_THIN) and the motion stopped at every
    # vertex of the polyline.
    scenario = channel_scenario(0.004)
    field = ObstacleField.from_scenario(scenario)
    path = plan(scenario).points
    seg = np.linspace(0, 1, 400)[:, None]
    dense = np.vstack([a + seg * (b - a) for a, b in itertools.pairwise(path)])
    assert np.min(np.linalg.norm(dense - [0.30, 0.30], axis=1)) < 0.004  # through the channel
    assert field.polyline_distance(path) - scenario.safety_margin_m < 1e-4  # taut
    cor = build_corridor(path, scenario, field=field)
    assert cor.ok, cor.detail
    assert cor.min_radius_m >= 1e-3  # of the 2 mm - epsilon that fit
    gap = np.linalg.norm(np.diff(cor.centers, axis=0), axis=1)
    assert np.all(gap <= 1.4 * np.minimum(cor.radii[:-1], cor.radii[1:]) + 1e-12)
    edge_slack = field.distance(cor.centers) - cor.radii - scenario.safety_margin_m
    assert edge_slack.min() >= cor.epsilon_m - 1e-12
    assert np.all(cor.contains(dense, tol=0.25 * scenario.safety_margin_m))


def test_a_gap_as_wide_as_the_margins_is_too_thin_not_an_error():
    scenario, path = gap_scenario(6e-4)  # 0.3 mm over the margin on each side
    assert ObstacleField.from_scenario(scenario).polyline_distance(path) >= 0.04
    cor = build_corridor(path, scenario)
    assert cor.status is CorridorStatus.TOO_THIN
    assert not cor.ok
    assert "radius" in cor.detail
    wide_scenario, wide_path = gap_scenario(0.02)
    wide = build_corridor(wide_path, wide_scenario)
    assert wide.ok


def test_region_of_and_contains():
    scenario, path = example_scenario(), EXAMPLE_PATHS["roomy"]
    cor = build_corridor(path, scenario)
    idx = cor.region_of(cor.centers)
    # Each centre lies deepest in its own disk or in a larger neighbour.
    assert np.all(cor.radii[idx] >= cor.radii - 1e-15)
    far = np.array([[0.59, 0.01]])
    assert cor.region_of(far)[0] == -1
    assert not cor.contains(far)[0]
    assert cor.contains(far, tol=1.0)[0]
    expected = max(
        cor.radii[i] - np.linalg.norm(cor.centers[0] - cor.centers[i]) for i in range(cor.num_disks)
    )
    assert cor.depth(cor.centers[:1])[0] == pytest.approx(expected, abs=1e-15)


def test_bad_paths_are_rejected():
    scenario = example_scenario()
    with pytest.raises(ValueError, match="shape"):
        build_corridor(np.zeros((1, 2)), scenario)
    with pytest.raises(ValueError, match="finite"):
        build_corridor(np.array([[0.1, 0.2], [np.nan, 0.3]]), scenario)
    with pytest.raises(ValueError, match="distinct"):
        build_corridor(np.array([[0.2, 0.2], [0.2, 0.2]]), scenario)


def test_the_input_path_is_not_modified():
    scenario, path = example_scenario(), EXAMPLE_PATHS["taut"].copy()
    before = path.copy()
    build_corridor(path, scenario)
    np.testing.assert_array_equal(path, before)


def test_a_corridor_can_be_made_from_centres_and_radii_alone():
    from optimization.plane.corridor import DiskCorridor

    cor = DiskCorridor(np.array([[0.3, 0.3], [0.32, 0.3]]), np.array([0.02, 0.015]))
    assert cor.ok and cor.epsilon_m == 0.0
    np.testing.assert_allclose(cor.path_params_m, [0.0, 0.02])
    assert cor.contains(np.array([[0.31, 0.3]]))[0]
    with pytest.raises(ValueError, match="radii"):
        DiskCorridor(np.zeros((2, 2)), np.ones(3))
