"""Scenario files of version 2 (the whole arm in 3-D): read and validate them.

The format is "Version 2" of ``docs/formats.md``: version 1's keys, start and goal as tool-tip
points ``[x, y, z]``, a ``height`` on every obstacle, ``map_image_height`` with a map image and
an optional ``payload_kg``; or, instead of start, goal and payload, a pick-and-place ``cycle``
(:mod:`tpp.cycle_file`). :func:`parse_scenario3d` is what
:func:`tpp.scenario_file.parse_scenario` calls for ``"version": 2``; every error is a one-line
:class:`~tpp.errors.ScenarioError` naming the field. Start and goal (or every station) must be
free configurations of the arm (:mod:`tpp.arm`) on at least one elbow branch that
``start_elbow`` / ``goal_elbow`` allow.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scara import Scara
from scara.bodies import base_clearance
from tpp.arm import ArmChecker, prisms_of
from tpp.cycle_file import (
    SAME_POINT_TOL_M,
    check_cycle_free,
    end_reason,
    fmt3,
    parse_cycle,
    payload_kg,
    tip_point,
)
from tpp.fields import error, keys, positive, string
from tpp.scenario3d import Scenario3D
from tpp.sections import (
    map_image_name,
    parse_elbows,
    parse_map_spec,
    parse_obstacles,
    read_map_image,
)

__all__ = ["SAME_POINT_TOL_M", "parse_scenario3d"]

_TOP_REQUIRED = frozenset({"version", "map", "safety_margin", "start", "goal"})
#: With a cycle, its stations replace start and goal.
_CYCLE_REQUIRED = frozenset({"version", "map", "safety_margin", "cycle"})
_TOP_OPTIONAL = frozenset(
    {
        "name",
        "obstacles",
        "map_image",
        "map_image_height",
        "payload_kg",
        "start_elbow",
        "goal_elbow",
        "cycle",
        "start",  # required without a cycle, refused with one (by name)
        "goal",
    }
)
#: Keys a file with a cycle must not give, and why.
_NOT_WITH_CYCLE = {
    "start": "not allowed with cycle (the tool starts at the first station)",
    "goal": "not allowed with cycle (the stations are the points the tool visits)",
    "payload_kg": "not allowed with cycle (the stations' payload_after_kg set what each leg "
    "carries)",
    "goal_elbow": "not allowed with cycle: a cycle has no goal (start_elbow fixes the elbow at "
    "the first station)",
}


def parse_scenario3d(
    obj: Any, *, base_dir: str | os.PathLike[str] | None = None, robot: Scara | None = None
) -> Scenario3D:
    """Validate a decoded version-2 scenario object and return it as a :class:`Scenario3D`.

    Raises
    ------
    ScenarioError
        On any breach of the format (module docstring), naming the field and the value.
    """
    arm = robot if robot is not None else Scara()
    with_cycle = isinstance(obj, Mapping) and "cycle" in obj
    raw = keys(obj, "", _CYCLE_REQUIRED if with_cycle else _TOP_REQUIRED, _TOP_OPTIONAL)
    if with_cycle:
        for key, why in _NOT_WITH_CYCLE.items():
            if key in raw:
                raise error(key, why)
    name = string(raw["name"], "name") if "name" in raw else None
    spec = parse_map_spec(raw["map"], "map")
    margin = positive(raw["safety_margin"], "safety_margin")
    cycle = parse_cycle(raw["cycle"], "cycle", robot=arm) if with_cycle else None
    if cycle is None:
        start = tip_point(raw["start"], "start", arm)
        goal = tip_point(raw["goal"], "goal", arm)
    else:
        start, goal = cycle.stations[0].point, cycle.stations[1].point
    obstacles = parse_obstacles(raw, height=True)
    elbows = parse_elbows(raw)
    payload = payload_kg(raw["payload_kg"], "payload_kg", arm) if "payload_kg" in raw else 0.0
    image = map_image_name(raw)
    image_height: float | None = None
    occupancy: NDArray[np.bool_] | None = None
    if image is not None:
        if "map_image_height" not in raw:
            raise error("map_image_height", "required with map_image (the pixels' height)")
        image_height = positive(raw["map_image_height"], "map_image_height")
        occupancy = read_map_image(image, spec, base_dir)
    elif "map_image_height" in raw:
        raise error("map_image_height", "given without map_image")
    scenario = Scenario3D(
        map=spec,
        safety_margin_m=margin,
        start=start,
        goal=goal,
        obstacles=obstacles,
        name=name,
        map_image=image,
        map_image_height_m=image_height,
        occupancy=occupancy,
        start_elbow=elbows.get("start_elbow"),
        goal_elbow=elbows.get("goal_elbow"),
        payload_kg=payload,
        cycle=cycle,
    )
    prisms = prisms_of(scenario)
    for k, d in enumerate(base_clearance(arm, list(prisms))):
        if d <= 0.0:
            where = f"obstacles[{k}]" if k < len(obstacles) else "map_image"
            raise error(
                where,
                f"touches or overlaps the base column (radius {arm.bodies.base.radius_m:.6g} m "
                "about (0, 0))",
            )
    checker = ArmChecker.from_scenario(scenario, arm, 0.0)
    if cycle is not None:
        check_cycle_free(cycle, checker, arm, path="cycle", first_elbow=elbows.get("start_elbow"))
        return scenario
    for label, where3 in (("start", start), ("goal", goal)):
        reason = end_reason(checker, arm, where3, elbows.get(f"{label}_elbow"))
        if reason is not None:
            raise error(label, reason)
    if math.dist(start, goal) <= SAME_POINT_TOL_M:
        raise error("goal", f"{fmt3(goal)} is equal to start {fmt3(start)}")
    return scenario
