"""Hand-made scenarios and collision-free paths for the optimisation tests."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from scara import Scara, reachable
from tests.scenarios import spec_example
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Circle, MapSpec, Rectangle, Scenario

ROBOT = Scara()


def example_scenario() -> Scenario:
    """The interface spec's example scenario."""
    return spec_example()


#: Paths around the example's circle: one with room (5 mm over the margin), one taut (0.2 mm).
EXAMPLE_PATHS = {
    "roomy": np.array([[0.15, 0.15], [0.36, 0.215], [0.42, 0.33]]),
    "taut": np.array([[0.15, 0.15], [0.32, 0.19], [0.42, 0.33]]),
}


def gap_scenario(gap_over_margins_m: float) -> tuple[Scenario, np.ndarray]:
    """Two disks whose gap is ``2 * margin + gap_over_margins_m``; a path straight through it."""
    margin, radius = 0.04, 0.03
    half = margin + gap_over_margins_m / 2 + radius
    scenario = Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=margin,
        start=(0.30, 0.12),
        goal=(0.30, 0.48),
        obstacles=(Circle((0.30 - half, 0.30), radius), Circle((0.30 + half, 0.30), radius)),
        name="gap",
    )
    return scenario, np.array([scenario.start, scenario.goal])


def channel_scenario(gap_over_margins_m: float = 0.004) -> Scenario:
    """A 10 cm long channel at 45 degrees between two bars, ``2 * margin + gap`` wide.

    Start and goal sit 4 cm to either side of the channel's axis, so the shortest path crosses it
    diagonally and, pulled taut by the planner, touches the margin at the channel's ends: a
    passage with only ``gap / 2`` of room for the corridor's disks on a path with none.
    """
    margin, length, width = 0.04, 0.10, 0.02
    d = np.array([1.0, 1.0]) / math.sqrt(2.0)
    n = np.array([-d[1], d[0]])
    c = np.array([0.30, 0.30])
    off = margin + gap_over_margins_m / 2 + width / 2
    start, goal = c - 0.17 * d - 0.04 * n, c + 0.17 * d + 0.04 * n

    def xy(p: np.ndarray) -> tuple[float, float]:
        return (float(p[0]), float(p[1]))

    return Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=margin,
        start=xy(start),
        goal=xy(goal),
        obstacles=(
            Rectangle(xy(c + off * n), (length, width), math.pi / 4),
            Rectangle(xy(c - off * n), (length, width), math.pi / 4),
        ),
        name="channel",
    )


def _path_clear(scenario: Scenario, field: ObstacleField, path: np.ndarray) -> bool:
    if field.polyline_distance(path) < scenario.safety_margin_m:
        return False
    lam = np.linspace(0.0, 1.0, 100)[:, None]
    pts = np.vstack([a + lam * (b - a) for a, b in itertools.pairwise(path)])
    rho = np.hypot(pts[:, 0], pts[:, 1])
    return bool(
        np.all(rho > ROBOT.r_min_m + 2e-3)
        and np.all(rho < ROBOT.r_max_m - 2e-3)
        and np.all((pts > 0.0) & (pts < 0.6))
    )


def random_case(seed: int) -> tuple[Scenario, np.ndarray]:
    """Three random disks and a rectangle; start and goal >= 20 cm apart; a clear straight or
    one-waypoint path (the shortest through a 1 cm grid of waypoints)."""
    rng = np.random.default_rng(seed)
    while True:
        obstacles = [
            Circle((float(x), float(y)), float(r))
            for x, y, r in zip(
                rng.uniform(0.1, 0.5, 3),
                rng.uniform(0.1, 0.5, 3),
                rng.uniform(0.02, 0.04, 3),
                strict=True,
            )
        ]
        obstacles.append(
            Rectangle(tuple(rng.uniform(0.1, 0.5, 2)), (0.05, 0.03), float(rng.uniform(0, 3)))
        )
        base = Scenario(
            map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
            safety_margin_m=0.04,
            start=(0.0, 0.0),
            goal=(0.0, 0.0),
            obstacles=tuple(obstacles),
        )
        field = ObstacleField.from_scenario(base)
        cand = rng.uniform(0.05, 0.55, size=(200, 2))
        ok = (field.distance(cand) > 0.045) & reachable(ROBOT, cand)
        rho = np.hypot(cand[:, 0], cand[:, 1])
        free = cand[ok & (rho > ROBOT.r_min_m + 0.01) & (rho < ROBOT.r_max_m - 0.01)]
        if free.shape[0] < 2:
            continue
        start, goal = free[0], free[1]
        if np.linalg.norm(goal - start) < 0.2:
            continue
        scenario = Scenario(
            map=base.map,
            safety_margin_m=0.04,
            start=(float(start[0]), float(start[1])),
            goal=(float(goal[0]), float(goal[1])),
            obstacles=base.obstacles,
            name=f"random-{seed}",
        )
        straight = np.array([start, goal])
        if _path_clear(scenario, field, straight):
            return scenario, straight
        xs = np.arange(0.005, 0.6, 0.01)
        grid = np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
        cost = np.linalg.norm(grid - start, axis=1) + np.linalg.norm(grid - goal, axis=1)
        for k in np.argsort(cost)[:300]:
            path = np.array([start, grid[k], goal])
            if _path_clear(scenario, field, path):
                return scenario, path


@functools.cache
def named_case(name: str) -> tuple[Scenario, np.ndarray]:
    """A (scenario, path) case by name, built on first use: ``example-roomy``, ``example-taut``
    (the spec's example with :data:`EXAMPLE_PATHS`) or ``random-SEED`` (:func:`random_case`)."""
    kind, _, arg = name.partition("-")
    if kind == "example":
        return example_scenario(), EXAMPLE_PATHS[arg]
    if kind == "random":
        return random_case(int(arg))
    raise KeyError(f"unknown case {name!r}")
