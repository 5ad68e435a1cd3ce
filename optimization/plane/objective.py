"""The fastest certified motion over homotopy classes and elbow branches (``--objective time``).

The shortest path is not the fastest motion: a SCARA's cost is time in joint space, and the
elbow branch (the sign of theta2) changes the joint motion completely. :func:`fastest_motion`
takes the planner's best paths in distinct classes (``plan(..., alternatives=k)``; those longer
than ``MAX_LENGTH_RATIO`` times the shortest are left out) and, for each, every elbow branch that
reaches the whole path (and that the scenario allows), and

1. estimates each candidate's duration cheaply with
:func:`optimization.plane.pipeline.seed_duration`
   (the corridor route timed by toppra, smoothed and rescaled: the motion the pipeline certifies
   as its fallback, so an estimate from above of what the pipeline returns);
2. refines with the full pipeline (:func:`optimization.plane.pipeline.optimize`) the candidate of
   ``--objective length`` (the default path on the elbow the pipeline picks for it) and the
   ``refine`` others with the smallest estimates;
3. returns the fastest certified one. The default candidate is always among the refined ones, so
   the result is never slower than ``--objective length``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass

import numpy as np

from optimization.core.outcome import Outcome
from optimization.plane.pipeline import optimize, seed_duration
from scara import Scara, UnreachableError, ik_path
from tpp.core.alternatives import ClassPath
from tpp.core.plan import Candidate, PlanResult
from tpp.core.waypoints import densify
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario
from tpp.tolerances import HARD_TOL_M

__all__ = ["Fastest", "Objective", "fastest_motion"]

#: Candidates refined besides the default one.
DEFAULT_REFINE = 2
#: Classes whose path is longer than this many times the shortest are not weighed: at the same
#: limits a path half as long again takes about half as long again, more than another class or
#: elbow saved anywhere on the 100 generated scenarios (at most about a fifth).
MAX_LENGTH_RATIO = 1.5
#: Spacing of the samples on which an elbow branch must reach the path [m].
_BRANCH_SAMPLE_M = 2e-3


class Objective(enum.StrEnum):
    """What ``scara-tpp plan`` minimises."""

    LENGTH = "length"  # the shortest path, then its certified trajectory (the default)
    TIME = "time"  # the fastest certified trajectory over classes and elbow branches


@dataclass(frozen=True)
class Fastest:
    """What :func:`fastest_motion` returns: the motion, and every candidate it weighed."""

    optimized: Outcome
    planned: PlanResult  # the planner's result with ``points`` the chosen path
    candidates: tuple[Candidate, ...]

    @property
    def chosen(self) -> Candidate:
        return next(c for c in self.candidates if c.chosen)


def _candidate(path: ClassPath, elbow: int, estimate: float, *, default: bool) -> Candidate:
    """The candidate of one class on one elbow branch (for the whole motion)."""
    return Candidate(
        estimate, elbows=(elbow, elbow), length=path.length, path=path, default=default
    )


def _branches(robot: Scara, points: np.ndarray, fixed: int | None) -> list[int]:
    """The elbow branches that reach the whole path (dense samples), within the scenario's."""
    dense = densify(np.asarray(points, dtype=float), _BRANCH_SAMPLE_M)
    out = []
    for elbow in (1, -1) if fixed is None else (fixed,):
        try:
            ik_path(robot, dense, elbow=elbow, reach_tol_m=HARD_TOL_M)
        except UnreachableError:
            continue
        out.append(elbow)
    return out


def _elbow_of(optimized: Outcome) -> int:
    assert optimized.trajectory is not None
    return 1 if float(np.median(optimized.trajectory.q[:, 1])) >= 0 else -1


def fastest_motion(
    scenario: Scenario,
    planned: PlanResult,
    *,
    robot: Scara | None = None,
    refine: int = DEFAULT_REFINE,
    dt_s: float = 0.01,
) -> Fastest:
    """Return the fastest certified motion over ``planned.alternatives`` x elbow branches.

    Parameters
    ----------
    scenario : Scenario
    planned : PlanResult
        From ``plan(scenario, alternatives=k)``: its ``alternatives`` are the classes weighed
        (at least one: the default path).
    robot : Scara, keyword-only
    refine : int, keyword-only
        Candidates refined besides the default one (module docstring).
    dt_s : float, keyword-only
        Sample period of the returned trajectory [s].

    Raises
    ------
    ValueError
        If ``planned`` holds no alternatives.
    CertificationError
        If not even the default candidate certifies (as ``optimize`` would).
    """
    if not planned.alternatives:
        raise ValueError("planned has no alternatives: plan with alternatives=k (k >= 1)")
    robot = robot if robot is not None else Scara()
    field = ObstacleField.from_scenario(scenario)
    paths = planned.alternatives
    default_run = optimize(scenario, paths[0].points, robot=robot, field=field, dt_s=dt_s)
    default_elbow = _elbow_of(default_run)
    pool: list[Candidate] = []
    shortest = min(p.length for p in paths)
    for index, path in enumerate(paths):
        if index > 0 and path.length > MAX_LENGTH_RATIO * shortest:
            continue
        for elbow in _branches(robot, path.points, scenario.elbow):
            is_default = index == 0 and elbow == default_elbow
            estimate = seed_duration(scenario, path.points, robot=robot, field=field, elbow=elbow)
            pool.append(_candidate(path, elbow, estimate, default=is_default))
    if not any(c.default for c in pool):  # the pipeline's branch for it: always weighed
        estimate = seed_duration(scenario, paths[0].points, robot=robot, field=field)
        pool.insert(0, _candidate(paths[0], default_elbow, estimate, default=True))
    order = sorted(
        (i for i, c in enumerate(pool) if not c.default and math.isfinite(c.estimated_s)),
        key=lambda i: (pool[i].estimated_s, i),
    )
    runs: dict[int, Outcome] = {}
    for i, c in enumerate(pool):
        if c.default:
            runs[i] = default_run
    for i in order[:refine]:
        c = pool[i]
        assert c.path is not None and c.elbows is not None
        got = optimize(
            scenario,
            c.path.points,
            robot=robot,
            field=field,
            dt_s=dt_s,
            elbow=c.elbows[0],
            raise_on_failure=False,
        )
        if got.ok:
            runs[i] = got
    best = min(runs, key=lambda i: (runs[i].duration_s, not pool[i].default, i))
    candidates = tuple(
        dataclasses.replace(
            c,
            certified_s=runs[i].duration_s if i in runs else None,
            chosen=i == best,
        )
        for i, c in enumerate(pool)
    )
    chosen = pool[best].path
    assert chosen is not None
    planned_chosen = dataclasses.replace(
        planned,
        points=chosen.points,
        length=chosen.length,
        raw_points=chosen.raw_points,
        alternatives=(chosen, *(p for p in paths if p is not chosen)),
    )
    return Fastest(runs[best], planned_chosen, candidates)
