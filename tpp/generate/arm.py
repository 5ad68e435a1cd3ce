"""Random version-2 scenarios: table-3 maps with obstacle heights, for the whole arm.

The map, obstacle shapes, margin and start position are those of :mod:`tpp.generate.plane` (the
paper's table 3); every obstacle gets a height uniform in ``[0.02, 0.5]`` m and is redrawn while
it touches the base column; start and goal get tool-tip heights uniform in the quill's range
``[0.02, 0.22]`` m, and the goal is uniform in the map, at least 0.2 m from the start, where the
arm can be at rest (a free configuration on either elbow branch). Unlike version 1, the goal
need not be connected to the start: some scenarios have no path, and a planner must say so.
Everything comes from one ``numpy.random.Generator``, so a seed fixes the whole list.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from scara import Scara
from tpp.errors import ScenarioError
from tpp.generate.plane import MIN_GOAL_DISTANCE_M, random_obstacle
from tpp.load import parse_scenario
from tpp.paper import TABLE3_MAP, TABLE3_MARGIN_M, TABLE3_OBSTACLES, TABLE3_START
from tpp.problem.scenario import Obstacle
from tpp.problem.scenario3d import Scenario3D

__all__ = ["HEIGHT_RANGE_M", "random_layout3d", "random_scenario3d", "random_scenarios3d"]

#: Obstacle heights [m].
HEIGHT_RANGE_M = (0.02, 0.5)
_KINDS = ("circle", "rectangle", "triangle", "polygon")


def _tip_z(rng: np.random.Generator, robot: Scara) -> float:
    top = robot.bodies.tip_height_m
    return round(float(rng.uniform(top - robot.d3_max_m, top)), 4)


def random_layout3d(
    rng: np.random.Generator, robot: Scara, heights: tuple[float, float] = HEIGHT_RANGE_M
) -> tuple[Obstacle, ...]:
    """Table 3's obstacles, each with a height uniform in ``heights`` [m] and clear of the base
    column (redrawn while it is not)."""
    w, h = TABLE3_MAP.size
    clear = robot.bodies.base.radius_m
    kinds = [_KINDS[i % 4] for i in range(TABLE3_OBSTACLES)]
    rng.shuffle(kinds)
    obstacles: list[Obstacle] = []
    for kind in kinds:
        while True:
            center = (
                round(float(rng.uniform(0.05, w - 0.05)), 4),
                round(float(rng.uniform(0.05, h - 0.05)), 4),
            )
            shape = random_obstacle(kind, center, rng)
            height = round(float(rng.uniform(*heights)), 4)
            # Off the base column (a disk about the origin) with room to spare.
            if math.hypot(*center) > clear + 0.06:
                obstacles.append(dataclasses.replace(shape, height_m=height))
                break
    return tuple(obstacles)


def random_scenario3d(
    rng: np.random.Generator | int, *, robot: Scara | None = None, name: str | None = None
) -> Scenario3D:
    """Draw one version-2 scenario (module docstring); it passes the file format's checks."""
    rng = np.random.default_rng(rng)
    robot = robot or Scara()
    w, h = TABLE3_MAP.size
    while True:
        obstacles = random_layout3d(rng, robot)
        start = (*TABLE3_START, _tip_z(rng, robot))
        for _ in range(200):
            goal_xy = (round(float(rng.uniform(0, w)), 4), round(float(rng.uniform(0, h)), 4))
            if math.dist(goal_xy, TABLE3_START) < MIN_GOAL_DISTANCE_M:
                continue
            candidate = Scenario3D(
                map=TABLE3_MAP,
                safety_margin_m=TABLE3_MARGIN_M,
                start=start,
                goal=(*goal_xy, _tip_z(rng, robot)),
                obstacles=obstacles,
                name=name,
            )
            try:
                parsed = parse_scenario(candidate.to_json(), robot=robot)
                assert isinstance(parsed, Scenario3D)
                return parsed
            except ScenarioError as exc:
                if str(exc).startswith("start") or str(exc).startswith("obstacles"):
                    break  # the layout itself does not work: draw another
        # No free start, or no free goal in 200 draws: draw another layout.


def random_scenarios3d(count: int, seed: int, *, robot: Scara | None = None) -> list[Scenario3D]:
    """Draw ``count`` version-2 scenarios from one generator seeded with ``seed``."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count!r}")
    rng = np.random.default_rng(seed)
    return [
        random_scenario3d(rng, robot=robot, name=f"arm3d-seed{seed}-{i:03d}") for i in range(count)
    ]
