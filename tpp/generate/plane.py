"""Random scenarios after the paper's table 3.

60 cm x 60 cm map with 1 cm cells, six obstacles of mixed shapes (circles, rotated rectangles,
triangles, other convex polygons), a 4 cm safety margin, start fixed at (0.15, 0.15) m and the
goal uniform in the free reachable workspace, connected to the start. Everything is drawn from
one ``numpy.random.Generator`` seeded by the caller, so a seed fixes the whole list.
"""

from __future__ import annotations

import math

import numpy as np

from scara import Scara
from tpp.paper import TABLE3_MAP, TABLE3_MARGIN_M, TABLE3_OBSTACLES, TABLE3_START
from tpp.plane.free import FreeChecker
from tpp.problem.scenario import Circle, Obstacle, Polygon, Rectangle, Scenario

__all__ = ["random_obstacle", "random_scenario", "random_scenarios"]

#: Goals closer than this to the start are redrawn (the paper's paths are ~43 cm) [m].
MIN_GOAL_DISTANCE_M = 0.20
_KINDS = ("circle", "rectangle", "triangle", "polygon")


def random_obstacle(kind: str, center: tuple[float, float], rng: np.random.Generator) -> Obstacle:
    """One obstacle of the given kind at ``center``, drawn as in table 3 (module docstring)."""
    if kind == "circle":
        return Circle(center=center, radius_m=round(float(rng.uniform(0.02, 0.045)), 4))
    if kind == "rectangle":
        size = (round(float(rng.uniform(0.03, 0.10)), 4), round(float(rng.uniform(0.02, 0.06)), 4))
        return Rectangle(
            center=center, size=size, angle_rad=round(float(rng.uniform(0, math.pi)), 4)
        )
    count = 3 if kind == "triangle" else int(rng.integers(4, 7))
    # A convex polygon: sorted angles on a jittered circle are always simple.
    gaps = rng.uniform(0.5, 1.5, size=count)
    angles = float(rng.uniform(0, 2 * math.pi)) + np.cumsum(gaps / gaps.sum() * 2 * math.pi)
    radii = rng.uniform(0.025, 0.05, size=count)
    verts = tuple(
        (round(center[0] + r * math.cos(a), 4), round(center[1] + r * math.sin(a), 4))
        for a, r in zip(angles, radii, strict=True)
    )
    return Polygon(vertices_m=verts)


def random_scenario(
    rng: np.random.Generator | int, *, robot: Scara | None = None, name: str | None = None
) -> Scenario:
    """Draw one scenario per the paper's table 3 whose goal is reachable from the start.

    Parameters
    ----------
    rng : numpy.random.Generator or int
        The random source (an int seeds a new generator).
    """
    from tpp.core.plan import Method, PlanStatus
    from tpp.plane.planner import plan_path

    rng = np.random.default_rng(rng)
    robot = robot or Scara()
    w, h = TABLE3_MAP.size
    while True:
        kinds = [_KINDS[i % 4] for i in range(TABLE3_OBSTACLES)]
        rng.shuffle(kinds)
        obstacles: list[Obstacle] = []
        for kind in kinds:
            center = (
                round(float(rng.uniform(0.05, w - 0.05)), 4),
                round(float(rng.uniform(0.05, h - 0.05)), 4),
            )
            obstacles.append(random_obstacle(kind, center, rng))
        base = Scenario(
            map=TABLE3_MAP,
            safety_margin_m=TABLE3_MARGIN_M,
            start=TABLE3_START,
            goal=TABLE3_START,
            obstacles=tuple(obstacles),
            name=name,
        )
        checker = FreeChecker.from_scenario(base, robot)
        if not checker.points_free(np.array(TABLE3_START)):
            continue
        for _ in range(200):
            goal = (round(float(rng.uniform(0, w)), 4), round(float(rng.uniform(0, h)), 4))
            if math.dist(goal, TABLE3_START) < MIN_GOAL_DISTANCE_M:
                continue
            if not checker.points_free(np.array(goal)):
                continue
            candidate = Scenario(
                map=TABLE3_MAP,
                safety_margin_m=TABLE3_MARGIN_M,
                start=TABLE3_START,
                goal=goal,
                obstacles=base.obstacles,
                name=name,
            )
            if plan_path(candidate, Method.TPP_STAR, robot=robot).status is PlanStatus.OK:
                return candidate
            # Not connected to the start: draw another goal in the same layout.


def random_scenarios(count: int, seed: int, *, robot: Scara | None = None) -> list[Scenario]:
    """Draw ``count`` scenarios from one generator seeded with ``seed``."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count!r}")
    rng = np.random.default_rng(seed)
    return [
        random_scenario(rng, robot=robot, name=f"table3-seed{seed}-{i:03d}") for i in range(count)
    ]
