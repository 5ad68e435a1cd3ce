"""Scenario files of every version: read, validate, write.

:func:`load_scenario` reads and validates a file (JSON, UTF-8); :func:`parse_scenario` validates
an already-decoded JSON object; :func:`dump_scenario` writes one. The ``version`` picks the format
(:mod:`tpp.problem.scenario_file` for version 1, :mod:`tpp.problem.scenario3d_file` for version 2
and its cycles); what needs the geometry is checked beside it (:mod:`tpp.plane.validate`,
:mod:`tpp.cspace.validate`). Every input error is a :class:`~tpp.errors.ScenarioError` whose
one-line message starts with the field path, e.g. ``obstacles[2].radius: must be > 0, got -0.1``.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from scara.robot import Scara
from tpp.cspace.validate import check_scenario3d
from tpp.errors import ScenarioError
from tpp.plane.validate import check_scenario
from tpp.problem.fields import error, json_object, show
from tpp.problem.files import write_atomic
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.scenario3d_file import parse_scenario_v2
from tpp.problem.scenario_file import parse_scenario_v1
from tpp.problem.scene import Scene

__all__ = ["dump_scenario", "load_scenario", "parse_scenario"]


def _version(obj: Any) -> int:
    if not isinstance(obj, Mapping):
        raise error("", f"expected a JSON object, got {show(obj)}")
    if "version" not in obj:
        raise error("version", "required key is missing (this format is version 1 or 2)")
    value = obj["version"]
    if not isinstance(value, int) or isinstance(value, bool) or value not in (1, 2):
        raise error("version", f"unsupported version {show(value)}, expected 1 or 2")
    return int(value)


#: UTF-16 surrogates: valid in JSON as escapes (``"\\ud800"``), but a lone one is no character,
#: and no UTF-8 text (a message, a result file) can hold it.
_SURROGATE = re.compile("[\ud800-\udfff]")


def _check_text(obj: Any) -> None:
    """Refuse any key or string of the decoded object that holds a lone surrogate, naming it."""
    try:  # one pass in C; only a file that holds one is walked to name the field
        json.dumps(obj, ensure_ascii=False).encode("utf-8")
        return
    except (UnicodeEncodeError, TypeError, ValueError, RecursionError):
        pass
    stack: list[tuple[str, Any]] = [("", obj)]
    while stack:
        path, value = stack.pop()
        if isinstance(value, str):
            if _SURROGATE.search(value):
                raise error(
                    path,
                    "not valid Unicode text: it holds a lone surrogate (an escape such as "
                    "\\ud800 that is half of a character)",
                )
        elif isinstance(value, Mapping):
            for key, item in value.items():
                if isinstance(key, str) and _SURROGATE.search(key):
                    raise error(path or "(top level)", "a key holds a lone surrogate")
                stack.append((f"{path}.{key}" if path else str(key), item))
        elif isinstance(value, list):
            stack.extend((f"{path}[{i}]", item) for i, item in enumerate(value))


def parse_scenario(
    obj: Any, *, base_dir: str | os.PathLike[str] | None = None, robot: Scara | None = None
) -> Scenario | Scenario3D:
    """Validate a decoded scenario JSON object and return it: a version-1 :class:`Scenario`, or
    for ``"version": 2`` a :class:`~tpp.problem.scenario3d.Scenario3D` (a
    :class:`~tpp.problem.cycle.CycleScenario` when it has a cycle).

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
    Scenario or Scenario3D
        With ``occupancy`` decoded from ``map_image`` when one is given.

    Raises
    ------
    ScenarioError
        On any breach of the format, with a one-line message naming the field and the value.
    """
    arm = robot if robot is not None else Scara()
    version = _version(obj)
    _check_text(obj)
    if version == 2:
        arm_scenario = parse_scenario_v2(obj, base_dir=base_dir, robot=arm)
        check_scenario3d(arm_scenario, arm)
        return arm_scenario
    scenario = parse_scenario_v1(obj, base_dir=base_dir)
    check_scenario(scenario, arm)
    return scenario


def load_scenario(
    path: str | os.PathLike[str], *, robot: Scara | None = None
) -> Scenario | Scenario3D:
    """Read and validate a scenario file (JSON, UTF-8, version 1 or 2, cycles included).

    Parameters
    ----------
    path : path-like
        The scenario file; ``map_image`` is relative to its directory.
    robot : Scara, keyword-only
        Default ``Scara()``.

    Returns
    -------
    Scenario or Scenario3D
        By the file's ``version`` (:func:`parse_scenario`).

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


def dump_scenario(scenario: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scenario`` as JSON of its version, atomically
    (:func:`tpp.problem.files.write_atomic`).

    ``map_image`` is written as the relative path it holds; the image itself is not copied, so
    write next to it for :func:`load_scenario` to find it. ``occupancy`` without ``map_image`` is
    not written.

    Raises
    ------
    OSError
        If the directory is not writable; an existing file is then left as it was.
    """
    write_atomic(path, json.dumps(scenario.to_json(), indent=2, allow_nan=False) + "\n")
