"""The sections of the scenario file that both versions share: the map, the obstacles, the
elbow branches and the map image (``docs/formats.md``). Each reader takes the decoded value and
its field path and returns a value of :mod:`tpp.problem.scenario` or raises a one-line
:class:`~tpp.errors.ScenarioError` naming the field (:mod:`tpp.problem.fields`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2
from scara.prisms import polygon_fault
from tpp.errors import ScenarioError
from tpp.problem.fields import (
    coordinate,
    error,
    fmt_point,
    join,
    keys,
    number,
    pair,
    point,
    positive,
    sequence,
    show,
    string,
)
from tpp.problem.shapes import Circle, MapSpec, Obstacle, Polygon, Rectangle
from tpp.tolerances import CELLS_RTOL, STROKE_TOL_M

__all__ = [
    "MAX_MAP_CELLS",
    "MAX_OBSTACLES",
    "map_image_name",
    "parse_elbow",
    "parse_elbows",
    "parse_map_spec",
    "parse_obstacle",
    "parse_obstacles",
    "payload_kg",
    "read_map_image",
    "read_occupancy",
    "tip_point",
]


# Sections -----------------------------------------------------------------------------------------
#: The most cells a map may have (2000 x 2000: a 1 mm grid on a 2 m square); a grid beyond it
#: would take minutes and gigabytes to plan on.
MAX_MAP_CELLS = 4_000_000
#: The most obstacles a file may list (they load in about 0.4 s; a denser scene is a map image).
MAX_OBSTACLES = 10_000


def parse_map_spec(obj: Any, path: str) -> MapSpec:
    raw = keys(obj, path, frozenset({"size", "resolution"}), frozenset({"origin"}))
    size = pair(raw["size"], join(path, "size"), positive)
    resolution = positive(raw["resolution"], join(path, "resolution"))
    origin = point(raw["origin"], join(path, "origin")) if "origin" in raw else (0.0, 0.0)
    counts = [extent / resolution for extent in size]
    if not all(math.isfinite(c) for c in counts) or counts[0] * counts[1] > MAX_MAP_CELLS:
        raise error(
            join(path, "resolution"),
            f"{resolution:.12g} m gives {counts[0]:.6g} x {counts[1]:.6g} cells on a map of "
            f"{size[0]:.6g} x {size[1]:.6g} m, over the limit of {MAX_MAP_CELLS:,} cells (a "
            "coarser resolution or a smaller map)",
        )
    for i, extent in enumerate(size):
        cells = counts[i]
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
    fault = polygon_fault(verts)  # the version-2 prisms' rule, the same for both versions
    if fault is not None:
        index, reason = fault
        if index is None:
            raise error(vpath, f"the vertices {reason}")
        raise error(f"{vpath}[{index}]", f"{fmt_point(verts[index])} {reason}")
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


def parse_elbow(obj: Any, path: str) -> int:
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


def parse_obstacle(obj: Any, path: str, *, height: bool = False) -> Obstacle:
    """An obstacle object of the scenario file; with ``height`` (version 2) its required
    ``height`` key too, kept in ``height_m``."""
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
    if not height:
        return build(keys(obj, path, required, optional), path)
    raw = keys(obj, path, required | {"height"}, optional)
    shape = build({k: v for k, v in raw.items() if k != "height"}, path)
    return dataclasses.replace(shape, height_m=positive(raw["height"], join(path, "height")))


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
        with warnings.catch_warnings():
            # Our own limit below, at the header, before any pixel is decoded.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            opened = Image.open(file)
        with opened:
            if opened.width * opened.height > MAX_MAP_CELLS:
                raise error(
                    field_path,
                    f"{file} has {opened.width} x {opened.height} pixels, over the limit of "
                    f"{MAX_MAP_CELLS:,} cells of a map",
                )
            opened.load()
            image_format = opened.format
            image = opened.convert("RGBA") if opened.mode in ("P", "PA") else opened
            pixels = np.asarray(image)
            mode = image.mode
    except FileNotFoundError:
        raise error(field_path, f"image file not found: {file}") from None
    except ScenarioError:
        raise
    except (OSError, SyntaxError, ValueError, EOFError, Image.DecompressionBombError) as exc:
        if isinstance(exc, Image.DecompressionBombError):
            reason = f"more pixels than Pillow opens; a map has at most {MAX_MAP_CELLS:,} cells"
        elif isinstance(exc, UnidentifiedImageError):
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


def parse_obstacles(raw: Mapping[str, Any], *, height: bool = False) -> tuple[Obstacle, ...]:
    """The scenario's optional ``obstacles`` list (each with its ``height`` in version 2), with
    every ``id`` given once."""
    items = sequence(raw["obstacles"], "obstacles") if "obstacles" in raw else ()
    if len(items) > MAX_OBSTACLES:
        raise error(
            "obstacles",
            f"{len(items):,} obstacles, over the limit of {MAX_OBSTACLES:,} (give a denser scene "
            "as a map_image)",
        )
    obstacles = tuple(
        parse_obstacle(o, f"obstacles[{i}]", height=height) for i, o in enumerate(items)
    )
    seen: dict[str, int] = {}
    for i, o in enumerate(obstacles):
        if o.id is not None and seen.setdefault(o.id, i) != i:
            raise error(f"obstacles[{i}].id", f"{show(o.id)} is already obstacles[{seen[o.id]}]")
    return obstacles


def parse_elbows(raw: Mapping[str, Any], *, agree: bool = True) -> dict[str, int]:
    """The optional ``start_elbow`` and ``goal_elbow``; with ``agree`` (version 1: a motion of
    the tool point stays on one elbow branch) they must be equal."""
    elbows = {k: parse_elbow(raw[k], k) for k in ("start_elbow", "goal_elbow") if k in raw}
    if agree and len(set(elbows.values())) > 1:
        raise error(
            "goal_elbow",
            f"{elbows['goal_elbow']:+d} differs from start_elbow {elbows['start_elbow']:+d}; a "
            "motion stays on one elbow branch",
        )
    return elbows


def map_image_name(raw: Mapping[str, Any]) -> str | None:
    """The optional ``map_image`` path as written (not read yet)."""
    if "map_image" not in raw:
        return None
    image = string(raw["map_image"], "map_image")
    if not image.strip():
        raise error("map_image", f"expected a path to a PNG file, got {show(image)}")
    return image


def read_map_image(
    image: str, spec: MapSpec, base_dir: str | os.PathLike[str] | None
) -> NDArray[np.bool_]:
    """The map image's occupancy, relative to ``base_dir``; its shape must be the map's."""
    occupancy = read_occupancy(Path(base_dir if base_dir is not None else ".") / image)
    if occupancy.shape != spec.shape:
        raise error(
            "map_image",
            f"image {show(image)} has shape (rows, cols) = {occupancy.shape}, but the map "
            f"is {spec.shape} cells (map.size / map.resolution)",
        )
    return occupancy


# Version 2 ----------------------------------------------------------------------------------------
def tip_point(obj: Any, path: str, robot: Scara) -> tuple[float, float, float]:
    """A tool-tip point ``[x, y, z]`` [m] with ``z`` in the quill's stroke."""
    raw = sequence(obj, path, length=3, what="numbers")
    x, y = (coordinate(raw[i], f"{path}[{i}]") for i in range(2))
    z = number(raw[2], f"{path}[2]")
    top = robot.bodies.tip_height_m
    low = top - robot.d3_max_m
    if not low - STROKE_TOL_M <= z <= top + STROKE_TOL_M:
        raise error(
            f"{path}[2]",
            f"the tool tip's height must be in [{low:.6g}, {top:.6g}] m (the quill's stroke), "
            f"got {show(raw[2])}",
        )
    return (x, y, z)


def payload_kg(obj: Any, path: str, robot: Scara) -> float:
    """A payload >= 0 [kg] that joint 3 can hold against gravity with the quill."""
    payload = number(obj, path)
    if payload < 0:
        raise error(path, f"must be >= 0, got {show(obj)}")
    most = robot.d3_force / STANDARD_GRAVITY_M_S2 - robot.m3_kg
    if payload >= most:
        raise error(
            path,
            f"{payload:.6g} kg is more than joint 3 can hold against gravity "
            f"({robot.d3_force:.6g} N for the quill's {robot.m3_kg:.6g} kg and the payload: "
            f"less than {most:.6g} kg)",
        )
    return payload
