"""Scenario files of version 1 (the tool point in the plane): read their keys and values.

The file format is scenario JSON version 1 (``docs/formats.md``). :func:`parse_scenario_v1` reads
an already-decoded JSON object into a :class:`~tpp.problem.scenario.Scenario`; every input error
is a :class:`~tpp.errors.ScenarioError` whose one-line message starts with the field path, e.g.
``obstacles[2].radius: must be > 0, got -0.1``. What needs the geometry (start and goal free,
on their elbow branches, apart) is checked beside it, :mod:`tpp.plane.validate`; reading a file
of any version is :mod:`tpp.load`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from tpp.problem.fields import error, keys, point, positive, show, string
from tpp.problem.scenario import Scenario
from tpp.problem.sections import (
    map_image_name,
    parse_elbows,
    parse_map_spec,
    parse_obstacles,
    read_map_image,
    read_occupancy,
)

__all__ = ["parse_scenario_v1", "read_occupancy"]

_TOP_REQUIRED = frozenset({"version", "map", "safety_margin", "start", "goal"})
_TOP_OPTIONAL = frozenset({"name", "obstacles", "map_image", "start_elbow", "goal_elbow"})


#: Version 2's own keys (docs/formats.md, "Version 2"): in a version-1 file, a sign that it needs
#: ``"version": 2``.
_VERSION_2_KEYS = ("payload_kg", "map_image_height", "cycle")
_HINT = 'unknown key in version 1 (a version-2 key: the whole arm in 3-D needs "version": 2)'


def _refuse_version_2(obj: Any) -> None:
    """Refuse what only version 2 has (its keys, tool-tip points ``[x, y, z]``, obstacles'
    heights), saying that the file may need ``"version": 2``."""
    if not isinstance(obj, Mapping):
        return
    for key in _VERSION_2_KEYS:
        if key in obj:
            raise error(key, _HINT)
    for key in ("start", "goal"):
        value = obj.get(key)
        if isinstance(value, list) and len(value) == 3:
            raise error(
                key,
                f"expected [x, y] in version 1, got {show(value)}; a tool-tip point [x, y, z] "
                'needs "version": 2',
            )
    obstacles = obj.get("obstacles")
    for i, item in enumerate(obstacles if isinstance(obstacles, list) else ()):
        if isinstance(item, Mapping) and "height" in item:
            raise error(f"obstacles[{i}].height", _HINT)


def parse_scenario_v1(obj: Any, *, base_dir: str | os.PathLike[str] | None = None) -> Scenario:
    """Read a decoded version-1 scenario object (its ``version`` already read).

    Parameters
    ----------
    obj : Any
        What ``json.load`` gave for the file. It is not modified.
    base_dir : path-like, keyword-only
        Directory that ``map_image`` is relative to; default the current directory.

    Returns
    -------
    Scenario
        With ``occupancy`` decoded from ``map_image`` when one is given.

    Raises
    ------
    ScenarioError
        On any breach of the format, with a one-line message naming the field and the value.
    """
    _refuse_version_2(obj)
    raw = keys(obj, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = string(raw["name"], "name") if "name" in raw else None
    spec = parse_map_spec(raw["map"], "map")
    margin = positive(raw["safety_margin"], "safety_margin")
    start = point(raw["start"], "start")
    goal = point(raw["goal"], "goal")
    obstacles = parse_obstacles(raw)
    elbows = parse_elbows(raw)
    image = map_image_name(raw)
    occupancy = read_map_image(image, spec, base_dir) if image is not None else None
    return Scenario(
        map=spec,
        safety_margin_m=margin,
        start=start,
        goal=goal,
        obstacles=obstacles,
        name=name,
        map_image=image,
        occupancy=occupancy,
        start_elbow=elbows.get("start_elbow"),
        goal_elbow=elbows.get("goal_elbow"),
    )
