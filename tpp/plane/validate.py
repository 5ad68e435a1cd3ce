"""The checks of a version-1 scenario that need the geometry: start and goal free, each on the
elbow branch the file fixes, and apart (``docs/formats.md``). :func:`tpp.load.parse_scenario`
runs them after the file's keys and values are read (:mod:`tpp.problem.scenario_file`).
"""

from __future__ import annotations

import math

from scara.kinematics import reachable
from scara.robot import Scara
from tpp.plane.free import FreeChecker
from tpp.problem.fields import error, fmt_point
from tpp.problem.scenario import Scenario
from tpp.tolerances import SAME_POINT_TOL_M

__all__ = ["check_scenario"]


def _on_branch(robot: Scara, point: tuple[float, float], elbow: int) -> bool:
    """Whether ``point`` is reachable on one elbow branch; a point within the hard-limit tolerance
    outside the reach annulus counts as on it (as for "free")."""
    r = math.hypot(*point)
    scale = min(max(r, robot.r_min_m), robot.r_max_m) / r if r > 0.0 else 1.0
    return bool(reachable(robot, (point[0] * scale, point[1] * scale), elbow=elbow))


def check_scenario(scenario: Scenario, robot: Scara) -> None:
    """Check that start and goal are free, on their fixed elbow branches, and apart.

    Raises
    ------
    ScenarioError
        Naming ``start``, ``goal`` or the elbow field, and why (the nearest obstacle, the map,
        the workspace).
    """
    checker = FreeChecker.from_scenario(scenario, robot)
    elbows = {"start": scenario.start_elbow, "goal": scenario.goal_elbow}
    for label, where in (("start", scenario.start), ("goal", scenario.goal)):
        reason = checker.why_not_free(where)
        if reason is not None:
            raise error(label, reason)
        branch = elbows[label]
        if branch is not None and not _on_branch(robot, where, branch):
            raise error(
                f"{label}_elbow",
                f"{fmt_point(where)} is not reachable with theta2 of sign {branch:+d} (joint "
                "limits)",
            )
    start, goal = scenario.start, scenario.goal
    if math.hypot(goal[0] - start[0], goal[1] - start[1]) <= SAME_POINT_TOL_M:
        raise error("goal", f"{fmt_point(goal)} is equal to start {fmt_point(start)}")
