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
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara.kinematics import reachable
from scara.robot import Scara
from tpp.errors import ScenarioError
from tpp.fields import (
    error,
    fmt_point,
    join,
    json_object,
    keys,
    number,
    pair,
    point,
    positive,
    sequence,
    show,
    string,
)
from tpp.files import write_atomic
from tpp.free import FreeChecker
from tpp.scenario import Circle, MapSpec, Obstacle, Polygon, Rectangle, Scenario

__all__ = [
    "dump_scenario",
    "load_scenario",
    "parse_scenario",
    "read_occupancy",
]

#: Relative tolerance on ``map.size / map.resolution`` being a whole number of cells.
CELLS_RTOL = 1e-9
#: Start and goal closer than this are "equal" [m].
SAME_POINT_TOL_M = 1e-6


def _version(obj: Any) -> None:
    if not isinstance(obj, Mapping):
        raise error("", f"expected a JSON object, got {show(obj)}")
    if "version" not in obj:
        raise error("version", "required key is missing (this format is version 1)")
    value = obj["version"]
    if not isinstance(value, int) or isinstance(value, bool) or value != 1:
        raise error("version", f"unsupported version {show(value)}, expected 1")


# Sections -----------------------------------------------------------------------------------------
def _map_spec(obj: Any, path: str) -> MapSpec:
    raw = keys(obj, path, frozenset({"size", "resolution"}), frozenset({"origin"}))
    size = pair(raw["size"], join(path, "size"), positive)
    resolution = positive(raw["resolution"], join(path, "resolution"))
    origin = point(raw["origin"], join(path, "origin")) if "origin" in raw else (0.0, 0.0)
    for i, extent in enumerate(size):
        cells = extent / resolution
        if round(cells) < 1 or abs(cells - round(cells)) > CELLS_RTOL * max(cells, 1.0):
            raise error(
                f"{join(path, 'size')}[{i}]",
                f"{extent:.12g} m is not a whole number of cells of "
                f"{join(path, 'resolution')} {resolution:.12g} m ({cells:.12g} cells)",
            )
    return MapSpec(size=size, resolution_m=resolution, origin=origin)


def _circle(raw: Mapping[str, Any], path: str) -> Circle:
    return Circle(
        center=point(raw["center"], join(path, "center")),
        radius_m=positive(raw["radius"], join(path, "radius")),
        id=_ident(raw, path),
    )


def _rectangle(raw: Mapping[str, Any], path: str) -> Rectangle:
    angle = number(raw["angle"], join(path, "angle")) if "angle" in raw else 0.0
    return Rectangle(
        center=point(raw["center"], join(path, "center")),
        size=pair(raw["size"], join(path, "size"), positive),
        angle_rad=angle,
        id=_ident(raw, path),
    )


def _polygon(raw: Mapping[str, Any], path: str) -> Polygon:
    vpath = join(path, "vertices")
    items = sequence(raw["vertices"], vpath)
    if len(items) < 3:
        raise error(vpath, f"a polygon needs at least 3 vertices, got {len(items)}")
    verts = tuple(point(v, f"{vpath}[{i}]") for i, v in enumerate(items))
    # (vertex, its predecessor), the closing edge last; a zero-length edge has no direction.
    n = len(verts)
    for i, j in [*((k, k - 1) for k in range(1, n)), (n - 1, 0)]:
        if verts[i] == verts[j]:
            raise error(
                f"{vpath}[{i}]",
                f"{fmt_point(verts[i])} repeats {vpath}[{j}]; give each vertex once, without "
                "closing the ring",
            )
    hull = shapely.MultiPoint(verts).convex_hull
    if hull.area <= 1e-9 * hull.length**2:
        raise error(vpath, "the polygon has zero area (its vertices are collinear)")
    shape = shapely.Polygon(verts)
    if not shape.is_valid:
        raise error(vpath, f"the polygon is not simple ({shapely.is_valid_reason(shape)})")
    return Polygon(vertices_m=verts, id=_ident(raw, path))


def _ident(raw: Mapping[str, Any], path: str) -> str | None:
    """An obstacle's optional ``id``: a non-empty string without surrounding blanks."""
    if "id" not in raw:
        return None
    ident = string(raw["id"], join(path, "id"))
    if not ident.strip() or ident != ident.strip() or any(c in ident for c in ",:"):
        raise error(
            join(path, "id"),
            f"expected a non-empty name without surrounding spaces, ',' or ':', got {show(ident)}",
        )
    return ident


def _elbow(obj: Any, path: str) -> int:
    """An elbow branch: the JSON integer 1 or -1 (the sign of theta2)."""
    if isinstance(obj, bool) or not isinstance(obj, int) or obj not in (1, -1):
        raise error(path, f"expected 1 or -1 (the sign of theta2), got {show(obj)}")
    return int(obj)


_OBSTACLE_TYPES: dict[
    str, tuple[frozenset[str], frozenset[str], Callable[[Mapping[str, Any], str], Obstacle]]
] = {
    "circle": (frozenset({"type", "center", "radius"}), frozenset({"id"}), _circle),
    "rectangle": (frozenset({"type", "center", "size"}), frozenset({"angle", "id"}), _rectangle),
    "polygon": (frozenset({"type", "vertices"}), frozenset({"id"}), _polygon),
}


def _obstacle(obj: Any, path: str) -> Obstacle:
    if not isinstance(obj, Mapping):
        raise error(path, f"expected an obstacle object, got {show(obj)}")
    if "type" not in obj:
        raise error(join(path, "type"), "required key is missing")
    kind = string(obj["type"], join(path, "type"))
    if kind not in _OBSTACLE_TYPES:
        raise error(
            join(path, "type"),
            f"unknown obstacle type {show(kind)} (expected circle, polygon or rectangle)",
        )
    required, optional, build = _OBSTACLE_TYPES[kind]
    return build(keys(obj, path, required, optional), path)


# Map image ----------------------------------------------------------------------------------------
#: Pillow mode -> (full scale, number of colour channels to average). Pillow opens 16-bit grey
#: PNGs as "I;16" (older versions "I") and reduces 16-bit colour PNGs to 8-bit "RGB"/"RGBA".
_IMAGE_MODES: dict[str, tuple[int, int]] = {
    "1": (1, 1),
    "L": (255, 1),
    "LA": (255, 1),
    "RGB": (255, 3),
    "RGBA": (255, 3),
    "I": (65535, 1),
    "I;16": (65535, 1),
    "I;16B": (65535, 1),
    "I;16L": (65535, 1),
}


def read_occupancy(
    path: str | os.PathLike[str], *, field_path: str = "map_image"
) -> NDArray[np.bool_]:
    """Decode an occupancy PNG: True where the luminance is below half of full scale.

    Parameters
    ----------
    path : path-like
        A PNG, grey or RGB(A), 8 or 16 bit. Alpha is ignored; luminance is the mean of the colour
        channels. Pillow reduces 16-bit colour PNGs to their high byte, so a colour pixel within
        1/256 of full scale of the threshold may fall either side; grey pixels are exact.
    field_path : str, keyword-only
        Field named in error messages.

    Returns
    -------
    (rows, cols) ndarray of bool
        Row 0 is the top row of the image.

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, not a PNG or of an unsupported pixel mode.
    """
    from PIL import Image, UnidentifiedImageError

    file = Path(path)
    try:
        with Image.open(file) as opened:
            opened.load()
            image_format = opened.format
            image = opened.convert("RGBA") if opened.mode in ("P", "PA") else opened
            pixels = np.asarray(image)
            mode = image.mode
    except FileNotFoundError:
        raise error(field_path, f"image file not found: {file}") from None
    except (OSError, SyntaxError, ValueError, EOFError, Image.DecompressionBombError) as exc:
        if isinstance(exc, UnidentifiedImageError):
            reason = "not an image file Pillow can identify"
        else:
            reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise error(field_path, f"cannot read image {file} ({reason})") from None
    if image_format != "PNG":
        raise error(field_path, f"{file} is not a PNG image (format {image_format})")
    if mode not in _IMAGE_MODES:
        raise error(field_path, f"{file}: unsupported PNG pixel mode {mode!r}")
    full_scale, channels = _IMAGE_MODES[mode]
    values = pixels.astype(np.int64)
    if values.ndim == 3:
        values = values[..., :channels].sum(axis=-1)
    # mean < full / 2, in integers: 2 * sum < full * channels.
    return np.asarray(2 * values < full_scale * channels, dtype=bool)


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
) -> Scenario:
    """Validate a decoded scenario JSON object (version 1) and return it as a :class:`Scenario`.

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
    _version(obj)
    raw = keys(obj, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = string(raw["name"], "name") if "name" in raw else None
    spec = _map_spec(raw["map"], "map")
    margin = positive(raw["safety_margin"], "safety_margin")
    start = point(raw["start"], "start")
    goal = point(raw["goal"], "goal")
    items = sequence(raw["obstacles"], "obstacles") if "obstacles" in raw else ()
    obstacles = tuple(_obstacle(o, f"obstacles[{i}]") for i, o in enumerate(items))
    seen: dict[str, int] = {}
    for i, o in enumerate(obstacles):
        if o.id is not None and seen.setdefault(o.id, i) != i:
            raise error(f"obstacles[{i}].id", f"{show(o.id)} is already obstacles[{seen[o.id]}]")
    elbows = {k: _elbow(raw[k], k) for k in ("start_elbow", "goal_elbow") if k in raw}
    if len(set(elbows.values())) > 1:
        raise error(
            "goal_elbow",
            f"{elbows['goal_elbow']:+d} differs from start_elbow {elbows['start_elbow']:+d}; a "
            "motion stays on one elbow branch",
        )
    image: str | None = None
    occupancy: NDArray[np.bool_] | None = None
    if "map_image" in raw:
        image = string(raw["map_image"], "map_image")
        if not image.strip():
            raise error("map_image", f"expected a path to a PNG file, got {show(image)}")
        occupancy = read_occupancy(Path(base_dir if base_dir is not None else ".") / image)
        if occupancy.shape != spec.shape:
            raise error(
                "map_image",
                f"image {show(image)} has shape (rows, cols) = {occupancy.shape}, but the map "
                f"is {spec.shape} cells (map.size / map.resolution)",
            )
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


def load_scenario(path: str | os.PathLike[str], *, robot: Scara | None = None) -> Scenario:
    """Read and validate a scenario file (JSON, UTF-8, version 1).

    Parameters
    ----------
    path : path-like
        The scenario file; ``map_image`` is relative to its directory.
    robot : Scara, keyword-only
        Default ``Scara()``.

    Returns
    -------
    Scenario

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


def dump_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write ``scenario`` as version-1 JSON, atomically (:func:`tpp.files.write_atomic`).

    ``map_image`` is written as the relative path it holds; the image itself is not copied, so
    write next to it for :func:`load_scenario` to find it. ``occupancy`` without ``map_image`` is
    not written.

    Raises
    ------
    OSError
        If the directory is not writable; an existing file is then left as it was.
    """
    write_atomic(path, json.dumps(scenario.to_json(), indent=2, allow_nan=False) + "\n")
