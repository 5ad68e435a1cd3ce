"""Topological path planning (TPP, TPP*) and PRM on occupancy grids, for the SCARA's tool point in
the plane (version 1) and for the whole arm in configuration space (version 2).

>>> from tpp import load_scenario, plan
>>> result = plan(load_scenario("scenario.json"), method="tpp", alpha=4.0)  # doctest: +SKIP
>>> result.points, result.length  # doctest: +SKIP

Subpackages, lowest first: :mod:`tpp.problem` (the problem's values and file formats),
:mod:`tpp.core` (the grid, roadmaps, graph, waypoints, bridge cells, homotopy classes and
alternatives that every planning space shares), :mod:`tpp.plane` (the tool point's space) and
:mod:`tpp.cspace` (the whole arm's), then :mod:`tpp.load` and :mod:`tpp.planning` (reading any
scenario, planning any problem) and :mod:`tpp.generate` (random scenarios).
"""

from tpp.core.plan import Candidate, Method, PlanResult, PlanStatus, PrmFailedError, Waypoints
from tpp.core.roadmap import roadmap_networkx, skeleton_roadmap, tpp_roadmap
from tpp.core.space import FreeSpace
from tpp.cspace.planner import ArmPlan
from tpp.errors import NoPathError, ScenarioError, TppError
from tpp.generate.plane import random_scenario, random_scenarios
from tpp.load import dump_scenario, load_scenario, parse_scenario
from tpp.metrics import path_metrics
from tpp.plane.free import why_not_free
from tpp.plane.planner import DEFAULT_ALPHA
from tpp.plane.space import free_space
from tpp.planning import default_alpha, plan, plan_path
from tpp.problem.cycle import Cycle, CycleScenario, Leg, Station
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.scene import Scene

__all__ = [
    "DEFAULT_ALPHA",
    "ArmPlan",
    "Candidate",
    "Cycle",
    "CycleScenario",
    "FreeSpace",
    "Leg",
    "Method",
    "NoPathError",
    "PlanResult",
    "PlanStatus",
    "PrmFailedError",
    "Scenario",
    "Scenario3D",
    "ScenarioError",
    "Scene",
    "Station",
    "TppError",
    "Waypoints",
    "default_alpha",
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
