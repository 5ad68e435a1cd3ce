"""Scenario values: the map, the obstacles as exact shapes, start and goal.

The file format is ``shared/spec/interface.md`` (scenario JSON v1). :func:`load_scenario` reads and
validates a file; :func:`parse_scenario` validates an already-decoded JSON object;
:func:`dump_scenario` writes one. Every input error is a :class:`ScenarioError` whose one-line
message starts with the field path, e.g. ``obstacles[2].radius: must be > 0, got -0.1``.
"""

from __future__ import annotations

import contextlib
import json
import math
import numbers
import os
import stat
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara.kinematics import reachable
from scara.robot import Scara
from tpp.errors import ScenarioError

__all__ = [
    "Circle",
    "MapSpec",
    "Obstacle",
    "Polygon",
    "Rectangle",
    "Scenario",
    "ScenarioError",
    "dump_scenario",
    "load_scenario",
    "parse_scenario",
    "read_occupancy",
    "why_not_free",
]

#: Tolerance of the map rectangle test [m] (a hard limit: no margin).
MAP_TOL_M = 1e-6
#: Relative tolerance on ``map.size / map.resolution`` being a whole number of cells.
CELLS_RTOL = 1e-9
#: Start and goal closer than this are "equal" [m].
SAME_POINT_TOL_M = 1e-6


@dataclass(frozen=True)
class Circle:
    """A disk of ``radius_m`` around ``center`` ``(x, y)`` [m]."""

    center: tuple[float, float]
    radius_m: float

    def to_json(self) -> dict[str, Any]:
        return {"type": "circle", "center": list(self.center), "radius": self.radius_m}


@dataclass(frozen=True)
class Rectangle:
    """A rectangle of ``size`` (width, height) [m] at ``center``, turned by ``angle_rad`` CCW."""

    center: tuple[float, float]
    size: tuple[float, float]
    angle_rad: float = 0.0

    def vertices(self) -> NDArray[np.float64]:
        """Corners, counter-clockwise, shape (4, 2) [m]."""
        w, h = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.asarray(self.center)

    def to_json(self) -> dict[str, Any]:
        return {
            "type": "rectangle",
            "center": list(self.center),
            "size": list(self.size),
            "angle": self.angle_rad,
        }


@dataclass(frozen=True)
class Polygon:
    """A simple polygon given by its vertices ``((x, y), ...)`` [m] in order."""

    vertices_m: tuple[tuple[float, float], ...]

    def vertices(self) -> NDArray[np.float64]:
        """Vertices, shape (K, 2) [m]."""
        return np.asarray(self.vertices_m, dtype=float)

    def to_json(self) -> dict[str, Any]:
        return {"type": "polygon", "vertices": [list(v) for v in self.vertices_m]}


Obstacle = Circle | Rectangle | Polygon


@dataclass(frozen=True)
class MapSpec:
    """The map rectangle ``[origin, origin + size]`` and its cell size."""

    size: tuple[float, float]
    resolution_m: float
    origin: tuple[float, float] = (0.0, 0.0)

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(rows, cols)``: rows along y, columns along x."""
        return (
            round(self.size[1] / self.resolution_m),
            round(self.size[0] / self.resolution_m),
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "size": list(self.size),
            "resolution": self.resolution_m,
            "origin": list(self.origin),
        }


@dataclass(frozen=True)
class Scenario:
    """A planning problem for the tool point of the SCARA.

    ``occupancy`` is the optional map image decoded to ``(rows, cols)`` bool, row 0 at the top
    (largest y), True where occupied; each True pixel is a square obstacle of the cell's size.
    """

    map: MapSpec
    safety_margin_m: float
    start: tuple[float, float]
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...] = ()
    name: str | None = None
    map_image: str | None = None  # as written in the file, relative to it
    occupancy: NDArray[np.bool_] | None = field(default=None, compare=False, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The scenario as a version-1 JSON object (``map_image`` kept as a relative path)."""
        out: dict[str, Any] = {"version": 1}
        if self.name is not None:
            out["name"] = self.name
        out["map"] = self.map.to_json()
        out["safety_margin"] = self.safety_margin_m
        out["start"] = list(self.start)
        out["goal"] = list(self.goal)
        out["obstacles"] = [o.to_json() for o in self.obstacles]
        if self.map_image is not None:
            out["map_image"] = self.map_image
        return out


# Error messages ----------------------------------------------------------------------------------
def _show(value: Any, *, limit: int = 60) -> str:
    """Render an input value for a message: JSON spelling, one line, at most ``limit`` chars."""
    try:
        text = json.dumps(value, ensure_ascii=False, allow_nan=True)
    except (TypeError, ValueError):
        text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fmt_point(p: Sequence[float]) -> str:
    return f"({p[0]:.6g}, {p[1]:.6g})"


def _error(path: str, text: str) -> ScenarioError:
    """The error for field ``path`` (``""`` is the whole scenario), always one line."""
    message = f"{path or 'scenario'}: {text}"
    return ScenarioError(" ".join(message.splitlines()))


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


# Typed field readers ------------------------------------------------------------------------------
class _JsonObject(dict[str, Any]):
    """A decoded JSON object that remembers keys the file gave more than once."""

    duplicates: tuple[str, ...] = ()


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    obj = _JsonObject(pairs)
    if len(obj) != len(pairs):
        keys = [k for k, _ in pairs]
        obj.duplicates = tuple(sorted({k for k in keys if keys.count(k) > 1}))
    return obj


def _keys(
    obj: Any, path: str, required: frozenset[str], optional: frozenset[str] = frozenset()
) -> Mapping[str, Any]:
    """Return ``obj`` as a mapping after checking its keys: no unknown, duplicate or null ones."""
    if not isinstance(obj, Mapping):
        raise _error(path, f"expected an object, got {_show(obj)}")
    duplicates: tuple[str, ...] = getattr(obj, "duplicates", ())
    if duplicates:
        raise _error(_join(path, duplicates[0]), "key given more than once")
    allowed = required | optional
    for key, value in obj.items():
        if key not in allowed:
            names = ", ".join(sorted(allowed))
            raise _error(_join(path, str(key)), f"unknown key (allowed here: {names})")
        if value is None:
            raise _error(_join(path, key), "null is not a value (omit an optional key instead)")
    for key in sorted(required):
        if key not in obj:
            raise _error(_join(path, key), "required key is missing")
    return obj


def _number(obj: Any, path: str) -> float:
    """Return a finite JSON number as float (booleans are not numbers)."""
    if isinstance(obj, bool | np.bool_) or not isinstance(obj, numbers.Real):
        raise _error(path, f"expected a number, got {_show(obj)}")
    try:
        value = float(obj)
    except OverflowError:
        value = math.inf
    if not math.isfinite(value):
        raise _error(path, f"expected a finite number, got {_show(obj)}")
    return value


def _positive(obj: Any, path: str) -> float:
    value = _number(obj, path)
    if value <= 0:
        raise _error(path, f"must be > 0, got {_show(obj)}")
    return value


def _string(obj: Any, path: str) -> str:
    if not isinstance(obj, str):
        raise _error(path, f"expected a string, got {_show(obj)}")
    return obj


def _list(obj: Any, path: str, *, length: int | None = None, what: str = "items") -> Sequence[Any]:
    """Return a JSON array, optionally of exactly ``length`` items."""
    if not isinstance(obj, list | tuple) or (length is not None and len(obj) != length):
        count = "a list" if length is None else f"a list of {length} {what}"
        raise _error(path, f"expected {count}, got {_show(obj)}")
    return obj


def _pair(obj: Any, path: str, item: Callable[[Any, str], float]) -> tuple[float, float]:
    raw = _list(obj, path, length=2, what="numbers")
    return (item(raw[0], f"{path}[0]"), item(raw[1], f"{path}[1]"))


def _point(obj: Any, path: str) -> tuple[float, float]:
    """Return an ``[x, y]`` point [m]."""
    return _pair(obj, path, _number)


def _version(obj: Any) -> None:
    if not isinstance(obj, Mapping):
        raise _error("", f"expected a JSON object, got {_show(obj)}")
    if "version" not in obj:
        raise _error("version", "required key is missing (this format is version 1)")
    value = obj["version"]
    if not isinstance(value, int) or isinstance(value, bool) or value != 1:
        raise _error("version", f"unsupported version {_show(value)}, expected 1")


# Sections -----------------------------------------------------------------------------------------
def _map_spec(obj: Any, path: str) -> MapSpec:
    raw = _keys(obj, path, frozenset({"size", "resolution"}), frozenset({"origin"}))
    size = _pair(raw["size"], _join(path, "size"), _positive)
    resolution = _positive(raw["resolution"], _join(path, "resolution"))
    origin = _point(raw["origin"], _join(path, "origin")) if "origin" in raw else (0.0, 0.0)
    for i, extent in enumerate(size):
        cells = extent / resolution
        if round(cells) < 1 or abs(cells - round(cells)) > CELLS_RTOL * max(cells, 1.0):
            raise _error(
                f"{_join(path, 'size')}[{i}]",
                f"{extent:.12g} m is not a whole number of cells of "
                f"{_join(path, 'resolution')} {resolution:.12g} m ({cells:.12g} cells)",
            )
    return MapSpec(size=size, resolution_m=resolution, origin=origin)


def _circle(raw: Mapping[str, Any], path: str) -> Circle:
    return Circle(
        center=_point(raw["center"], _join(path, "center")),
        radius_m=_positive(raw["radius"], _join(path, "radius")),
    )


def _rectangle(raw: Mapping[str, Any], path: str) -> Rectangle:
    angle = _number(raw["angle"], _join(path, "angle")) if "angle" in raw else 0.0
    return Rectangle(
        center=_point(raw["center"], _join(path, "center")),
        size=_pair(raw["size"], _join(path, "size"), _positive),
        angle_rad=angle,
    )


def _polygon(raw: Mapping[str, Any], path: str) -> Polygon:
    vpath = _join(path, "vertices")
    items = _list(raw["vertices"], vpath)
    if len(items) < 3:
        raise _error(vpath, f"a polygon needs at least 3 vertices, got {len(items)}")
    verts = tuple(_point(v, f"{vpath}[{i}]") for i, v in enumerate(items))
    # (vertex, its predecessor), the closing edge last; a zero-length edge has no direction.
    n = len(verts)
    for i, j in [*((k, k - 1) for k in range(1, n)), (n - 1, 0)]:
        if verts[i] == verts[j]:
            raise _error(
                f"{vpath}[{i}]",
                f"{_fmt_point(verts[i])} repeats {vpath}[{j}]; give each vertex once, without "
                "closing the ring",
            )
    hull = shapely.MultiPoint(verts).convex_hull
    if hull.area <= 1e-9 * hull.length**2:
        raise _error(vpath, "the polygon has zero area (its vertices are collinear)")
    shape = shapely.Polygon(verts)
    if not shape.is_valid:
        raise _error(vpath, f"the polygon is not simple ({shapely.is_valid_reason(shape)})")
    return Polygon(vertices_m=verts)


_OBSTACLE_TYPES: dict[
    str, tuple[frozenset[str], frozenset[str], Callable[[Mapping[str, Any], str], Obstacle]]
] = {
    "circle": (frozenset({"type", "center", "radius"}), frozenset(), _circle),
    "rectangle": (frozenset({"type", "center", "size"}), frozenset({"angle"}), _rectangle),
    "polygon": (frozenset({"type", "vertices"}), frozenset(), _polygon),
}


def _obstacle(obj: Any, path: str) -> Obstacle:
    if not isinstance(obj, Mapping):
        raise _error(path, f"expected an obstacle object, got {_show(obj)}")
    if "type" not in obj:
        raise _error(_join(path, "type"), "required key is missing")
    kind = _string(obj["type"], _join(path, "type"))
    if kind not in _OBSTACLE_TYPES:
        raise _error(
            _join(path, "type"),
            f"unknown obstacle type {_show(kind)} (expected circle, polygon or rectangle)",
        )
    required, optional, build = _OBSTACLE_TYPES[kind]
    return build(_keys(obj, path, required, optional), path)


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
        raise _error(field_path, f"image file not found: {file}") from None
    except (OSError, SyntaxError, ValueError, EOFError, Image.DecompressionBombError) as exc:
        if isinstance(exc, UnidentifiedImageError):
            reason = "not an image file Pillow can identify"
        else:
            reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise _error(field_path, f"cannot read image {file} ({reason})") from None
    if image_format != "PNG":
        raise _error(field_path, f"{file} is not a PNG image (format {image_format})")
    if mode not in _IMAGE_MODES:
        raise _error(field_path, f"{file}: unsupported PNG pixel mode {mode!r}")
    full_scale, channels = _IMAGE_MODES[mode]
    values = pixels.astype(np.int64)
    if values.ndim == 3:
        values = values[..., :channels].sum(axis=-1)
    # mean < full / 2, in integers: 2 * sum < full * channels.
    return np.asarray(2 * values < full_scale * channels, dtype=bool)


# Freeness -----------------------------------------------------------------------------------------
def why_not_free(
    scenario: Scenario, point: tuple[float, float], *, robot: Scara | None = None
) -> str | None:
    """Return why ``point`` is not free in ``scenario``, or None when it is free.

    A point is free when it lies inside the map rectangle (tolerance ``MAP_TOL_M``, no margin), in
    the arm's reachable workspace, and at Euclidean distance >= ``safety_margin_m`` from every
    obstacle's true geometry, the map image's dark pixels included.

    Parameters
    ----------
    scenario : Scenario
    point : (x, y) [m]
    robot : Scara, keyword-only
        Default ``Scara()``.

    Returns
    -------
    str or None
        E.g. ``"(0.05, 0.05) is unreachable by the arm (radius 0.0707107 m < 0.201246 m)"``.
    """
    from tpp.geometry import ObstacleField  # geometry imports this module

    arm = robot if robot is not None else Scara()
    x, y = float(point[0]), float(point[1])
    here = _fmt_point((x, y))
    (x0, y0), (w, h) = scenario.map.origin, scenario.map.size
    if not (
        x0 - MAP_TOL_M <= x <= x0 + w + MAP_TOL_M and y0 - MAP_TOL_M <= y <= y0 + h + MAP_TOL_M
    ):
        return f"{here} is outside the map [{x0:.6g}, {x0 + w:.6g}] x [{y0:.6g}, {y0 + h:.6g}]"
    if not bool(reachable(arm, (x, y))):
        r = math.hypot(x, y)
        if r < arm.r_min_m:
            why = f"radius {r:.6g} m < {arm.r_min_m:.6g} m"
        elif r > arm.r_max_m:
            why = f"radius {r:.6g} m > {arm.r_max_m:.6g} m"
        else:
            why = "it needs joint angles beyond the limits on both elbow branches"
        return f"{here} is unreachable by the arm ({why})"
    margin = scenario.safety_margin_m
    if float(ObstacleField.from_scenario(scenario).distance((x, y))) >= margin:
        return None
    # Name the nearest culprit: each obstacle alone, then the image alone.
    parts: list[tuple[str, Scenario]] = [
        (f"obstacles[{i}]", replace(scenario, obstacles=(o,), occupancy=None))
        for i, o in enumerate(scenario.obstacles)
    ]
    if scenario.occupancy is not None:
        parts.append(("a dark pixel of map_image", replace(scenario, obstacles=())))
    dist, name = min((float(ObstacleField.from_scenario(s).distance((x, y))), n) for n, s in parts)
    if dist == 0.0:
        return f"{here} is inside {name}"
    d_text = f"{dist:.6g}"
    if d_text == f"{margin:.6g}":
        d_text = repr(dist)
    return f"{here} is inside the safety margin of {name} (distance {d_text} m < {margin:.6g} m)"


# Public API ---------------------------------------------------------------------------------------
_TOP_REQUIRED = frozenset({"version", "map", "safety_margin", "start", "goal"})
_TOP_OPTIONAL = frozenset({"name", "obstacles", "map_image"})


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
    raw = _keys(obj, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = _string(raw["name"], "name") if "name" in raw else None
    spec = _map_spec(raw["map"], "map")
    margin = _positive(raw["safety_margin"], "safety_margin")
    start = _point(raw["start"], "start")
    goal = _point(raw["goal"], "goal")
    items = _list(raw["obstacles"], "obstacles") if "obstacles" in raw else ()
    obstacles = tuple(_obstacle(o, f"obstacles[{i}]") for i, o in enumerate(items))
    image: str | None = None
    occupancy: NDArray[np.bool_] | None = None
    if "map_image" in raw:
        image = _string(raw["map_image"], "map_image")
        if not image.strip():
            raise _error("map_image", f"expected a path to a PNG file, got {_show(image)}")
        occupancy = read_occupancy(Path(base_dir if base_dir is not None else ".") / image)
        if occupancy.shape != spec.shape:
            raise _error(
                "map_image",
                f"image {_show(image)} has shape (rows, cols) = {occupancy.shape}, but the map "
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
    )
    arm = robot if robot is not None else Scara()
    for label, point in (("start", start), ("goal", goal)):
        reason = why_not_free(scenario, point, robot=arm)
        if reason is not None:
            raise _error(label, reason)
    if math.hypot(goal[0] - start[0], goal[1] - start[1]) <= SAME_POINT_TOL_M:
        raise _error("goal", f"{_fmt_point(goal)} is equal to start {_fmt_point(start)}")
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
        obj = json.loads(text, object_pairs_hook=_json_object)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            f"{file}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except (ValueError, RecursionError) as exc:
        raise ScenarioError(f"{file}: malformed JSON ({type(exc).__name__}: {exc})") from None
    return parse_scenario(obj, base_dir=file.parent, robot=robot)


def dump_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write ``scenario`` as version-1 JSON, atomically (a temporary file, then ``os.replace``).

    ``map_image`` is written as the relative path it holds; the image itself is not copied, so
    write next to it for :func:`load_scenario` to find it. ``occupancy`` without ``map_image`` is
    not written.

    Raises
    ------
    OSError
        If the directory is not writable; an existing file is then left as it was.
    """
    file = Path(path)
    text = json.dumps(scenario.to_json(), indent=2, allow_nan=False) + "\n"
    try:
        mode = stat.S_IMODE(file.stat().st_mode)
    except OSError:
        mode = 0o644
    fd, tmp = tempfile.mkstemp(dir=file.parent, prefix=f".{file.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            out.write(text)
            out.flush()
            os.fsync(out.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, file)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
