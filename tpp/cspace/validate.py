"""The checks of a version-2 scenario that need the obstacles (``docs/formats.md``, "Version
2" and "Pick-and-place cycles"): no solid touches the base column; start and goal, or every
station of a cycle and the tops of its depart and approach, are free configurations of the arm on
an allowed elbow branch; start and goal are apart. :func:`tpp.load.parse_scenario` runs them after
the file's keys and values are read (:mod:`tpp.problem.scenario3d_file`).
"""

from __future__ import annotations

import math

from scara import Scara, UnreachableError, ik
from scara.bodies import base_touches
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.problem.cycle import Cycle, CycleScenario
from tpp.problem.fields import error, fmt_point, join, show
from tpp.problem.scenario3d import Scenario3D
from tpp.tolerances import SAME_POINT_TOL_M

__all__ = ["check_cycle_free", "check_scenario3d", "end_reason"]


def check_scenario3d(scenario: Scenario3D, robot: Scara) -> None:
    """Check what a version-2 scenario needs of its obstacles (module docstring).

    Raises
    ------
    ScenarioError
        Naming the obstacle on the base column, the end or the station that is not free (with
        the body and the obstacle in the way), or the rise of a cycle that is not.
    """
    prisms = prisms_of(scenario)
    count = len(scenario.obstacles)
    for k, _ in base_touches(robot, list(prisms))[:1]:
        where = f"obstacles[{k}]" if k < count else "map_image"
        raise error(
            where,
            f"touches or overlaps the base column (radius {robot.bodies.base.radius_m:.6g} m "
            "about (0, 0))",
        )
    checker = ArmChecker.from_scenario(scenario, robot, 0.0, prisms=prisms)
    if isinstance(scenario, CycleScenario):
        check_cycle_free(
            scenario.cycle, checker, robot, path="cycle", first_elbow=scenario.start_elbow
        )
        return
    elbows = {"start": scenario.start_elbow, "goal": scenario.goal_elbow}
    for label, where3 in (("start", scenario.start), ("goal", scenario.goal)):
        reason = end_reason(checker, robot, where3, elbows[label])
        if reason is not None:
            raise error(label, reason)
    start, goal = scenario.start, scenario.goal
    if math.dist(start, goal) <= SAME_POINT_TOL_M:
        raise error("goal", f"{fmt_point(goal)} is equal to start {fmt_point(start)}")


def end_reason(
    checker: ArmChecker, robot: Scara, point: tuple[float, float, float], elbow: int | None
) -> str | None:
    """None when the arm can rest with its tool tip at ``point`` on an allowed branch (``elbow``,
    or either when None), else why not."""
    at = checker.at(float(robot.d3_of_z_tip(point[2])))
    reasons = []
    for branch in (1, -1) if elbow is None else (elbow,):
        try:
            q = ik(robot, point[:2], elbow=branch)
        except UnreachableError as exc:
            reasons.append(f"elbow {branch:+d}: {exc}")
            continue
        why = at.why_not_free(q)
        if why is None:
            return None
        reasons.append(f"elbow {branch:+d}: {why}")
    return f"{fmt_point(point)} is not a free configuration (" + "; ".join(reasons) + ")"


def check_cycle_free(
    cycle: Cycle,
    checker: ArmChecker,
    robot: Scara,
    *,
    path: str = "cycle",
    first_elbow: int | None = None,
) -> None:
    """Check that the arm can rest at every station and at the tops of its depart and approach.

    A station must be free on an allowed elbow branch (``first_elbow`` at the first station,
    either elsewhere), and its point raised by ``depart_m`` and by ``approach_m`` free on one of
    the branches that hold the station (the quill rises there without turning the arm). Raising
    the tip never brings the quill closer to a prism on the table (:mod:`tpp.cspace.checker`), so
    today the second test only guards against bodies for which that stops holding.

    Raises
    ------
    ScenarioError
        Naming the station's field (``cycle.stations[1].point: station "place": ...``), or the
        rise (``cycle.depart_m: ...``).
    """
    for i, station in enumerate(cycle.stations):
        elbow = first_elbow if i == 0 else None
        branches = (1, -1) if elbow is None else (elbow,)
        holds = [b for b in branches if end_reason(checker, robot, station.point, b) is None]
        if not holds:
            reason = end_reason(checker, robot, station.point, elbow)
            raise error(f"{path}.stations[{i}].point", f"station {show(station.id)}: {reason}")
        x, y, z = station.point
        for key, rise in (("depart_m", cycle.depart_m), ("approach_m", cycle.approach_m)):
            raised = (x, y, z + rise)
            if rise <= 0.0 or any(end_reason(checker, robot, raised, b) is None for b in holds):
                continue
            reason = end_reason(checker, robot, raised, holds[0] if len(holds) == 1 else None)
            raise error(
                join(path, key),
                f"station {show(station.id)}: the quill rises {rise:.6g} m there, but {reason}",
            )
