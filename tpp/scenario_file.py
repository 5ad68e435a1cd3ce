"""Scenario files: read and validate scenario JSON (version 1), and write it.

The file format is scenario JSON version 1 (``docs/formats.md``). :func:`load_scenario` reads and
validates a file; :func:`parse_scenario` validates an already-decoded JSON object;
:func:`dump_scenario` writes one. Every input error is a :class:`ScenarioError` whose one-line
message starts with the field path, e.g. ``obstacles[2].radius: must be > 0, got -0.1``. Start and
goal must be free by the toolkit's one definition, :class:`tpp.free.FreeChecker`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from scara.kinematics import reachable
from scara.robot import Scara
from tpp.errors import ScenarioError
from tpp.fields import (
    error,
    fmt_point,
    json_object,
    keys,
    point,
    positive,
    show,
    string,
)
from tpp.files import write_atomic
from tpp.free import FreeChecker
from tpp.scenario import Scenario
from tpp.scenario3d import Scenario3D
from tpp.scenario3d_file import parse_scenario3d
from tpp.sections import (
    map_image_name,
    parse_elbows,
    parse_map_spec,
    parse_obstacles,
    read_map_image,
    read_occupancy,
)

__all__ = [
    "dump_scenario",
    "load_scenario",
    "parse_scenario",
    "read_occupancy",
]

#: Start and goal closer than this are "equal" [m].
SAME_POINT_TOL_M = 1e-6


def _version(obj: Any) -> int:
    if not isinstance(obj, Mapping):
        raise error("", f"expected a JSON object, got {show(obj)}")
    if "version" not in obj:
        raise error("version", "required key is missing (this format is version 1 or 2)")
    value = obj["version"]
    if not isinstance(value, int) or isinstance(value, bool) or value not in (1, 2):
        raise error("version", f"unsupported version {show(value)}, expected 1 or 2")
    return int(value)


# Public API ---------------------------------------------------------------------------------------
_TOP_REQUIRED = frozenset({"version", "map", "safety_margin", "start", "goal"})
_TOP_OPTIONAL = frozenset({"name", "obstacles", "map_image", "start_elbow", "goal_elbow"})


def _on_branch(robot: Scara, point: tuple[float, float], elbow: int) -> bool:
    """Whether ``point`` is reachable on one elbow branch; a point within the hard-limit tolerance
    outside the reach annulus counts as on it (as for "free")."""
    r = math.hypot(*point)
    scale = min(max(r, robot.r_min_m), robot.r_max_m) / r if r > 0.0 else 1.0
    return bool(reachable(robot, (point[0] * scale, point[1] * scale), elbow=elbow))


def parse_scenario(
    obj: Any, *, base_dir: str | os.PathLike[str] | None = None, robot: Scara | None = None
) -> Scenario | Scenario3D:
    """Validate a decoded scenario JSON object and return it: a version-1 :class:`Scenario`, or
    for ``"version": 2`` a :class:`~tpp.scenario3d.Scenario3D` (:mod:`tpp.scenario3d_file`).

    Parameters
    ----------
    obj : Any
        What ``json.load`` gave for the file. It is not modified.
    base_dir : path-like, keyword-only
        Directory that ``map_image`` is relative to; default the current directory.
    robot : Scara, keyword-only
        Arm whose workspace start and goal must lie in; default ``Scara()``.

    Returns
    -------
    Scenario
        With ``occupancy`` decoded from ``map_image`` when one is given.

    Raises
    ------
    ScenarioError
        On any breach of the format, with a one-line message naming the field and the value.
    """
    if _version(obj) == 2:
        return parse_scenario3d(obj, base_dir=base_dir, robot=robot)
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
    scenario = Scenario(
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
    arm = robot if robot is not None else Scara()
    checker = FreeChecker.from_scenario(scenario, arm)
    for label, where in (("start", start), ("goal", goal)):
        reason = checker.why_not_free(where)
        if reason is not None:
            raise error(label, reason)
        branch = elbows.get(f"{label}_elbow")
        if branch is not None and not _on_branch(arm, where, branch):
            raise error(
                f"{label}_elbow",
                f"{fmt_point(where)} is not reachable with theta2 of sign {branch:+d} (joint "
                "limits)",
            )
    if math.hypot(goal[0] - start[0], goal[1] - start[1]) <= SAME_POINT_TOL_M:
        raise error("goal", f"{fmt_point(goal)} is equal to start {fmt_point(start)}")
    return scenario


def load_scenario(
    path: str | os.PathLike[str], *, robot: Scara | None = None
) -> Scenario | Scenario3D:
    """Read and validate a scenario file (JSON, UTF-8, version 1 or 2).

    Parameters
    ----------
    path : path-like
        The scenario file; ``map_image`` is relative to its directory.
    robot : Scara, keyword-only
        Default ``Scara()``.

    Returns
    -------
    Scenario or Scenario3D
        By the file's ``version``.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is empty or not JSON, or breaks the format (see
        :func:`parse_scenario`). The message is one line.
    """
    file = Path(path)
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{file}: cannot read the file ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{file}: not UTF-8 text (bad byte at offset {exc.start})") from None
    if not text.strip():
        raise ScenarioError(f"{file}: empty file, expected a JSON object")
    try:
        obj = json.loads(text, object_pairs_hook=json_object)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            f"{file}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except (ValueError, RecursionError) as exc:
        raise ScenarioError(f"{file}: malformed JSON ({type(exc).__name__}: {exc})") from None
    return parse_scenario(obj, base_dir=file.parent, robot=robot)


def dump_scenario(scenario: Scenario | Scenario3D, path: str | os.PathLike[str]) -> None:
    """Write ``scenario`` as JSON of its version, atomically (:func:`tpp.files.write_atomic`).

    ``map_image`` is written as the relative path it holds; the image itself is not copied, so
    write next to it for :func:`load_scenario` to find it. ``occupancy`` without ``map_image`` is
    not written.

    Raises
    ------
    OSError
        If the directory is not writable; an existing file is then left as it was.
    """
    write_atomic(path, json.dumps(scenario.to_json(), indent=2, allow_nan=False) + "\n")
