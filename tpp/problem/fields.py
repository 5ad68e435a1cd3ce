"""Typed readers for the fields of JSON input files, with one-line error messages.

Each reader takes the decoded value and its field path (``obstacles[2].radius``) and returns the
value or raises a :class:`~tpp.errors.ScenarioError` whose message starts with the path, e.g.
``obstacles[2].radius: must be > 0, got -0.1``. Shared by every file format of
:mod:`tpp.problem`.
"""

from __future__ import annotations

import json
import math
import numbers
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from tpp.errors import ScenarioError

__all__ = [
    "MAX_LENGTH_M",
    "MIN_LENGTH_M",
    "JsonObject",
    "coordinate",
    "error",
    "fmt_point",
    "join",
    "json_object",
    "keys",
    "number",
    "pair",
    "point",
    "positive",
    "sequence",
    "show",
    "string",
]


# Error messages ----------------------------------------------------------------------------------
def show(value: Any, *, limit: int = 60) -> str:
    """Render an input value for a message: JSON spelling, one line, at most ``limit`` chars."""
    try:
        text = json.dumps(value, ensure_ascii=False, allow_nan=True)
    except (TypeError, ValueError):
        text = repr(value)
    except RecursionError:
        text = f"a {type(value).__name__} nested too deeply to show"
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fmt_point(p: Sequence[float]) -> str:
    """A point for a message: ``(0.3, 0.25)``, ``(0.3, 0.25, 0.05)``."""
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


def error(path: str, text: str) -> ScenarioError:
    """The error for field ``path`` (``""`` is the whole scenario), always one line."""
    message = f"{path or 'scenario'}: {text}"
    return ScenarioError(" ".join(message.splitlines()))


def join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


# Typed field readers ------------------------------------------------------------------------------
class JsonObject(dict[str, Any]):
    """A decoded JSON object that remembers keys the file gave more than once."""

    duplicates: tuple[str, ...] = ()


def json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    obj = JsonObject(pairs)
    if len(obj) != len(pairs):  # counted in one pass (a count per key would be quadratic)
        counts = Counter(k for k, _ in pairs)
        obj.duplicates = tuple(sorted(k for k, n in counts.items() if n > 1))
    return obj


def keys(
    obj: Any, path: str, required: frozenset[str], optional: frozenset[str] = frozenset()
) -> Mapping[str, Any]:
    """Return ``obj`` as a mapping after checking its keys: no unknown, duplicate or null ones."""
    if not isinstance(obj, Mapping):
        raise error(path, f"expected an object, got {show(obj)}")
    duplicates: tuple[str, ...] = getattr(obj, "duplicates", ())
    if duplicates:
        raise error(join(path, duplicates[0]), "key given more than once")
    allowed = required | optional
    for key, value in obj.items():
        if key not in allowed:
            names = ", ".join(sorted(allowed))
            raise error(join(path, str(key)), f"unknown key (allowed here: {names})")
        if value is None:
            raise error(join(path, key), "null is not a value (omit an optional key instead)")
    for key in sorted(required):
        if key not in obj:
            raise error(join(path, key), "required key is missing")
    return obj


def number(obj: Any, path: str) -> float:
    """Return a finite JSON number as float (booleans are not numbers)."""
    if isinstance(obj, bool | np.bool_) or not isinstance(obj, numbers.Real):
        raise error(path, f"expected a number, got {show(obj)}")
    try:
        value = float(obj)
    except OverflowError:
        value = math.inf
    if not math.isfinite(value):
        raise error(path, f"expected a finite number, got {show(obj)}")
    return value


#: The largest length or coordinate a scenario may give [m]: a SCARA's cell is a couple of
#: metres; far beyond it the geometry's arithmetic overflows (1e154 m squared is past a float).
MAX_LENGTH_M = 1000.0
#: The smallest length a scenario may give [m], a nanometre: far below it a squared length
#: underflows and its inverse overflows (a rectangle of 1e-300 m).
MIN_LENGTH_M = 1e-9


def _within(value: float, obj: Any, path: str) -> float:
    if abs(value) > MAX_LENGTH_M:
        raise error(path, f"must be within {MAX_LENGTH_M:g} m, got {show(obj)}")
    return value


def coordinate(obj: Any, path: str) -> float:
    """A coordinate [m] within :data:`MAX_LENGTH_M` of the origin."""
    return _within(number(obj, path), obj, path)


def positive(obj: Any, path: str) -> float:
    """A length > 0 [m], from :data:`MIN_LENGTH_M` to :data:`MAX_LENGTH_M`."""
    value = number(obj, path)
    if value <= 0:
        raise error(path, f"must be > 0, got {show(obj)}")
    if value < MIN_LENGTH_M:
        raise error(path, f"must be at least {MIN_LENGTH_M:g} m (a nanometre), got {show(obj)}")
    return _within(value, obj, path)


def string(obj: Any, path: str) -> str:
    if not isinstance(obj, str):
        raise error(path, f"expected a string, got {show(obj)}")
    return obj


def sequence(
    obj: Any, path: str, *, length: int | None = None, what: str = "items"
) -> Sequence[Any]:
    """Return a JSON array, optionally of exactly ``length`` items."""
    if not isinstance(obj, list | tuple) or (length is not None and len(obj) != length):
        count = "a list" if length is None else f"a list of {length} {what}"
        raise error(path, f"expected {count}, got {show(obj)}")
    return obj


def pair(obj: Any, path: str, item: Callable[[Any, str], float]) -> tuple[float, float]:
    raw = sequence(obj, path, length=2, what="numbers")
    return (item(raw[0], f"{path}[0]"), item(raw[1], f"{path}[1]"))


def point(obj: Any, path: str) -> tuple[float, float]:
    """Return an ``[x, y]`` point [m], each coordinate within :data:`MAX_LENGTH_M`."""
    return pair(obj, path, coordinate)
