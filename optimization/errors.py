"""Exceptions of the optimisation stage."""

from __future__ import annotations

from tpp.errors import TppError

__all__ = ["CertificationError"]


class CertificationError(TppError):
    """No trajectory could be certified: every repair and every fallback failed.

    The message names the last failing check and its slack.
    """
