"""The working state of one :func:`optimization.plane.pipeline.optimize` call: stage clocks, notes,
the solver's runs, and the certification of each candidate motion (with one more rescale when
only a rate limit failed)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.core.outcome import Clock, Outcome, Route, SolverInfo, Status
from optimization.core.timing import rescale
from optimization.plane.checks import plane_certificate
from optimization.plane.corridor import DiskCorridor
from optimization.plane.refine import RefineResult
from scara import Scara
from scara.drake_model import DrakeModel
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario

__all__ = ["Run"]


@dataclass
class Run:
    """The working state of one :func:`optimize` call (not exposed)."""

    scenario: Scenario
    robot: Scara
    field: ObstacleField
    corridor: DiskCorridor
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
                cert = plane_certificate(
                    motion,
                    self.scenario,
                    robot=self.robot,
                    field=self.field,
                    corridor=self.corridor if with_corridor else None,
                    dt_s=self.certify_dt_s,
                )
            if cert.ok:
                return motion, cert
            rate_only = set(cert.failed_checks) <= {"velocity", "acceleration", "jerk", "effort"}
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
        self, status: Status, got: tuple[Motion, Certificate] | None, route: Route | None
    ) -> Outcome:
        motion, cert = got if got is not None else (None, self.last_certificate)
        return Outcome(
            status=status,
            route=route,
            motion=motion,
            limits=JointLimits.plane(self.robot),
            certificate=cert,
            robot=self.robot,
            solver=self.solver_info(),
            times=self.clock.times(),
            notes=tuple(self.notes),
            reference_duration_s=self.reference_s,
            corridor=self.corridor,
            dt_s=self.dt_s,
            sample_efforts=self.model.inverse_dynamics,
        )
