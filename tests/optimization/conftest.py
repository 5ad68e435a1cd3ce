"""Fixtures of the optimisation tests."""

from __future__ import annotations

import logging

import pytest


@pytest.fixture(autouse=True, scope="session")
def _quiet_toppra() -> None:
    """toppra logs warnings on expected failures; the tests check statuses instead."""
    logging.getLogger("toppra").setLevel(logging.ERROR)
