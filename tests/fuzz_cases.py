"""Mutated scenario files for the fuzz suite (``tests/test_fuzz.py``) and the contract it checks.

The contract: reading any file either returns a scenario or raises a
:class:`~tpp.errors.ScenarioError` with a one-line message naming the field; any other exception
(or warning) is a breach, :func:`check_contract`. :func:`cases` draws a :class:`Case` from the
example scenarios of every format (``examples/scenarios/*.json``) and the bad-scenario tests'
``BASE``, mutated a few times by the operators of :data:`OPERATORS` (replace a value, delete or
add a key, repeat a key, change a list, scale or nudge numbers, put points exactly on limits,
switch the version, swap an obstacle's type, point ``map_image`` at a random or broken PNG), and
sometimes damaged as bytes. The case's ``repr`` holds its steps and JSON text, which the tests
note, so a failure shows what reproduces it.
"""

from __future__ import annotations

import copy
import io
import json
import math
import struct
import sys
import warnings
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import strategies as st
from PIL import Image

from scara import Scara
from tests.tpp.bad_scenarios import BASE
from tpp.errors import ScenarioError
from tpp.problem.scene import Scene

__all__ = [
    "DIRECTORY",
    "KNOWN",
    "SEEDS",
    "Case",
    "ContractViolation",
    "Deep",
    "Raw",
    "blank_png",
    "cases",
    "check_contract",
    "huge_header_png",
    "json_text",
    "map_image",
]

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "examples" / "scenarios"
_ROBOT = Scara()


# The contract ------------------------------------------------------------------------------------
class ContractViolation(AssertionError):
    """Reading a file raised something other than a one-line ScenarioError."""


def check_contract(load: Callable[[], Any]) -> Scene | ScenarioError:
    """Run ``load`` with every warning an error; return the scenario or the ScenarioError.

    Raises
    ------
    ContractViolation
        If ``load`` returned something that is no scenario, raised another exception (or warned),
        or raised a ScenarioError whose message is empty, not one line or names no field.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            result = load()
    except ScenarioError as exc:
        message = str(exc)
        if not message.strip() or len(message.splitlines()) != 1 or ": " not in message:
            raise ContractViolation(f"message not one line naming a field: {message!r}") from exc
        return exc
    except Exception as exc:  # the breach this suite looks for
        raise ContractViolation(f"{type(exc).__name__} instead of ScenarioError: {exc}") from exc
    if not isinstance(result, Scene):
        raise ContractViolation(f"returned {type(result).__name__}, not a scenario")
    return result


# JSON text ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Raw:
    """A JSON token written as is (``NaN``, ``1e999``: numbers json.dumps does not write)."""

    text: str


@dataclass(frozen=True)
class Deep:
    """Arrays nested as deep as the stack allows, less ``margin`` levels: the decoder may just
    reach the innermost one, and any recursive function called deeper in the stack may not."""

    margin: int

    def depth(self) -> int:
        frames = 0
        frame = sys._getframe()
        while frame is not None:
            frames, frame = frames + 1, frame.f_back
        return max(1, sys.getrecursionlimit() - frames - self.margin)

    def text(self) -> str:
        n = self.depth()
        return "[" * n + "]" * n


#: A key that starts with this is written without it: the object then repeats that key.
_REPEAT = "\x00repeat\x00"
#: The value of an image name that is written as a directory.
DIRECTORY = b"\x00directory\x00"


def json_text(value: Any, *, short: bool = False) -> str:
    """``value`` as compact JSON text, with :class:`Raw` tokens and repeated keys; with
    ``short``, a :class:`Deep` value as a note of its depth (for messages)."""
    if isinstance(value, Raw):
        return value.text
    if isinstance(value, Deep):
        return f"<arrays nested {value.depth()} deep>" if short else value.text()
    if isinstance(value, dict):
        items = (
            f"{json.dumps(str(k).removeprefix(_REPEAT))}: {json_text(v, short=short)}"
            for k, v in value.items()
        )
        return "{" + ", ".join(items) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(json_text(v, short=short) for v in value) + "]"
    return json.dumps(value)


# Cases -------------------------------------------------------------------------------------------
@dataclass
class Case:
    """One mutated scenario file, the images beside it and how it was made."""

    seed: str
    doc: Any
    images: dict[str, bytes] = field(default_factory=dict)
    steps: list[str] = field(default_factory=list)
    damage: tuple[str, int] | None = None

    def text(self) -> str:
        return json_text(self.doc)

    def file_bytes(self) -> bytes:
        data = self.text().encode("utf-8")
        if self.damage is None:
            return data
        kind, n = self.damage
        if kind == "truncate":
            return data[: n % (len(data) + 1)]
        if kind == "bom":
            return b"\xef\xbb\xbf" + data
        if kind == "bad_byte":
            i = n % (len(data) + 1)
            return data[:i] + b"\xff" + data[i:]
        if kind == "utf16":
            return self.text().encode("utf-16")
        if kind == "trailing":
            return data + b" ," if n % 2 else data + b"\x00"
        return b"   \n" if kind == "blank" else b""

    def write(self, directory: Path, name: str = "scenario.json") -> Path:
        """Write the file and its images into ``directory``; return the file's path."""
        for image, data in self.images.items():
            target = directory / image
            target.parent.mkdir(parents=True, exist_ok=True)
            if data == DIRECTORY:
                target.mkdir(exist_ok=True)
            else:
                target.write_bytes(data)
        path = directory / name
        path.write_bytes(self.file_bytes())
        return path

    def __repr__(self) -> str:
        images = {k: (v[:16], len(v)) for k, v in self.images.items()}
        return (
            f"Case(seed={self.seed!r}, steps={self.steps!r}, damage={self.damage!r}, "
            f"images={images!r},\n  text={json_text(self.doc, short=True)!r})"
        )


def _seeds() -> list[tuple[str, Any, dict[str, bytes]]]:
    out = [("bad_scenarios.BASE", copy.deepcopy(BASE), {})]
    for path in sorted(SCENARIOS.glob("[!_.]*.json")):  # not scratch files such as _big.json
        doc = json.loads(path.read_text(encoding="utf-8"))
        images = {}
        if isinstance(doc.get("map_image"), str) and (path.parent / doc["map_image"]).is_file():
            images[doc["map_image"]] = (path.parent / doc["map_image"]).read_bytes()
        out.append((path.name, doc, images))
    return out


#: (name, decoded document, images beside it) of every seed; each is a valid scenario.
SEEDS = _seeds()


# Paths into a document ---------------------------------------------------------------------------
DocPath = tuple[str | int, ...]


def _paths(value: Any, prefix: DocPath = ()) -> Iterator[tuple[DocPath, Any]]:
    yield prefix, value
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*prefix, i))


def _set(doc: Any, path: DocPath, value: Any) -> Any:
    if not path:
        return value
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = value
    return doc


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _pick(draw: Any, doc: Any, keep: Callable[[DocPath, Any], bool]) -> tuple[DocPath, Any] | None:
    found = [(p, v) for p, v in _paths(doc) if keep(p, v)]
    return draw(st.sampled_from(found)) if found else None


# Values ------------------------------------------------------------------------------------------
_RAW = [
    "NaN",
    "Infinity",
    "-Infinity",
    "1e999",
    "-1e999",
    "1e-999",
    "-0",
    "-0.0",
    "4.9e-324",
    "1.7976931348623157e308",
    "1" + "0" * 400,
    "9" * 5000,  # past Python's digit limit for int(): json.loads raises ValueError
]
_KEYS = [
    "version", "name", "map", "size", "resolution", "origin", "safety_margin", "start", "goal",
    "obstacles", "type", "center", "radius", "angle", "vertices", "id", "height", "map_image",
    "map_image_height", "payload_kg", "start_elbow", "goal_elbow", "cycle", "stations", "point",
    "dwell_s", "payload_after_kg", "depart_m", "approach_m", "closed", "lift_m",
]  # fmt: skip
_TEXT = [
    "", " ", "circle", "rectangle", "polygon", "map.png", "\ud800", "x\udc80y", "é", "a,b",
    "x:y", " pad", "\n", "1", "null", "pick", "place", "#0", "💥",
]  # fmt: skip
_SPECIAL_NUMBERS = [
    0, -0.0, 1, -1, 2, 3, 0.5, 1e-320, 5e-324, 1e-12, 1e308, -1e308, 2**53 + 1, 10**400,
    1000.0, 1000.0000001, 4_000_000, 0.01, 0.001, 1e-4,
]  # fmt: skip
_FACTORS = [0.0, -1.0, 1e-300, 1e-12, 1e-6, 0.1, 0.5, 1 - 1e-9, 1 + 1e-9, 2.0, 10.0, 1e6, 1e300]

finite_floats = st.floats(min_value=-1e308, max_value=1e308, allow_nan=False)
numbers = st.one_of(
    st.floats(-1.0, 1.0),
    finite_floats,
    st.integers(-10, 10),
    st.integers(-(10**30), 10**30),
    st.sampled_from(_SPECIAL_NUMBERS),
    st.sampled_from(_RAW).map(Raw),
)
strings = st.one_of(st.sampled_from(_TEXT), st.text(max_size=6))
keys = st.one_of(st.sampled_from(_KEYS), st.sampled_from(["colour", "", "Version", " map"]))
scalars = st.one_of(st.none(), st.booleans(), numbers, strings, st.builds(Deep, st.integers(0, 40)))
json_values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=3),
    max_leaves=8,
)


def _eps(draw: Any) -> float:
    """A signed step of 1e-12 to 1e-3, or 0."""
    exponent = draw(st.integers(-12, -3))
    mantissa = draw(st.sampled_from([0.0, 1.0, 2.5, 5.0]))
    return draw(st.sampled_from([1.0, -1.0])) * mantissa * 10.0**exponent


def _float(x: float) -> float:
    """``x`` as a finite float: a JSON number past the float range becomes ±1e308."""
    try:
        value = float(x)
    except OverflowError:
        value = math.inf if x > 0 else -math.inf
    return value if math.isfinite(value) else math.copysign(1e308, value)


# Operators ---------------------------------------------------------------------------------------
def _near(old: Any) -> st.SearchStrategy[Any]:
    """Values like ``old`` (a number near it, a point of other numbers), so that a replaced
    value often passes the type checks and reaches the geometry's."""
    if _is_number(old):
        near = st.floats(-1.0, 1.0).map(lambda f: _float(_float(old) * (1.0 + f)))
        return near | st.floats(-1.0, 1.0)
    if isinstance(old, list) and old and all(_is_number(v) for v in old):
        return st.lists(st.floats(-1.0, 1.0), min_size=len(old) - 1, max_size=len(old) + 1)
    return json_values


def replace(draw: Any, case: Case) -> None:
    """Replace a value (the whole document now and then) by a random JSON value or one like it."""
    paths = [(p, v) for p, v in _paths(case.doc) if p]
    path, old = draw(st.sampled_from(paths)) if paths and draw(st.integers(0, 9)) else ((), None)
    case.doc = _set(case.doc, path, draw(json_values | _near(old)))
    case.steps.append(f"replace {path}")


def delete(draw: Any, case: Case) -> None:
    found = _pick(draw, case.doc, lambda p, v: isinstance(v, dict | list) and len(v) > 0)
    if found is not None:
        path, parent = found
        key = draw(
            st.sampled_from(list(parent) if isinstance(parent, dict) else range(len(parent)))
        )
        del parent[key]
        case.steps.append(f"delete {(*path, key)}")


def add_key(draw: Any, case: Case) -> None:
    found = _pick(draw, case.doc, lambda p, v: isinstance(v, dict))
    if found is not None:
        path, obj = found
        key = draw(keys)
        obj[key] = draw(json_values)
        case.steps.append(f"add {(*path, key)}")


def repeat_key(draw: Any, case: Case) -> None:
    found = _pick(draw, case.doc, lambda p, v: isinstance(v, dict) and len(v) > 0)
    if found is not None:
        path, obj = found
        names = [k for k in obj if not k.startswith(_REPEAT)]
        if not names:
            return
        key = draw(st.sampled_from(names))
        obj[_REPEAT + key] = copy.deepcopy(obj[key]) if draw(st.booleans()) else draw(json_values)
        case.steps.append(f"repeat key {(*path, key)}")


def change_list(draw: Any, case: Case) -> None:
    found = _pick(draw, case.doc, lambda p, v: isinstance(v, list) and len(v) > 0)
    if found is not None:
        path, items = found
        i = draw(st.integers(0, len(items) - 1))
        how = draw(st.sampled_from(["duplicate", "remove", "reverse", "append"]))
        if how == "duplicate":
            items.insert(draw(st.integers(0, len(items))), copy.deepcopy(items[i]))
        elif how == "remove":
            del items[i]
        elif how == "reverse":
            items.reverse()
        else:
            items.append(draw(json_values))
        case.steps.append(f"{how} item {(*path, i)}")


def scale(draw: Any, case: Case) -> None:
    found = _pick(draw, case.doc, lambda p, v: _is_number(v))
    if found is not None:
        path, value = found
        factor = draw(st.sampled_from(_FACTORS))
        case.doc = _set(case.doc, path, _float(_float(value) * factor))
        case.steps.append(f"scale {path} by {factor:g}")


def nudge(draw: Any, case: Case) -> None:
    found = _pick(draw, case.doc, lambda p, v: _is_number(v))
    if found is not None:
        path, value = found
        step = _eps(draw)
        case.doc = _set(case.doc, path, _float(_float(value) + step))
        case.steps.append(f"nudge {path} by {step:g}")


def _get(doc: Any, *path: str | int, default: Any = None) -> Any:
    for key in path:
        try:
            doc = doc[key]
        except (KeyError, IndexError, TypeError):
            return default
    return doc


def _num(value: Any, default: float) -> float:
    if not _is_number(value) or abs(value) > 1e300:
        return default
    return float(value)


def _limit_points(draw: Any, doc: Any, old: list[Any], old_path: DocPath) -> tuple[float, float]:
    """A plan-view point exactly on a limit of ``doc`` (± a tiny step)."""
    eps = _eps(draw)
    angle = draw(st.floats(-math.pi, math.pi))
    margin = _num(_get(doc, "safety_margin"), 0.02)
    kind = draw(st.sampled_from(["reach", "base", "edge", "obstacle", "other end", "origin"]))
    if kind in ("reach", "base"):
        base = _ROBOT.bodies.base.radius_m
        radius = _num(_get(doc, *old_path[:-1], "radius"), 0.0) if old_path else 0.0
        limits = (
            [_ROBOT.r_min_m, _ROBOT.r_max_m]
            if kind == "reach"
            else [base, base + margin, base + radius, base + radius + margin]
        )
        r = draw(st.sampled_from(limits)) + eps
        return (r * math.cos(angle), r * math.sin(angle))
    if kind == "edge":
        ox, oy = (_num(_get(doc, "map", "origin", i), 0.0) for i in (0, 1))
        sx = _num(_get(doc, "map", "size", 0), 0.6)
        x = draw(st.sampled_from([ox, ox + sx])) + eps
        return (x, _num(old[1], oy) if len(old) > 1 else oy)
    if kind == "obstacle":
        obstacles = _get(doc, "obstacles", default=[])
        obstacle = (
            draw(st.sampled_from(obstacles)) if isinstance(obstacles, list) and obstacles else {}
        )
        cx, cy = (_num(_get(obstacle, "center", i), 0.3) for i in (0, 1))
        r = _num(_get(obstacle, "radius"), _num(_get(obstacle, "size", 0), 0.0) / 2) + margin + eps
        return (cx + r * math.cos(angle), cy + r * math.sin(angle))
    if kind == "other end":
        other = _get(doc, "start") or _get(doc, "cycle", "stations", 0, "point") or [0.3, 0.3]
        return (_num(_get(other, 0), 0.3) + eps, _num(_get(other, 1), 0.3))
    return (eps, 0.0)


def _is_point(path: DocPath, value: Any) -> bool:
    return isinstance(value, list) and len(value) in (2, 3) and all(_is_number(v) for v in value)


def on_limit(draw: Any, case: Case) -> None:
    """Put a point exactly on a limit: the reach, the map's edge, an obstacle's margin, the other
    end, the stroke's top or bottom."""
    found = _pick(draw, case.doc, _is_point)
    if found is None:
        return
    path, old = found
    x, y = _limit_points(draw, case.doc, old, path)
    new: list[Any] = [x, y]
    if len(old) == 3:
        top = _ROBOT.bodies.tip_height_m
        z = draw(st.sampled_from([_float(old[2]), top, top - _ROBOT.d3_max_m])) + _eps(draw)
        new.append(z)
    case.doc = _set(case.doc, path, new)
    case.steps.append(f"on limit {path}")


#: Limits of the format and the arm [m, kg, s, rad]: the longest and shortest length, the map's
#: most cells (2000 of 0.001 m on a side), the quill's stroke, the reach, the base column, the
#: payload joint 3 holds, the longest dwell, the joint limits, the same-point tolerance.
_LIMITS = [
    1000.0, 1e-9, 2.0, 0.001, 0.22, 0.02, 0.2, _ROBOT.r_min_m, _ROBOT.r_max_m, 0.1,
    _ROBOT.d3_force / 9.80665 - _ROBOT.m3_kg, 3600.0, *_ROBOT.q_max, 1e-6, math.pi,
]  # fmt: skip


def limit_number(draw: Any, case: Case) -> None:
    """Replace a number by a limit of the format or the arm, exactly or a tiny step off."""
    found = _pick(draw, case.doc, lambda p, v: _is_number(v))
    if found is not None:
        path, _ = found
        sign = draw(st.sampled_from([1.0, -1.0])) if draw(st.integers(0, 3)) == 0 else 1.0
        value = sign * draw(st.sampled_from(_LIMITS)) + _eps(draw)
        case.doc = _set(case.doc, path, value)
        case.steps.append(f"limit {path} = {value!r}")


def degenerate_polygon(draw: Any, case: Case) -> None:
    """Make an obstacle a polygon that is nearly degenerate: almost collinear, a vertex almost
    repeated, a spike, or an edge that almost touches another."""
    found = _pick(
        draw, case.doc, lambda p, v: len(p) == 2 and p[0] == "obstacles" and isinstance(v, dict)
    )
    if found is None:
        return
    path, o = found
    cx, cy = (_num(_get(o, "center", i), 0.3) for i in (0, 1))
    r = _num(o.get("radius"), 0.04)
    eps = _eps(draw)
    square = [[cx - r, cy - r], [cx + r, cy - r], [cx + r, cy + r], [cx - r, cy + r]]
    kind = draw(st.sampled_from(["collinear", "repeat", "spike", "pinch", "sliver"]))
    if kind == "collinear":
        vertices = [[cx - r, cy], [cx, cy + eps], [cx + r, cy]]
    elif kind == "repeat":
        vertices = [*square[:2], [square[1][0] + eps, square[1][1]], *square[2:]]
    elif kind == "spike":
        vertices = [*square[:2], [cx + 10 * r, cy], [cx + r, cy + eps], *square[2:]]
    elif kind == "pinch":  # two lobes meeting (almost) in a point
        vertices = [[cx - r, cy - r], [cx + eps, cy], [cx - r, cy + r], [cx + r, cy + r], [cx, cy]]
        vertices.append([cx + r, cy - r])
    else:
        vertices = [[cx - r, cy], [cx + r, cy], [cx + r, cy + abs(eps)], [cx - r, cy + abs(eps)]]
    for key in ("center", "radius", "size", "angle"):
        o.pop(key, None)
    o.update(type="polygon", vertices=vertices)
    case.steps.append(f"{kind} polygon {path}")


def switch_version(draw: Any, case: Case) -> None:
    doc = case.doc
    if not isinstance(doc, dict):
        return
    new = 1 if doc.get("version") == 2 else 2
    doc["version"] = new
    case.steps.append(f"version {new}")
    if not draw(st.booleans()):
        return
    obstacles = doc.get("obstacles") if isinstance(doc.get("obstacles"), list) else []
    if new == 2:  # tool-tip points and heights, as a version-2 file has them
        z = draw(st.sampled_from([0.05, 0.1, 0.02, 0.22]))
        for key in ("start", "goal"):
            if isinstance(doc.get(key), list):
                doc[key] = [*doc[key][:2], z]
        for o in obstacles:
            if isinstance(o, dict):
                o["height"] = draw(st.sampled_from([0.04, 0.19, 0.5, 1e-9]))
        if "map_image" in doc:
            doc["map_image_height"] = 0.1
        return
    cycle = doc.pop("cycle", None)
    stations = _get(cycle, "stations", default=[])
    for key, i in (("start", 0), ("goal", 1)):
        point = _get(stations, i, "point")
        if isinstance(point, list):
            doc[key] = point
        if isinstance(doc.get(key), list):
            doc[key] = doc[key][:2]
    for key in ("payload_kg", "map_image_height"):
        doc.pop(key, None)
    for o in obstacles:
        if isinstance(o, dict):
            o.pop("height", None)


def swap_type(draw: Any, case: Case) -> None:
    found = _pick(
        draw, case.doc, lambda p, v: len(p) == 2 and p[0] == "obstacles" and isinstance(v, dict)
    )
    if found is None:
        return
    path, o = found
    kind = draw(st.sampled_from(["circle", "rectangle", "polygon"]))
    case.steps.append(f"type {path} {o.get('type')!r} -> {kind!r}")
    o["type"] = kind
    if not draw(st.booleans()):
        return  # the keys of the old type stay: an unknown or a missing key
    cx, cy = (_num(_get(o, "center", i), _num(_get(o, "vertices", 0, i), 0.3)) for i in (0, 1))
    r = _num(o.get("radius"), _num(_get(o, "size", 0), 0.08) / 2)
    for key in ("center", "radius", "size", "angle", "vertices"):
        o.pop(key, None)
    if kind == "circle":
        o.update(center=[cx, cy], radius=r)
    elif kind == "rectangle":
        o.update(center=[cx, cy], size=[2 * r, r], angle=draw(st.floats(-7.0, 7.0)))
    else:
        n = draw(st.integers(3, 6))
        o["vertices"] = [
            [cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n)]
            for k in range(n)
        ]


def map_image(draw: Any, case: Case) -> None:
    """Point ``map_image`` at a random PNG (of the map's shape or not), a broken one or none."""
    if not isinstance(case.doc, dict):
        return
    name = draw(st.sampled_from(["map.png", "maps/m.png", "missing.png", "dir.png"]))
    case.doc["map_image"] = name
    if case.doc.get("version") == 2 and draw(st.integers(0, 4)) > 0:
        case.doc["map_image_height"] = draw(st.sampled_from([0.1, 0.02, 0.22, 0.5, 1e-9]))
    if name == "dir.png":
        case.images[name] = DIRECTORY
    elif name != "missing.png":
        data, note = draw(png_files(_map_shape(case.doc)))
        case.images[name] = data
        case.steps.append(f"map_image {name}: {note}")
        return
    case.steps.append(f"map_image {name}")


#: The mutation operators, those that keep a file near valid more often than the others.
OPERATORS = [
    *[replace, nudge, on_limit, limit_number] * 3,
    *[scale, switch_version, swap_type, map_image, degenerate_polygon] * 2,
    delete,
    add_key,
    repeat_key,
    change_list,
]


# Images ------------------------------------------------------------------------------------------
def _map_shape(doc: Any) -> tuple[int, int]:
    """(rows, cols) of the document's map, or (10, 10) when it has none of a sensible size."""
    res = _num(_get(doc, "map", "resolution"), 0.0)
    sizes = [_num(_get(doc, "map", "size", i), 0.0) for i in (0, 1)]
    if res <= 0.0 or min(sizes) <= 0.0 or max(sizes) / res > 200.0:
        return (10, 10)
    return (max(1, round(sizes[1] / res)), max(1, round(sizes[0] / res)))


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: PNG colour type (grey, RGB, palette, grey + alpha, RGBA) -> allowed bit depths, channels.
_PNG_TYPES = {
    0: ((1, 2, 4, 8, 16), 1),
    2: ((8, 16), 3),
    3: ((1, 2, 4, 8), 1),
    4: ((8, 16), 2),
    6: ((8, 16), 4),
}


def _raw_png(rows: int, cols: int, color: int, depth: int, data: bytes) -> bytes:
    """A PNG written byte by byte, of any colour type and depth (Pillow writes only a few)."""
    channels = _PNG_TYPES[color][1]
    stride = (cols * channels * depth + 7) // 8
    need = rows * stride
    body = (data * (need // max(len(data), 1) + 1))[:need] if data else bytes(need)
    lines = b"".join(b"\x00" + body[r * stride : (r + 1) * stride] for r in range(rows))
    ihdr = struct.pack(">IIBBBBB", cols, rows, depth, color, 0, 0, 0)
    chunks = _chunk(b"IHDR", ihdr)
    if color == 3:
        # Four colours: the random data's indices past them are outside the palette.
        chunks += _chunk(b"PLTE", bytes(range(0, 256, 85)) * 3)
    return _SIGNATURE + chunks + _chunk(b"IDAT", zlib.compress(lines)) + _chunk(b"IEND", b"")


def huge_header_png(rows: int, cols: int, *, first_row: bool = False) -> bytes:
    """A PNG of a few bytes whose header claims ``rows`` x ``cols`` 8-bit grey pixels; its data
    is missing (or holds ``first_row`` only)."""
    ihdr = struct.pack(">IIBBBBB", cols, rows, 8, 0, 0, 0, 0)
    data = _chunk(b"IDAT", zlib.compress(bytes(cols + 1))) if first_row else b""
    return _SIGNATURE + _chunk(b"IHDR", ihdr) + data + _chunk(b"IEND", b"")


def blank_png(rows: int, cols: int) -> bytes:
    """A valid white 1-bit PNG of ``rows`` x ``cols`` pixels: a few kilobytes for millions."""
    line = b"\x00" + b"\xff" * ((cols + 7) // 8)
    ihdr = struct.pack(">IIBBBBB", cols, rows, 1, 0, 0, 0, 0)
    idat = _chunk(b"IDAT", zlib.compress(line * rows))
    return _SIGNATURE + _chunk(b"IHDR", ihdr) + idat + _chunk(b"IEND", b"")


def _pixels(draw: Any, shape: tuple[int, int]) -> np.ndarray:
    """A boolean occupancy of ``shape``: empty, full, random, one dark pixel or a block."""
    pattern = draw(st.sampled_from(["free", "random", "dot", "block", "occupied", "border"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    dark = np.zeros(shape, dtype=bool)
    if pattern == "random":
        dark = rng.random(shape) < draw(st.sampled_from([0.01, 0.1, 0.5]))
    elif pattern == "dot":
        dark[rng.integers(shape[0]), rng.integers(shape[1])] = True
    elif pattern == "block":
        r, c = rng.integers(shape[0]), rng.integers(shape[1])
        dark[r : r + rng.integers(1, 12), c : c + rng.integers(1, 12)] = True
    elif pattern == "occupied":
        dark[:] = True
    elif pattern == "border":
        dark[0, :] = dark[-1, :] = dark[:, 0] = dark[:, -1] = True
    return dark


def _pillow_png(dark: np.ndarray, mode: str, near: bool) -> bytes:
    """``dark`` as a PNG of Pillow ``mode``; with ``near``, grey values beside the threshold."""
    lo, hi = (127, 128) if near else (0, 255)
    grey = np.where(dark, lo, hi).astype(np.uint8)
    if mode == "1":
        image = Image.fromarray(~dark)
    elif mode == "I;16":
        lo16, hi16 = (32767, 32768) if near else (0, 65535)
        image = Image.fromarray(np.where(dark, lo16, hi16).astype(np.uint16))
    elif mode in ("RGB", "RGBA"):
        image = Image.fromarray(np.stack([grey] * len(mode), axis=-1))
    elif mode == "LA":
        image = Image.merge("LA", (Image.fromarray(grey), Image.fromarray(~grey)))
    elif mode == "P":
        image = Image.fromarray(grey).convert("P")
    else:
        image = Image.fromarray(grey)
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue()


@st.composite
def png_files(draw: Any, shape: tuple[int, int]) -> tuple[bytes, str]:
    """Bytes of an image file and a note of what it is: a PNG of the map's shape or not, of a
    Pillow mode or written byte by byte, truncated, garbage, another format, or a header that
    claims a huge image."""
    kinds = ["pillow"] * 4 + ["raw"] * 2 + ["truncated", "garbage", "other format", "huge header"]
    kind = draw(st.sampled_from(kinds))
    rows, cols = shape
    shapes = [(rows, cols)] * 4 + [(cols, rows), (rows + 1, cols), (1, 1), (rows, cols - 1)]
    shape = draw(st.sampled_from(shapes))
    shape = (max(shape[0], 1), max(shape[1], 1))
    if kind == "huge header":
        height, width = draw(st.sampled_from([(5000, 5000), (9000, 10000), (20000, 20000)]))
        data = huge_header_png(height, width, first_row=draw(st.booleans()))
        return data, f"huge header {height}x{width}"
    if kind == "garbage":
        prefix = draw(st.sampled_from([b"", _SIGNATURE]))
        return prefix + draw(st.binary(max_size=40)), "garbage"
    if kind == "raw":
        color = draw(st.sampled_from(sorted(_PNG_TYPES)))
        depth = draw(st.sampled_from(_PNG_TYPES[color][0]))
        data = _raw_png(*shape, color, depth, draw(st.binary(min_size=1, max_size=16)))
        return data, f"raw png {shape} type {color} depth {depth}"
    mode = draw(st.sampled_from(["1", "L", "LA", "RGB", "RGBA", "I;16", "P"]))
    near = draw(st.booleans())
    data = _pillow_png(_pixels(draw, shape), mode, near)
    note = f"{mode} {shape} near={near}"
    if kind == "truncated":
        cut = draw(st.integers(0, len(data) - 1))
        return data[:cut], f"{note} cut at {cut}"
    if kind == "other format":
        fmt = draw(st.sampled_from(["GIF", "BMP", "TIFF"]))
        out = io.BytesIO()
        Image.open(io.BytesIO(data)).convert("L").save(out, format=fmt)
        return out.getvalue(), f"{note} as {fmt}"
    return data, note


# Known breaches ----------------------------------------------------------------------------------
def _seed(name: str) -> Any:
    return copy.deepcopy(next(doc for seed, doc, _ in SEEDS if seed == name))


def _known() -> list[tuple[str, Case]]:
    arm, cycle = _seed("arm_column.json"), _seed("cycle_low_block.json")
    base = _seed("bad_scenarios.BASE")
    tiny_rect = {"type": "rectangle", "center": [0.45, 0.15], "size": [1e-301, 0.05]}
    thin_block = {**cycle["obstacles"][0], "size": [0.65, 1e-248]}
    return [
        (
            "png_header_claiming_90e6_pixels",
            Case(
                "known", {**base, "map_image": "map.png"}, {"map.png": huge_header_png(9000, 10000)}
            ),
        ),
        ("v2_start_at_1e155_m", Case("known", {**arm, "start": [0.6, 1e155, 0.1]})),
        ("v1_rectangle_1e-301_m_wide", Case("known", {**base, "obstacles": [tiny_rect]})),
        ("v2_block_1e-248_m_thin", Case("known", {**cycle, "obstacles": [thin_block]})),
    ]


#: (id, case) of the breaches the fuzz tests found, each a bad file the loader must refuse.
KNOWN = _known()


# The strategy ------------------------------------------------------------------------------------
@st.composite
def cases(
    draw: Any,
    *,
    max_steps: int = 4,
    damage: bool = True,
    first: Callable[[Any, Case], None] | None = None,
) -> Case:
    """A seed scenario mutated up to ``max_steps`` times (after ``first`` when given), its bytes
    damaged now and then (unless not ``damage``)."""
    name, doc, images = draw(st.sampled_from(SEEDS))
    case = Case(seed=name, doc=copy.deepcopy(doc), images=dict(images))
    if first is not None:
        first(draw, case)
    for _ in range(draw(st.integers(0, max_steps))):
        draw(st.sampled_from(OPERATORS))(draw, case)
    if damage and draw(st.integers(0, 19)) == 19:
        kind = draw(
            st.sampled_from(["truncate", "bom", "bad_byte", "utf16", "trailing", "blank", "empty"])
        )
        case.damage = (kind, draw(st.integers(0, 2**16)))
    return case
