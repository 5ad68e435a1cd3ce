"""The working state of one :func:`optimization.plane.pipeline.optimize` call: stage clocks, notes,
the solver's runs, and the certification of each candidate motion (with one more rescale when
only a rate limit failed)."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.core.samples import sample_trajectory
from optimization.core.timing import rescale
from optimization.plane.certify import Certificate, certify
from optimization.plane.corridor import Corridor
from optimization.plane.outcome import Optimized, OptimizeStatus, Route, SolverInfo, StageTimes
from optimization.plane.refine import RefineResult
from scara import Scara
from scara.drake_model import DrakeModel
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario

__all__ = ["Clock", "Run"]


class Clock:
    """Accumulates wall time per stage."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = {}
        self.start = time.perf_counter()

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.spent[name] = self.spent.get(name, 0.0) + time.perf_counter() - t0

    def times(self) -> StageTimes:
        return StageTimes(
            corridor=self.spent.get("corridor", 0.0),
            parameterize=self.spent.get("parameterize", 0.0),
            optimize=self.spent.get("optimize", 0.0),
            certify=self.spent.get("certify", 0.0),
            total=time.perf_counter() - self.start,
        )


@dataclass
class Run:
    """The working state of one :func:`optimize` call (not exposed)."""

    scenario: Scenario
    robot: Scara
    field: ObstacleField
    corridor: Corridor
    model: DrakeModel
    dt_s: float
    certify_dt_s: float
    max_duration_s: float
    clock: Clock
    elbow: int | None = None
    notes: list[str] = dataclasses.field(default_factory=list)
    solver_runs: list[RefineResult] = dataclasses.field(default_factory=list)
    reference_s: float = math.nan
    last_certificate: Certificate | None = None

    def certified(
        self, motion: Motion, *, with_corridor: bool, label: str
    ) -> tuple[Motion, Certificate] | None:
        """Certify ``motion`` (rescaling once more when only a rate limit failed).

        Returns the certified motion and its certificate, or None with a note saying why not.
        """
        for attempt in range(2):
            if not motion.duration_s <= self.max_duration_s:
                self.notes.append(f"{label}: duration {motion.duration_s:.4g} s > max_duration_s")
                return None
            with self.clock.stage("certify"):
                cert = certify(
                    motion,
                    self.scenario,
                    robot=self.robot,
                    field=self.field,
                    corridor=self.corridor if with_corridor else None,
                    dt_s=self.certify_dt_s,
                )
            if cert.ok:
                return motion, cert
            rate_only = set(cert.failed_checks) <= {"velocity", "acceleration", "jerk", "torque"}
            if attempt == 1 or not rate_only:
                break
            with self.clock.stage("parameterize"):
                motion, _ = rescale(
                    motion,
                    self.robot,
                    JointLimits.plane(self.robot),
                    fill=0.999,
                    allow_speed_up=False,
                )
        self.last_certificate = cert
        self.notes.append(f"{label} not certified: " + "; ".join(cert.failures))
        return None

    def solver_info(self) -> SolverInfo | None:
        if not self.solver_runs:
            return None
        last = self.solver_runs[-1]
        return SolverInfo(
            name=last.solver,
            status=last.solver_status,
            solve_time_s=float(sum(r.solve_time_s for r in self.solver_runs)),
            attempts=len(self.solver_runs),
            num_control_points=last.num_control_points,
            order=last.order,
        )

    def result(
        self, status: OptimizeStatus, got: tuple[Motion, Certificate] | None, route: Route | None
    ) -> Optimized:
        traj = None
        motion, cert = got if got is not None else (None, self.last_certificate)
        if motion is not None:
            traj = sample_trajectory(
                motion, self.robot, dt_s=self.dt_s, inverse_dynamics=self.model.inverse_dynamics
            )
        return Optimized(
            status=status,
            trajectory=traj,
            motion=motion,
            certificate=cert,
            corridor=self.corridor,
            solver=self.solver_info(),
            times=self.clock.times(),
            reference_duration_s=self.reference_s,
            route=route,
            detail="; ".join(self.notes),
            robot=self.robot,
        )
