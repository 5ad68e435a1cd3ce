"""``scara-tpp plan`` for a version-2 scenario: the whole arm in 3-D.

:func:`plan_arm_command` is what :mod:`optimization.app.cli` runs when the scenario file says
``"version": 2``: the configuration-space planner (:mod:`tpp.cspace.planner`), then, unless
``--no-optimize``, the three-joint trajectory (:mod:`optimization.arm.pipeline`), written as a
version-2 result (:mod:`optimization.result.arm`) and, with ``--html``, its report
(:mod:`optimization.app.report.arm`). The options that only mean something in the
plane (homotopy classes, ``--objective time``, other ``--waypoints``) are refused by name.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from optimization.arm.pipeline import optimize_arm
from optimization.cycle.thermal import ThermalError
from optimization.result import dumps_result, result_document
from scara import Scara
from tpp.core.plan import PlanStatus
from tpp.cspace.planner import DEFAULT_ALPHA_3D, plan_arm_path
from tpp.errors import NoPathError
from tpp.problem.cycle import CycleScenario
from tpp.problem.files import write_atomic
from tpp.problem.scenario3d import Scenario3D

__all__ = ["plan_arm_command"]


class OptionError(ValueError):
    """An option that a version-2 plan does not take (the caller turns it into exit 2)."""


def _refuse(args: argparse.Namespace) -> None:
    given = {
        "--alternatives": args.alternatives is not None,
        "--class": args.klass is not None,
        "--pass": bool(args.passes),
        "--objective": args.objective != "length",
        "--waypoints": args.waypoints != "shortcut",
    }
    for option, used in given.items():
        if used:
            raise OptionError(f"{option}: not available for version-2 scenarios (the whole arm)")


def plan_arm_command(
    args: argparse.Namespace,
    scenario: Scenario3D,
    out: Path | None,
    html: Path | None,
    t_start: float,
) -> int:
    """Plan (and time) ``scenario``, write the result; return the exit status 0.

    Raises
    ------
    OptionError
        For an option that does not apply (exit 2).
    NoPathError
        When the arm's free space does not join start and goal (exit 3).
    CertificationError
        When no trajectory passes its certificate (exit 1).
    """
    _refuse(args)
    if isinstance(scenario, CycleScenario):
        return _plan_cycle_command(args, scenario, out, html, t_start)
    if args.thermal != "report":
        raise OptionError("--thermal: only for scenarios with a cycle")
    robot = Scara()
    alpha = DEFAULT_ALPHA_3D if args.alpha is None else args.alpha
    result = plan_arm_path(scenario, args.method, alpha=alpha, seed=args.seed, robot=robot)
    if result.status is not PlanStatus.OK:
        raise NoPathError(result.message)
    t_plan = time.perf_counter() - t_start
    optimized = None if args.no_optimize else optimize_arm(scenario, result, robot=robot)
    doc = result_document(
        result,
        robot=robot,
        optimized=optimized,
        dt_s=args.dt,
        plan_s=t_plan,
        total_s=time.perf_counter() - t_start,
    )
    text = dumps_result(doc)
    # Both files only once everything is computed; each is replaced atomically.
    if html is not None:
        from optimization.app.report.arm import write_arm_report

        write_arm_report(scenario, result, optimized, robot, html, doc)
    if out is not None:
        write_atomic(out, text)
    if not args.quiet:
        line = (
            f"{args.method} (arm): {result.points.shape[0]} points, {result.length:.4f} m, "
            f"traverse at z = {result.tip_z_m:.3f} m, elbows {result.elbows[0]:+d}/"
            f"{result.elbows[1]:+d}, planned in {result.compute_time_s * 1e3:.1f} ms"
        )
        if optimized is not None:
            clear = ", ".join(
                f"{k} {v * 1e3:.1f} mm"
                for k, v in (
                    optimized.certificate.group("clearance_m") if optimized.certificate else {}
                ).items()
            )
            line += (
                f"; trajectory {optimized.duration_s:.3f} s [{optimized.status.value}], "
                f"clearance {clear}"
            )
        print(line)
        for label, path in (("result", out), ("report", html)):
            if path is not None:
                print(f"{label}: {path}")
    return 0


def _plan_cycle_command(
    args: argparse.Namespace,
    scenario: CycleScenario,
    out: Path | None,
    html: Path | None,
    t_start: float,
) -> int:
    """Plan and time every leg of the scenario's cycle, write its result (and report)."""
    from optimization.cycle.plan import plan_cycle

    if args.no_optimize:
        raise OptionError("--no-optimize: a cycle is planned and timed leg by leg")
    robot = Scara()
    try:
        result = plan_cycle(
            scenario,
            robot=robot,
            method=args.method,
            alpha=args.alpha,
            seed=args.seed,
            thermal=args.thermal,
        )
    except ThermalError as exc:
        raise OptionError(f"--thermal: {exc}") from None
    doc = result_document(result, robot=robot, dt_s=args.dt, total_s=time.perf_counter() - t_start)
    text = dumps_result(doc)
    if html is not None:
        from optimization.app.report.cycle import write_cycle_report

        write_cycle_report(result, robot, html, doc)
    if out is not None:
        write_atomic(out, text)
    if not args.quiet:
        legs = ", ".join(
            f"{lm.leg.start.id}->{lm.leg.end.id} {lm.duration_s:.3f} s" for lm in result.legs
        )
        hot = "holds" if result.thermal.ok else "exceeded"
        print(
            f"cycle of {len(result.legs)} legs: {result.cycle_time_s:.3f} s ({legs}); "
            f"RMS efforts {hot} (largest {max(result.thermal.ratio):.2f} x rated)"
        )
        for label, path in (("result", out), ("report", html)):
            if path is not None:
                print(f"{label}: {path}")
    return 0
