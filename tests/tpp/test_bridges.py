"""Necks narrower than a cell: bridge cells open them, and only when the true geometry does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tpp import plan_path
from tpp.plane.geometry import ObstacleField
from tpp.plane.space import free_space
from tpp.plane.visibility import shortest_path
from tpp.problem.scenario import Circle, MapSpec, Polygon, Scenario

MARGIN = 0.04
RADIUS = 0.03
HALF = 0.12  # start and goal lie this far on either side of the neck [m]
SHIFT = 0.03  # and this far along it, so that the path has to bend in the neck [m]


def neck(gap_m: float, rng: np.random.Generator) -> tuple[Scenario, np.ndarray]:
    """Two circles whose grown shapes leave ``gap_m`` between them; start and goal across.

    The neck's middle and direction are drawn at random, so it falls anywhere on the grid.
    Returns the scenario and the two circle centres.
    """
    mid = np.array([0.33, 0.30]) + rng.uniform(-0.02, 0.02, 2)
    angle = rng.uniform(0, math.pi)
    u = np.array([math.cos(angle), math.sin(angle)])  # from one centre to the other
    n = np.array([-u[1], u[0]])  # across the neck
    half_span = RADIUS + MARGIN + gap_m / 2
    centres = np.array([mid - half_span * u, mid + half_span * u])
    scenario = Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=MARGIN,
        start=tuple(float(v) for v in mid - HALF * n + SHIFT * u),
        goal=tuple(float(v) for v in mid + HALF * n + SHIFT * u),
        obstacles=tuple(Circle((float(c[0]), float(c[1])), RADIUS) for c in centres),
        name="neck",
    )
    return scenario, centres


def clearance(points: np.ndarray, centres: np.ndarray) -> float:
    """Smallest distance from the polyline to the circles, in closed form."""
    a, b = points[:-1], points[1:]
    worst = math.inf
    for c in centres:
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", c - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        d = np.linalg.norm(a + t[:, None] * ab - c, axis=1) - RADIUS
        worst = min(worst, float(d.min()))
    return worst


@pytest.mark.parametrize("method", ["tpp", "tpp-star"])
def test_a_neck_open_by_half_a_millimetre_is_used(method: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(25):
        scenario, centres = neck(5e-4, rng)
        result = plan_path(scenario, method)
        assert result.ok
        # Bending in the neck is the optimum; going around is > 20 % longer.
        assert result.length <= 1.02 * 2 * math.hypot(HALF, SHIFT)
        assert clearance(result.points, centres) >= MARGIN - 1e-9


def test_a_neck_closed_by_a_tenth_of_a_millimetre_is_not_used() -> None:
    rng = np.random.default_rng(8)
    for _ in range(25):
        scenario, centres = neck(-1e-4, rng)
        space = free_space(scenario)
        for method in ("tpp", "tpp-star", "prm"):
            result = plan_path(scenario, method, space=space)
            if result.ok:
                assert result.length > 1.2 * 2 * math.hypot(HALF, SHIFT)
                assert clearance(result.points, centres) >= MARGIN - 1e-9


def test_bridge_nodes_are_free_and_inside_their_cells() -> None:
    rng = np.random.default_rng(9)
    for _ in range(10):
        scenario, _ = neck(3e-4, rng)
        space = free_space(scenario)
        cells = np.argwhere(space.bridges)
        assert cells.size, "a neck narrower than a cell needs bridge cells"
        nodes = space.nodes(cells)
        assert space.checker.points_free(nodes).all()
        centres = space.grid.centers()[cells[:, 0], cells[:, 1]]
        assert np.all(np.abs(nodes - centres) <= space.grid.cell / 2 + 1e-12)
        assert not space.checker.points_free(centres).any()  # the centres themselves are not


def test_only_deep_pockets_can_pinch_the_free_space_alone() -> None:
    def field(*vertices: tuple[float, float]) -> ObstacleField:
        scenario = Scenario(
            map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
            safety_margin_m=MARGIN,
            start=(0.15, 0.15),
            goal=(0.5, 0.5),
            obstacles=(Polygon(tuple(vertices)),),
        )
        return ObstacleField.from_scenario(scenario)

    square = field((0.3, 0.3), (0.35, 0.3), (0.35, 0.35), (0.3, 0.35))
    dent = field((0.3, 0.3), (0.35, 0.3), (0.33, 0.32), (0.35, 0.35), (0.3, 0.35))
    u_shape = field(
        (0.30, 0.30), (0.50, 0.30), (0.50, 0.50), (0.30, 0.50), (0.30, 0.48),
        (0.48, 0.48), (0.48, 0.32), (0.30, 0.32),
    )  # fmt: skip
    assert not square.self_necks(MARGIN)
    assert not dent.self_necks(MARGIN)  # a 2 cm dent is filled by the 4 cm margin
    assert u_shape.self_necks(MARGIN)


@pytest.mark.parametrize("gap_m", [6e-4, -2e-4])
def test_a_cup_with_a_thin_mouth_is_entered_only_when_it_is_open(gap_m: float) -> None:
    # A cup whose mouth, 2 * margin + gap wide, is the only way to a goal inside it, off the
    # mouth's axis; the mouth lies between rows of cell centres.
    mouth = 2 * MARGIN + gap_m
    x0, x1, y0, y1, wall = 0.25, 0.50, 0.2027, 0.4527, 0.02
    top = (y0 + y1) / 2 + mouth / 2
    bottom = (y0 + y1) / 2 - mouth / 2
    cup = Polygon(
        (
            (x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, top), (x0 + wall, top),
            (x0 + wall, y1 - wall), (x1 - wall, y1 - wall), (x1 - wall, y0 + wall),
            (x0 + wall, y0 + wall), (x0 + wall, bottom), (x0, bottom),
        )
    )  # fmt: skip
    scenario = Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=MARGIN,
        start=(0.12, (y0 + y1) / 2 + 0.0013),
        goal=(0.40, 0.39),
        obstacles=(cup,),
    )
    space = free_space(scenario)
    for method in ("tpp", "tpp-star"):
        result = plan_path(scenario, method, space=space)
        assert result.ok == (gap_m > 0)
        if result.ok:
            assert result.length <= 1.02 * shortest_path(scenario)[0]
            field = ObstacleField.from_scenario(scenario)
            assert field.polyline_distance(result.points) >= MARGIN - 1e-9
