"""Fixtures of the optimisation tests."""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import pytest

from tests.optimization.cases import named_case
from tpp.problem.scenario import Scenario


@pytest.fixture(autouse=True, scope="session")
def _quiet_toppra() -> None:
    """toppra logs warnings on expected failures; the tests check statuses instead."""
    logging.getLogger("toppra").setLevel(logging.ERROR)


@pytest.fixture(scope="session")
def case() -> Callable[[str], tuple[Scenario, np.ndarray]]:
    """(scenario, path) by name (:func:`tests.optimization.cases.named_case`), built on first use
    and shared by the whole session; collection builds nothing."""
    return named_case
