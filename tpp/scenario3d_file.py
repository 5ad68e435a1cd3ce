"""Scenario files of version 2 (the whole arm in 3-D): read and validate them.

The format is "Version 2" of ``docs/formats.md``: version 1's keys, start and goal as tool-tip
points ``[x, y, z]``, a ``height`` on every obstacle, ``map_image_height`` with a map image and
an optional ``payload_kg``. :func:`parse_scenario3d` is what
:func:`tpp.scenario_file.parse_scenario` calls for ``"version": 2``; every error is a one-line
:class:`~tpp.errors.ScenarioError` naming the field. Start and goal must be free configurations
of the arm (:mod:`tpp.arm`) on at least one elbow branch that ``start_elbow`` / ``goal_elbow``
allow.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scara import Scara, UnreachableError, ik
from scara.bodies import base_clearance
from scara.dynamics import STANDARD_GRAVITY_M_S2
from tpp.arm import ArmChecker, d3_of_tip_z, prisms_of
from tpp.fields import error, keys, number, positive, sequence, show, string
from tpp.scenario3d import Scenario3D
from tpp.sections import (
    map_image_name,
    parse_elbows,
    parse_map_spec,
    parse_obstacles,
    read_map_image,
)

__all__ = ["parse_scenario3d"]

_TOP_REQUIRED = frozenset({"version", "map", "safety_margin", "start", "goal"})
_TOP_OPTIONAL = frozenset(
    {
        "name",
        "obstacles",
        "map_image",
        "map_image_height",
        "payload_kg",
        "start_elbow",
        "goal_elbow",
    }
)
#: Start and goal closer than this are "equal" [m].
SAME_POINT_TOL_M = 1e-6


def _tip_point(obj: Any, path: str, robot: Scara) -> tuple[float, float, float]:
    raw = sequence(obj, path, length=3, what="numbers")
    x, y, z = (number(raw[i], f"{path}[{i}]") for i in range(3))
    top = robot.bodies.tip_height_m
    low = top - robot.d3_max_m
    if not low - 1e-12 <= z <= top + 1e-12:
        raise error(
            f"{path}[2]",
            f"the tool tip's height must be in [{low:.6g}, {top:.6g}] m (the quill's stroke), "
            f"got {show(raw[2])}",
        )
    return (x, y, z)


def _fmt(p: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


def _end_reason(
    checker: ArmChecker, robot: Scara, point: tuple[float, float, float], elbow: int | None
) -> str | None:
    """None when ``point`` is a free tool-tip position on an allowed branch, else why not."""
    at = checker.at(float(d3_of_tip_z(robot, point[2])))
    reasons = []
    for branch in (1, -1) if elbow is None else (elbow,):
        try:
            q = ik(robot, point[:2], elbow=branch)
        except UnreachableError as exc:
            reasons.append(f"elbow {branch:+d}: {exc}")
            continue
        why = at.why_not_free(q)
        if why is None:
            return None
        reasons.append(f"elbow {branch:+d}: {why}")
    return f"{_fmt(point)} is not a free configuration (" + "; ".join(reasons) + ")"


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
    raw = keys(obj, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = string(raw["name"], "name") if "name" in raw else None
    spec = parse_map_spec(raw["map"], "map")
    margin = positive(raw["safety_margin"], "safety_margin")
    start = _tip_point(raw["start"], "start", arm)
    goal = _tip_point(raw["goal"], "goal", arm)
    obstacles = parse_obstacles(raw, height=True)
    elbows = parse_elbows(raw)
    payload = 0.0
    if "payload_kg" in raw:
        payload = number(raw["payload_kg"], "payload_kg")
        if payload < 0:
            raise error("payload_kg", f"must be >= 0, got {show(raw['payload_kg'])}")
        most = arm.d3_force / STANDARD_GRAVITY_M_S2 - arm.m3_kg
        if payload >= most:
            raise error(
                "payload_kg",
                f"{payload:.6g} kg is more than joint 3 can hold against gravity "
                f"({arm.d3_force:.6g} N for the quill's {arm.m3_kg:.6g} kg and the payload: "
                f"less than {most:.6g} kg)",
            )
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
    for label, where3 in (("start", start), ("goal", goal)):
        reason = _end_reason(checker, arm, where3, elbows.get(f"{label}_elbow"))
        if reason is not None:
            raise error(label, reason)
    if math.dist(start, goal) <= SAME_POINT_TOL_M:
        raise error("goal", f"{_fmt(goal)} is equal to start {_fmt(start)}")
    return scenario
