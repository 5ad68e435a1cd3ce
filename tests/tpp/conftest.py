"""Fixtures of the planner tests."""

import pytest

from tpp import Scenario, random_scenarios


@pytest.fixture(scope="session")
def generated() -> list[Scenario]:
    """200 generated scenarios (seed 7), made on first use and shared by the session."""
    return random_scenarios(200, 7)
