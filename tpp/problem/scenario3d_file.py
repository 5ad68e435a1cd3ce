"""Scenario files of version 2 (the whole arm in 3-D): read their keys and values.

The format is "Version 2" of ``docs/formats.md``: version 1's keys, start and goal as tool-tip
points ``[x, y, z]``, a ``height`` on every obstacle, ``map_image_height`` with a map image and
an optional ``payload_kg``; or, instead of start, goal and payload, a pick-and-place ``cycle``
(:mod:`tpp.problem.cycle_file`). Every error is a one-line :class:`~tpp.errors.ScenarioError`
naming the field. What needs the obstacles (no solid on the base column, start and goal or every
station free configurations of the arm on an allowed elbow branch) is checked beside the arm's
geometry, :mod:`tpp.cspace.validate`; reading a file of any version is :mod:`tpp.load`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scara import Scara
from tpp.problem.cycle import CycleScenario
from tpp.problem.cycle_file import parse_cycle
from tpp.problem.fields import error, keys, positive, string
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.sections import (
    map_image_name,
    parse_elbows,
    parse_map_spec,
    parse_obstacles,
    payload_kg,
    read_map_image,
    tip_point,
)

__all__ = ["parse_scenario_v2"]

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


def parse_scenario_v2(
    obj: Any, *, base_dir: str | os.PathLike[str] | None = None, robot: Scara | None = None
) -> Scenario3D:
    """Read a decoded version-2 scenario object (its ``version`` already read): a
    :class:`Scenario3D`, or a :class:`~tpp.problem.cycle.CycleScenario` when it has a cycle.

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
    elbows = parse_elbows(raw, agree=False)  # the arm may change branch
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
    common: dict[str, Any] = dict(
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
    )
    if cycle is not None:
        return CycleScenario(**common, cycle=cycle)
    return Scenario3D(**common)
