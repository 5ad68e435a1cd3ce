"""Topological path planning (TPP, TPP*) and PRM on occupancy grids for the SCARA's tool point.

>>> from tpp import load_scenario, plan
>>> result = plan(load_scenario("scenario.json"), method="tpp", alpha=4.0)  # doctest: +SKIP
>>> result.points, result.length  # doctest: +SKIP
"""

from tpp.errors import NoPathError, ScenarioError, TppError
from tpp.free import why_not_free
from tpp.freespace import FreeSpace, free_space
from tpp.generate import random_scenario, random_scenarios
from tpp.metrics import path_metrics
from tpp.planner import (
    DEFAULT_ALPHA,
    Method,
    PlanResult,
    PlanStatus,
    PrmFailedError,
    Waypoints,
    plan,
    plan_path,
)
from tpp.roadmap import roadmap_networkx, skeleton_roadmap, tpp_roadmap
from tpp.scenario import Scenario
from tpp.scenario_file import dump_scenario, load_scenario, parse_scenario

__all__ = [
    "DEFAULT_ALPHA",
    "FreeSpace",
    "Method",
    "NoPathError",
    "PlanResult",
    "PlanStatus",
    "PrmFailedError",
    "Scenario",
    "ScenarioError",
    "TppError",
    "Waypoints",
    "dump_scenario",
    "free_space",
    "load_scenario",
    "parse_scenario",
    "path_metrics",
    "plan",
    "plan_path",
    "random_scenario",
    "random_scenarios",
    "roadmap_networkx",
    "skeleton_roadmap",
    "tpp_roadmap",
    "why_not_free",
]
