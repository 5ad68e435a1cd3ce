"""The toolkit's exceptions. One base class; input errors are also ``ValueError``."""

from __future__ import annotations

__all__ = ["NoPathError", "ScenarioError", "TppError"]


class TppError(Exception):
    """Base class of every error scara-tpp raises on purpose."""


class ScenarioError(TppError, ValueError):
    """A scenario file or object that breaks the format; the message names the field."""


class NoPathError(TppError):
    """Start and goal are not connected in the free space (not a ``ValueError``)."""
