"""The peers the benchmark measures us against, each optional (``pip install 'scara-tpp[peers]'``).

- OMPL 2 (PyPI ``ompl``): BIT*, RRT*, PRM* and RRTConnect (+ ``PathSimplifier.simplifyMax``) in
  the map rectangle, with *this toolkit's* exact tests as OMPL's state validity checker
  (``FreeChecker.points_free``) and motion validator (``FreeChecker.segments_free``), the path
  length objective, a wall-time budget and a seed. OMPL's random generator is process-global, so
  runs are serialised per process (a lock) and seeded just before each one; wall-time budgets make
  the result depend on the machine's speed anyway, so OMPL's rows are exempt from the
  rerun-identical rule.
- ruckig (PyPI ``ruckig``): the time-optimal jerk-limited rest-to-rest motion of each joint on its
  own, between the same joint positions, under the same velocity, acceleration and jerk limits,
  without obstacles, torque or the other joint; its duration bounds that of *any* rest-to-rest
  motion between those positions from below (:func:`rest_to_rest_bound`).

The optional modules are imported inside the functions (``importlib``), never at module import.
"""

from __future__ import annotations

import enum
import importlib
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.app.bench.config import OMPL_PLANNERS, Task
from optimization.app.bench.results import Row, row
from scara import Scara
from tpp.plane.free import FreeChecker
from tpp.problem.scenario import Scenario

__all__ = [
    "PEERS_EXTRA",
    "OmplResult",
    "OmplStatus",
    "bound_function",
    "missing_peers",
    "ompl_rows",
    "rest_to_rest_bound",
    "solve_ompl",
]

#: What to install for the peers.
PEERS_EXTRA = "pip install 'scara-tpp[peers]'"
#: OMPL's class per planner name of ``results.csv``.
_OMPL_CLASSES = {
    "bitstar": "BITstar",
    "rrtstar": "RRTstar",
    "prmstar": "PRMstar",
    "rrtconnect": "RRTConnect",
}
_SIMPLIFIED = frozenset({"rrtconnect"})
#: OMPL's generator is one per process: one run at a time in a process.
_OMPL_LOCK = threading.Lock()


def _module(name: str) -> ModuleType:
    return importlib.import_module(name)


def missing_peers() -> dict[str, str]:
    """The peers that cannot run here, each with the reason (empty when all can)."""
    out = {}
    for peer, module in (("ompl", "ompl.geometric"), ("ruckig", "ruckig")):
        try:
            _module(module)
        except ImportError as exc:
            out[peer] = f"{module.split('.')[0]} is not installed or broken ({exc}); {PEERS_EXTRA}"
    return out


class OmplStatus(enum.StrEnum):
    """The outcome of one OMPL run."""

    SOLVED = "solved"  # an exact solution, free by this toolkit's segment test
    FAILED = "failed"  # no exact solution within the budget
    INVALID = "invalid"  # a solution that this toolkit's test refuses (never seen)


@dataclass(frozen=True)
class OmplResult:
    """One OMPL run.

    Attributes
    ----------
    status : OmplStatus
    points : (N, 2) ndarray
        The path [m] (after simplification for RRTConnect); empty when FAILED.
    length_m : float
        ``inf`` when FAILED.
    wall_time_s : float
        Set-up, solve and simplification [s].
    """

    status: OmplStatus
    points: NDArray[np.float64]
    length_m: float
    wall_time_s: float


def solve_ompl(
    scenario: Scenario,
    planner: str,
    *,
    budget_s: float,
    seed: int,
    checker: FreeChecker | None = None,
    robot: Scara | None = None,
) -> OmplResult:
    """Plan from start to goal with an OMPL planner and this toolkit's exact free-space tests.

    Parameters
    ----------
    scenario : Scenario
    planner : {"bitstar", "rrtstar", "prmstar", "rrtconnect"}
    budget_s : float, keyword-only
        Wall-time budget of the solve [s] (the asymptotically optimal planners use all of it;
        RRTConnect stops at its first solution and is then simplified).
    seed : int, keyword-only
        ``ompl.util.RNG.setSeed`` value, >= 1.
    checker : FreeChecker, keyword-only
        Default ``FreeChecker.from_scenario(scenario, robot)``.

    Raises
    ------
    ImportError
        If OMPL is not installed.
    ValueError
        For an unknown planner or a seed < 1 (OMPL ignores 0).
    """
    if planner not in _OMPL_CLASSES:
        raise ValueError(f"planner must be one of {', '.join(_OMPL_CLASSES)}, got {planner!r}")
    if seed < 1:
        raise ValueError(f"seed must be >= 1 (OMPL ignores 0), got {seed!r}")
    ob, og, ou = (_module(f"ompl.{m}") for m in ("base", "geometric", "util"))
    checker = checker or FreeChecker.from_scenario(scenario, robot or Scara())
    with _OMPL_LOCK:
        ou.setLogLevel(ou.LOG_NONE)
        ou.RNG.setSeed(int(seed))
        t0 = time.perf_counter()
        points, exact = _solve(ob, og, scenario, checker, planner, budget_s)
        wall = time.perf_counter() - t0
    if not exact:
        return OmplResult(OmplStatus.FAILED, np.zeros((0, 2)), math.inf, wall)
    status = OmplStatus.SOLVED if checker.polyline_free(points) else OmplStatus.INVALID
    length = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    return OmplResult(status, points, length, wall)


def _solve(
    ob: Any, og: Any, scenario: Scenario, checker: FreeChecker, planner: str, budget_s: float
) -> tuple[NDArray[np.float64], bool]:
    """One OMPL solve; returns the path's points and whether the solution is exact.

    Every OMPL object is local, so all of them are freed on return (nanobind reports objects
    still alive at interpreter exit as leaks).
    """

    class SegmentValidator(ob.MotionValidator):
        """OMPL's motion check as this toolkit's exact segment test."""

        def checkMotion(self, s1: Any, s2: Any) -> bool:
            a = np.array([[s1[0], s1[1]]])
            b = np.array([[s2[0], s2[1]]])
            return bool(checker.segments_free(a, b)[0])

    def state_valid(state: Any) -> bool:
        return bool(checker.points_free(np.array([state[0], state[1]])))

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    (x0, y0), (w, h) = scenario.map.origin, scenario.map.size
    for axis, (lo, size) in enumerate(((x0, w), (y0, h))):
        bounds.setLow(axis, float(lo))
        bounds.setHigh(axis, float(lo + size))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(state_valid)
    validator = SegmentValidator(si)
    si.setMotionValidator(validator)
    si.setup()
    start, goal = si.allocState(), si.allocState()
    for state, xy in ((start, scenario.start), (goal, scenario.goal)):
        state[0], state[1] = float(xy[0]), float(xy[1])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    solver = getattr(og, _OMPL_CLASSES[planner])(si)
    solver.setProblemDefinition(pdef)
    solver.setup()
    solver.solve(float(budget_s))
    if not pdef.hasExactSolution():
        return np.zeros((0, 2)), False
    path = pdef.getSolutionPath()
    if planner in _SIMPLIFIED:
        og.PathSimplifier(si).simplifyMax(path)
    states = [path.getState(i) for i in range(path.getStateCount())]
    return np.array([[s[0], s[1]] for s in states], dtype=float), True


def rest_to_rest_bound(q_start: ArrayLike, q_goal: ArrayLike, robot: Scara | None = None) -> float:
    """A strict lower bound on the duration of any rest-to-rest motion from ``q_start`` to
    ``q_goal`` under the arm's velocity, acceleration and jerk limits [s].

    Each joint must itself move from rest to rest; ruckig gives each joint's time-optimal
    jerk-limited duration (``Trajectory.independent_min_durations``), and the largest of them
    bounds any motion that obeys the limits, whatever its path, obstacles or torques.

    Parameters
    ----------
    q_start, q_goal : (2,) array_like
        Joint positions [rad].
    robot : Scara, optional
        The limits ``velocity``, ``acceleration``, ``jerk`` [rad/s, rad/s^2, rad/s^3].

    Raises
    ------
    ImportError
        If ruckig is not installed.
    RuntimeError
        If ruckig reports an error for the input.
    """
    ruckig = _module("ruckig")
    robot = robot or Scara()
    start = [float(v) for v in np.asarray(q_start, dtype=float).reshape(-1)]
    goal = [float(v) for v in np.asarray(q_goal, dtype=float).reshape(-1)]
    dofs = len(start)
    inp = ruckig.InputParameter(dofs)
    inp.current_position, inp.target_position = start, goal
    inp.current_velocity = inp.current_acceleration = [0.0] * dofs
    inp.target_velocity = inp.target_acceleration = [0.0] * dofs
    inp.max_velocity = list(robot.velocity[:dofs])
    inp.max_acceleration = list(robot.acceleration[:dofs])
    inp.max_jerk = list(robot.jerk[:dofs])
    trajectory = ruckig.Trajectory(dofs)
    result = ruckig.Ruckig(dofs).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"ruckig failed from {start} to {goal} rad: {result}")
    return float(max(trajectory.independent_min_durations))


Bound = Callable[[Sequence[float], Sequence[float]], float]


def bound_function(robot: Scara | None = None) -> Bound | None:
    """``(q_start, q_goal) -> bound [s]`` when ruckig is installed, else None."""
    if "ruckig" in missing_peers():
        return None
    arm = robot or Scara()

    def bound(q_start: Sequence[float], q_goal: Sequence[float]) -> float:
        return rest_to_rest_bound(q_start, q_goal, arm)

    return bound


def ompl_rows(task: Task) -> list[Row]:
    """Every OMPL planner, budget and seed on the task's scenario (``results.csv`` rows).

    The OMPL seed of run ``k`` on scenario ``i`` is ``1 + 1000 i + k`` (``seed`` column: ``k``).
    """
    scenario, config = task.scenario, task.config
    checker = FreeChecker.from_scenario(scenario, Scara())
    rows = []
    for planner in OMPL_PLANNERS:
        for budget in config.ompl_budgets_s:
            for k in range(config.ompl_seeds):
                res = solve_ompl(
                    scenario,
                    planner,
                    budget_s=budget,
                    seed=1 + 1000 * task.index + k,
                    checker=checker,
                )
                solved = res.status is OmplStatus.SOLVED
                rows.append(
                    row(
                        task.key,
                        scenario.name,
                        "ompl",
                        planner,
                        budget_s=budget,
                        seed=k,
                        status=res.status.value,
                        length_m=res.length_m if solved else None,
                        points=int(res.points.shape[0]) if solved else None,
                        wall_time_s=res.wall_time_s,
                    )
                )
    return rows
