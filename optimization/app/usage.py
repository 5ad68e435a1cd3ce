"""What every ``scara-tpp`` command shares: exit codes, the usage error, checks of options."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from tpp.problem.files import not_regular

__all__ = [
    "EXIT_FAILED",
    "EXIT_NO_PATH",
    "EXIT_OK",
    "EXIT_USAGE",
    "Parser",
    "UsageError",
    "check_writable",
    "finite",
    "sides",
]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_NO_PATH = 0, 1, 2, 3


class UsageError(Exception):
    """A user mistake on the command line (exit 2)."""


class Parser(argparse.ArgumentParser):
    """argparse that reports a mistake as one ``error:`` line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def finite(
    kind: type, *, low: float | None = None, strict: bool = False, high: float | None = None
) -> Any:
    """An argparse type: a finite ``kind`` (int or float), at least (above) ``low`` and at most
    ``high`` (a limit a user would accept: beyond it a run takes minutes or gigabytes)."""

    def convert(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {kind.__name__}, got {text!r}") from None
        if isinstance(value, float) and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if low is not None and (value <= low if strict else value < low):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low}, got {text}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"must be <= {high:g}, got {text}")
        return value

    return convert


def check_writable(option: str, target: str | None) -> Path | None:
    """The path of an output option, refused (naming the option) when it cannot be written."""
    if target is None:
        return None
    path = Path(target)
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise UsageError(f"{option}: {target} is a directory")
    refusal = not_regular(path)
    if refusal is not None:
        raise UsageError(f"{option}: cannot write {target}: {refusal}")
    if not parent.is_dir():
        raise UsageError(f"{option}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise UsageError(f"{option}: directory {str(parent)!r} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"{option}: {target} is not writable")
    return path


def sides(items: Sequence[str]) -> dict[str, str]:
    """``--pass ID:SIDE`` options as ``{id: side}``."""
    out: dict[str, str] = {}
    for item in items:
        ident, sep, side = item.rpartition(":")
        side = side.strip().lower()
        if not sep or not ident or side not in ("left", "right"):
            raise UsageError(f"--pass: expected ID:left or ID:right, got {item!r}")
        if out.setdefault(ident, side) != side:
            raise UsageError(f"--pass: {ident} given on both sides")
    return out
