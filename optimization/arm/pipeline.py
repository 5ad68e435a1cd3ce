"""From a planned motion of the whole arm to a certified three-joint trajectory.

``optimize_arm(scenario, plan)`` builds the slow, always-free motion first and then tries to
beat it; it returns the fastest motion that its certificate
(:func:`optimization.arm.checks.arm_certificate`) accepts:

1. **the polyline** (``polyline_toppra``): the planner's joint-space waypoints followed exactly,
   from rest to rest on each straight segment, each timed by smoothed toppra and rescaled to its
   binding limit (:func:`optimization.core.timing.time_line`): free by construction (every
   segment was proven free by the planner), but it stops at every vertex;
2. **KTO seeded by the blended polyline** (``kto_sampled``,
   :func:`optimization.arm.refine.refine_sampled`): the polyline with its corners blended inside
   proven-free boxes and timed by toppra as one path (:mod:`optimization.arm.blend`), refined by
   Drake's ``KinematicTrajectoryOptimization`` under every rate bound, with the arm in a box
   proven free at 60 sampled times; between them the certificate's clearance bounds decide;
3. **KTO in the box corridor** (``kto``, :func:`optimization.arm.refine.refine_in_boxes`): every
   control point inside a chain of joint-space boxes proven free
   (:mod:`optimization.arm.boxes`), so the B-spline's convex-hull property keeps the whole arm
   free at every instant; tried when the second gives nothing certified (it is rarely faster:
   its boxes keep away from the margin and the jerk bound binds along them);
4. **the blended polyline itself** (``blended``, status ``fallback_toppra``: toppra, no KTO),
   rescaled uniformly to its binding limit (jerk, mostly); tried after the second gives nothing
   certified, before the third.

A pick-and-place leg (``keep_m``: the vertical depart and approach, :mod:`optimization.cycle`)
keeps them in every route: the blend leaves the kept lengths unblended (a corner with no room
for a blend beyond them is a stop: the seed is a chain of a straight vertical move and the
blended rest), KTO pins joints 1-2 there, the box corridor is not tried, and the certificate
checks the plan-view position.

A motion that fails its certificate is never returned; when none passes,
:class:`~optimization.errors.CertificationError` is raised.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from optimization.arm.checks import arm_certificate
from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.core.outcome import Clock, Outcome, Route, SolverInfo, Status
from optimization.core.timing import polyline_motion, rescale
from optimization.errors import CertificationError
from scara import Scara
from tpp.cspace.checker import ArmChecker, prisms_of
from tpp.cspace.planner import ArmPlan
from tpp.problem.scenario3d import Scenario3D

__all__ = ["optimize_arm", "split_seed"]

Array = NDArray[np.float64]
#: A kept vertical length this close to its segment's length leaves no room to blend [m].
_NO_ROOM_M = 1e-5


def optimize_arm(
    scenario: Scenario3D,
    plan: ArmPlan,
    *,
    robot: Scara | None = None,
    dt_s: float = 0.01,
    certify_dt_s: float = 1e-3,
    max_iterations: int = 60,
    refine: bool = True,
    keep_m: tuple[float, float] | None = None,
) -> Outcome:
    """Turn ``plan`` into a certified rest-to-rest trajectory (module docstring); ``dt_s`` is
    the sampling step of the outcome's ``trajectory``.

    Raises
    ------
    CertificationError
        When no route gives a motion that passes its certificate.
    """
    robot = robot or Scara()
    limits = JointLimits.arm(robot, scenario.payload_kg)
    prisms = prisms_of(scenario)
    start, goal = plan.q[0], plan.q[-1]
    clock = Clock()
    notes: list[str] = []

    def check(motion: Motion) -> Certificate:
        with clock.stage("certify"):
            return arm_certificate(
                motion,
                scenario,
                robot=robot,
                limits=limits,
                start=start,
                goal=goal,
                dt_s=certify_dt_s,
                keep_m=keep_m,
                prisms=prisms,
            )

    def outcome(
        status: Status, route: Route, motion: Motion, cert: Certificate, solver: SolverInfo | None
    ) -> Outcome:
        return Outcome(
            status=status,
            route=route,
            motion=motion,
            limits=limits,
            certificate=cert,
            robot=robot,
            solver=solver,
            times=clock.times(),
            notes=tuple(notes),
            dt_s=dt_s,
        )

    with clock.stage("parameterize"):
        slow = polyline_motion(robot, limits, plan.q)
    slow_cert = check(slow)
    best = None
    if refine:
        with clock.stage("optimize"):
            bar = slow.duration_s if slow_cert.ok else math.inf
            best = _refined(
                scenario, plan, robot, limits, check, notes, bar, keep_m, max_iterations
            )
    if best is not None:
        route, motion, cert, solver = best
        status = Status.FALLBACK_TOPPRA if route is Route.BLENDED else Status.OPTIMIZED
        return outcome(status, route, motion, cert, solver)
    if slow_cert.ok:
        return outcome(Status.FALLBACK_TOPPRA, Route.POLYLINE_TOPPRA, slow, slow_cert, None)
    notes.append("polyline: " + "; ".join(slow_cert.failures))
    raise CertificationError("no trajectory could be certified: " + "; ".join(notes))


Best = tuple[Route, Motion, Certificate, SolverInfo | None]


def _refined(
    scenario: Scenario3D,
    plan: ArmPlan,
    robot: Scara,
    limits: JointLimits,
    check: Callable[[Motion], Certificate],
    notes: list[str],
    bar_s: float,
    keep_m: tuple[float, float] | None,
    max_iterations: int,
) -> Best | None:
    """Routes 2 to 4 (module docstring) in order, until one gives a certified motion faster than
    ``bar_s`` (the polyline's, or ``inf``): its route, motion, certificate and solver; None when
    none does (``notes`` say why)."""
    from optimization.arm.blend import blended_seed
    from optimization.arm.refine import ArmRefined, refine_in_boxes, refine_sampled

    checker = ArmChecker.from_scenario(scenario, robot, 0.0)
    kept = keep_m or (0.0, 0.0)
    seed = blended_seed(checker, robot, limits, plan.q, keep_m=kept)
    if seed is None and keep_m is not None:
        seed = split_seed(checker, robot, limits, plan.q, kept)
    runs: list[tuple[Route, Callable[[], ArmRefined]]] = []
    if seed is not None:
        blended = seed

        def sampled() -> ArmRefined:
            return refine_sampled(
                scenario,
                blended,
                robot=robot,
                limits=limits,
                max_iterations=max_iterations,
                keep_m=kept,
            )

        runs += [
            (Route.KTO_SAMPLED, sampled),
            (Route.BLENDED, lambda: ArmRefined(blended, "", None, 0)),
        ]
    if keep_m is None:

        def in_boxes() -> ArmRefined:
            return refine_in_boxes(
                scenario, plan, robot=robot, limits=limits, max_iterations=max_iterations
            )

        runs.append((Route.KTO, in_boxes))
    for route, attempt in runs:
        refined = attempt()
        if refined.motion is None:
            notes.append(f"{route.value}: {refined.message}")
            continue
        # KTO bounds the rates everywhere but the torques only at samples: rescale to the binding
        # limit (either way), then certify.
        fast = rescale(refined.motion, robot, limits)[0]
        cert = check(fast)
        if cert.ok and fast.duration_s < bar_s:
            return (route, fast, cert, refined.solver)
        notes.append(f"{route.value}: " + ("; ".join(cert.failures) or "slower than the polyline"))
    return None


def split_seed(
    checker: ArmChecker, robot: Scara, limits: JointLimits, q: Array, keep_m: tuple[float, float]
) -> Motion | None:
    """The blended seed of a leg whose first or last corner has no room for a blend beyond the
    kept vertical length: a stop there, the straight segment timed alone, the rest blended."""
    from optimization.arm.blend import blended_seed
    from optimization.core.motion import ChainMotion
    from optimization.core.timing import time_line

    lo, hi = 0, q.shape[0] - 1
    head: list[Motion] = []
    tail: list[Motion] = []
    if keep_m[0] > 0 and float(np.linalg.norm(q[1] - q[0])) - keep_m[0] <= _NO_ROOM_M:
        head, lo = [time_line(robot, limits, q[0], q[1])], 1
    if keep_m[1] > 0 and float(np.linalg.norm(q[-1] - q[-2])) - keep_m[1] <= _NO_ROOM_M:
        tail, hi = [time_line(robot, limits, q[-2], q[-1])], q.shape[0] - 2
    if (not head and not tail) or hi - lo < 1:
        return None
    middle = q[lo : hi + 1]
    inner = (0.0 if head else keep_m[0], 0.0 if tail else keep_m[1])
    body = (
        blended_seed(checker, robot, limits, middle, keep_m=inner)
        if middle.shape[0] > 2
        else time_line(robot, limits, middle[0], middle[1])
    )
    if body is None:
        return None
    return ChainMotion((*head, body, *tail))
