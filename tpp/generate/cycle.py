"""Random pick-and-place cycles (version 2): table-3 maps with low obstacles and 2-4 stations.

The map, margin and obstacle shapes are those of :mod:`tpp.generate.arm` (the paper's table 3,
drawn by :func:`tpp.generate.plane.random_obstacle`, kept off the base column the same way), but
every obstacle is low, its height uniform in ``LOW_HEIGHT_RANGE_M``, so that the arm can lift the
tool over it and legs usually have a path (not always: a planner must say when one has none). The
cycle draws ``depart_m`` and ``approach_m`` uniform in ``[0, 0.03]`` m and is closed with
probability 3/4; its stations (a count uniform in ``stations``) are tool-tip points uniform in
the map with z uniform in the quill's stroke below the highest depart, approach or lift, each a
free configuration on either elbow branch and at least ``MIN_STATION_DISTANCE_M`` in plan view
from every other station. Each station dwells uniform in ``[0, 0.3]`` s and, with probability
3/4, sets a payload uniform in ``[0, 2]`` kg (else keeps what was carried). Everything comes from
one ``numpy.random.Generator``, so a seed fixes the whole list, and every scenario is returned
as :func:`tpp.load.parse_scenario` reads its JSON.
"""

from __future__ import annotations

import math

import numpy as np

from scara import Scara
from tpp.cspace.checker import ArmChecker
from tpp.cspace.validate import end_reason
from tpp.generate.arm import random_layout3d
from tpp.load import parse_scenario
from tpp.paper import TABLE3_MAP, TABLE3_MARGIN_M
from tpp.problem.cycle import Cycle, CycleScenario, Station
from tpp.problem.scenario import Obstacle
from tpp.problem.scenario3d import Scenario3D

__all__ = [
    "LOW_HEIGHT_RANGE_M",
    "MIN_STATION_DISTANCE_M",
    "RISE_RANGE_M",
    "random_cycle_scenario",
    "random_cycle_scenarios",
]

#: Obstacle heights [m]: low enough to lift the tool over (the tip reaches 0.22 m).
LOW_HEIGHT_RANGE_M = (0.02, 0.12)
#: Stations closer than this in plan view are redrawn [m].
MIN_STATION_DISTANCE_M = 0.15
#: ``depart_m`` and ``approach_m`` [m].
RISE_RANGE_M = (0.0, 0.03)
#: Draws of one station's point before the layout is redrawn.
_STATION_DRAWS = 200


def _layout(rng: np.random.Generator, robot: Scara) -> tuple[Obstacle, ...]:
    """Table 3's obstacles with low heights, each clear of the base column."""
    return random_layout3d(rng, robot, LOW_HEIGHT_RANGE_M)


def _station_point(
    rng: np.random.Generator,
    robot: Scara,
    checker: ArmChecker,
    others: list[tuple[float, float, float]],
    z_max: float,
) -> tuple[float, float, float] | None:
    """A free tool-tip point far enough from ``others``, or None after ``_STATION_DRAWS``."""
    w, h = TABLE3_MAP.size
    z_min = robot.bodies.tip_height_m - robot.d3_max_m
    for _ in range(_STATION_DRAWS):
        xy = (round(float(rng.uniform(0, w)), 4), round(float(rng.uniform(0, h)), 4))
        # 0.1 mm inside the range, so that rounding to 0.1 mm keeps z in it.
        z = round(float(rng.uniform(z_min + 1e-4, z_max - 1e-4)), 4)
        if any(math.dist(xy, p[:2]) < MIN_STATION_DISTANCE_M for p in others):
            continue
        point = (*xy, z)
        if end_reason(checker, robot, point, None) is None:
            return point
    return None


def random_cycle_scenario(
    rng: np.random.Generator | int,
    *,
    robot: Scara | None = None,
    stations: tuple[int, int] = (2, 4),
    lift_m: float = 0.0,
    name: str | None = None,
) -> CycleScenario:
    """Draw one pick-and-place scenario (module docstring); it passes the file format's checks.

    Parameters
    ----------
    rng : numpy.random.Generator or int
        The random source (an int seeds a new generator).
    robot : Scara, keyword-only
        Default ``Scara()``.
    stations : (int, int), keyword-only
        The fewest and the most stations, both included; at least 2.
    lift_m : float, keyword-only
        The cycle's ``lift_m`` [m] (0.025 m: the industry's standard cycle).
    name : str, keyword-only
        The scenario's name.

    Raises
    ------
    ValueError
        If ``stations`` is not a range of at least 2 or ``lift_m`` leaves no stroke.
    """
    low, high = stations
    if not 2 <= low <= high:
        raise ValueError(f"stations must be (low, high) with 2 <= low <= high, got {stations!r}")
    rng = np.random.default_rng(rng)
    robot = robot or Scara()
    top = robot.bodies.tip_height_m
    if not 0.0 <= lift_m < robot.d3_max_m - 1e-3:
        raise ValueError(f"lift_m must be >= 0 and leave some of the stroke, got {lift_m!r}")
    # The cycle's shape first, once: redrawing it with the layout would favour fewer stations.
    count = int(rng.integers(low, high + 1))
    depart, approach = (round(float(rng.uniform(*RISE_RANGE_M)), 4) for _ in range(2))
    closed = bool(rng.random() < 0.75)
    z_max = top - max(depart, approach, lift_m)
    while True:
        obstacles = _layout(rng, robot)
        layout = Scenario3D(
            map=TABLE3_MAP,
            safety_margin_m=TABLE3_MARGIN_M,
            start=(0.0, 0.0, top),
            goal=(0.0, 0.0, top),
            obstacles=obstacles,
            name=name,
        )
        checker = ArmChecker.from_scenario(layout, robot, 0.0)
        points: list[tuple[float, float, float]] = []
        for _ in range(count):
            point = _station_point(rng, robot, checker, points, z_max)
            if point is None:
                break  # no room for another station here: draw another layout
            points.append(point)
        if len(points) < count:
            continue
        cycle = Cycle(
            stations=tuple(
                Station(
                    id=f"s{i}",
                    point=p,
                    dwell_s=round(float(rng.uniform(0.0, 0.3)), 3),
                    payload_after_kg=(
                        round(float(rng.uniform(0.0, 2.0)), 3) if rng.random() < 0.75 else None
                    ),
                )
                for i, p in enumerate(points)
            ),
            depart_m=depart,
            approach_m=approach,
            closed=closed,
            lift_m=lift_m,
        )
        scenario = CycleScenario(
            map=TABLE3_MAP,
            safety_margin_m=TABLE3_MARGIN_M,
            start=points[0],
            goal=points[1],
            obstacles=obstacles,
            name=name,
            cycle=cycle,
        )
        parsed = parse_scenario(scenario.to_json(), robot=robot)
        assert isinstance(parsed, CycleScenario)
        return parsed


def random_cycle_scenarios(
    count: int,
    seed: int,
    *,
    robot: Scara | None = None,
    stations: tuple[int, int] = (2, 4),
    lift_m: float = 0.0,
) -> list[CycleScenario]:
    """Draw ``count`` pick-and-place scenarios from one generator seeded with ``seed``."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count!r}")
    rng = np.random.default_rng(seed)
    return [
        random_cycle_scenario(
            rng, robot=robot, stations=stations, lift_m=lift_m, name=f"cycle-seed{seed}-{i:03d}"
        )
        for i in range(count)
    ]
