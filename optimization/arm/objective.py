"""The fastest certified motion of the whole arm (``--objective time``, version 2).

The planner's choice ranks motions by an estimate (:mod:`tpp.cspace.estimate`: rest to rest on
every straight segment, torque ignored); the certified motion can rank them otherwise. With
``plan(scenario, alternatives=k)`` the planner returns up to ``k`` motions in distinct arm
classes (:mod:`tpp.cspace.classes`: the tool tip's class around the solids taller than the
traverse, and the elbow branches at start and goal; each at its best traverse height), the
default motion first. :func:`fastest_arm_motion`

1. refines the default motion (the one ``--objective length`` returns) with the full pipeline
   (:func:`optimization.arm.pipeline.optimize_arm`);
2. refines the ``refine`` others with the smallest estimates, leaving out those whose estimate
   is more than ``MAX_ESTIMATE_RATIO`` times the default's;
3. returns the fastest certified one. The default is always refined, so the result is never
   slower than ``--objective length``; ties go to the default.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from optimization.arm.pipeline import optimize_arm
from optimization.core.outcome import Outcome
from optimization.errors import CertificationError
from scara import Scara
from tpp.core.plan import Candidate
from tpp.cspace.classes import ArmClassPath
from tpp.cspace.planner import ArmPlan
from tpp.problem.scenario3d import Scenario3D

__all__ = ["DEFAULT_REFINE", "MAX_ESTIMATE_RATIO", "FastestArm", "fastest_arm_motion"]

#: Motions refined besides the default one.
DEFAULT_REFINE = 2
#: Motions estimated at more than this many times the default's are not refined: on the
#: generated scenes the certified time of a motion was within this factor of its estimate's
#: rank (``scara-tpp bench classes``, its version-2 part).
MAX_ESTIMATE_RATIO = 1.5


@dataclass(frozen=True)
class FastestArm:
    """What :func:`fastest_arm_motion` returns: the motion, and every candidate it weighed."""

    optimized: Outcome
    planned: ArmPlan  # the planner's result with the chosen motion as its path
    candidates: tuple[Candidate, ...]

    @property
    def chosen(self) -> Candidate:
        return next(c for c in self.candidates if c.chosen)


def _candidate(path: ArmClassPath, *, default: bool) -> Candidate:
    return Candidate(
        path.estimated_s,
        elbows=path.elbows,
        length=path.length,
        tip_z_m=path.tip_z_m,
        path=path,
        default=default,
    )


def fastest_arm_motion(
    scenario: Scenario3D,
    planned: ArmPlan,
    *,
    robot: Scara | None = None,
    refine: int = DEFAULT_REFINE,
    dt_s: float = 0.01,
) -> FastestArm:
    """Return the fastest certified motion over ``planned.alternatives`` (module docstring).

    Raises
    ------
    ValueError
        If ``planned`` holds no alternatives.
    CertificationError
        If not even the default motion certifies (as ``optimize_arm`` would).
    """
    if not planned.alternatives:
        raise ValueError("planned has no alternatives: plan with alternatives=k (k >= 1)")
    robot = robot if robot is not None else Scara()
    paths = [p for p in planned.alternatives if isinstance(p, ArmClassPath)]
    default = paths[0]
    pool = [_candidate(p, default=i == 0) for i, p in enumerate(paths)]
    runs = {0: optimize_arm(scenario, planned, robot=robot, dt_s=dt_s)}
    order = sorted(
        (
            i
            for i in range(1, len(paths))
            if paths[i].estimated_s <= MAX_ESTIMATE_RATIO * default.estimated_s
        ),
        key=lambda i: (paths[i].estimated_s, i),
    )
    for i in order[:refine]:
        try:
            runs[i] = optimize_arm(scenario, planned.with_class(paths[i]), robot=robot, dt_s=dt_s)
        except CertificationError:
            continue
    best = min(runs, key=lambda i: (runs[i].duration_s, i))
    candidates = tuple(
        dataclasses.replace(
            c, certified_s=runs[i].duration_s if i in runs else None, chosen=i == best
        )
        for i, c in enumerate(pool)
    )
    return FastestArm(runs[best], planned.with_class(paths[best]), candidates)
