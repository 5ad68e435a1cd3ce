"""``scara-tpp plan``: one command for every problem.

It reads the scenario (any version, cycles included), refuses the options its problem does not
take (by name, exit 2), plans and optimises it with :func:`optimization.solve`, builds the result
with :func:`optimization.result.result_document`, writes the report (``--html``) and the result
(``--out``) only once everything is computed, and prints a summary line of the problem.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from optimization.app.usage import EXIT_OK, UsageError, check_writable, sides
from optimization.cycle.thermal import ThermalError
from optimization.result import dumps_result, result_document
from optimization.solve import Solution, solve
from scara import Scara
from tpp import CycleScenario, NoPathError, Scenario3D, load_scenario
from tpp.problem.files import write_atomic
from tpp.problem.scene import Scene

__all__ = ["plan_command"]


def _refuse(args: argparse.Namespace, scenario: Scene) -> None:
    """The options that the scenario's problem does not take, by name."""
    if isinstance(scenario, CycleScenario):
        given = {
            "--class": args.klass is not None,
            "--pass": bool(args.passes),
            "--waypoints": args.waypoints != "shortcut",
        }
        for option, used in given.items():
            if used:
                raise UsageError(
                    f"{option}: not available for cycles (a class or waypoints are a motion's; "
                    "a cycle's legs go different ways)"
                )
    elif isinstance(scenario, Scenario3D) and args.waypoints == "paper":
        raise UsageError(
            "--waypoints: paper is the tool point's in the plane (version 1); the whole arm "
            "takes shortcut or raw"
        )
    if isinstance(scenario, CycleScenario):
        if args.no_optimize:
            raise UsageError("--no-optimize: a cycle is planned and timed leg by leg")
    elif args.thermal != "report":
        raise UsageError("--thermal: only for scenarios with a cycle")


def plan_command(args: argparse.Namespace) -> int:
    """Run ``scara-tpp plan`` (module docstring); return the exit status 0.

    Raises
    ------
    UsageError
        An option that does not apply, or a bad one (exit 2).
    NoPathError
        No collision-free path (exit 3).
    CertificationError
        No certified trajectory (exit 1).
    """
    out = check_writable("--out", args.out)
    html = check_writable("--html", args.html)
    if args.alpha is not None and args.method != "tpp":
        raise UsageError(f"--alpha: only applies to --method tpp, not {args.method}")
    if args.objective == "time" and args.no_optimize:
        raise UsageError("--objective: time needs the trajectory; drop --no-optimize")
    passes = sides(args.passes)
    t_start = time.perf_counter()
    scenario = load_scenario(args.scenario)
    _refuse(args, scenario)
    load_s = time.perf_counter() - t_start
    robot = Scara()
    try:
        solution = solve(
            scenario,
            args.method,
            robot=robot,
            alpha=args.alpha,
            seed=args.seed,
            waypoints=args.waypoints,
            alternatives=args.alternatives,
            required=args.klass,
            sides=passes,
            objective=args.objective,
            optimize_motion=not args.no_optimize,
            thermal=args.thermal,
            dt_s=args.dt,
        )
    except ThermalError as exc:
        raise UsageError(f"--thermal: {exc}") from None
    except NoPathError:
        raise
    except ValueError as exc:
        given = [o for o, v in (("--class", args.klass is not None), ("--pass", passes)) if v]
        raise UsageError(f"{'/'.join(given) or '--alternatives'}: {exc}") from None
    _check_samples(solution, args.dt)
    doc = result_document(
        solution,
        robot=robot,
        dt_s=args.dt,
        plan_s=load_s + solution.plan_s,
        total_s=time.perf_counter() - t_start,
    )
    if scenario.map_image is not None:  # the result is read without the scenario's folder
        image = Path(args.scenario).resolve().parent / scenario.map_image
        doc["scenario"]["map_image"] = str(image)
    text = dumps_result(doc)
    summary = None if args.quiet else _summary(args, solution, doc)
    # Both files only once everything is computed (the summary too); each replaced atomically.
    if html is not None:
        from optimization.app.report import write_report

        write_report(solution, html, robot=robot)
    if out is not None:
        write_atomic(out, text)
    if summary is not None:
        print(summary)
        for label, path in (("result", out), ("report", html)):
            if path is not None:
                print(f"{label}: {path}")
    return EXIT_OK


#: The most trajectory samples a result file may hold (every leg of a cycle counted; about 250 MB
#: of JSON): beyond, the --dt asked for is refused before anything is written.
MAX_SAMPLES = 1_000_000


def _check_samples(solution: Solution, dt_s: float) -> None:
    """Refuse (naming ``--dt``) a sample period that gives more than :data:`MAX_SAMPLES`."""
    if solution.cycle is not None:
        motions = [leg.optimized.motion for leg in solution.cycle.legs]
    else:
        motions = [solution.outcome.motion if solution.outcome is not None else None]
    duration = sum(m.duration_s for m in motions if m is not None)
    samples = sum(int(m.duration_s / dt_s) + 2 for m in motions if m is not None)
    if samples > MAX_SAMPLES:
        raise UsageError(
            f"--dt: {dt_s:g} s gives {samples:,} trajectory samples over the motion's "
            f"{duration:.6g} s, over the limit of {MAX_SAMPLES:,} (a larger --dt)"
        )


def _summary(args: argparse.Namespace, solution: Solution, doc: dict[str, Any]) -> str:
    """The lines printed on success: the problem's path and motion in a few figures."""
    if solution.cycle is not None:
        cycle = solution.cycle
        legs = ", ".join(
            f"{lm.leg.start.id}->{lm.leg.end.id} {lm.duration_s:.3f} s" for lm in cycle.legs
        )
        hot = "holds" if cycle.thermal.ok else "exceeded"
        return (
            f"cycle of {len(cycle.legs)} legs: {cycle.cycle_time_s:.3f} s ({legs}); "
            f"RMS efforts {hot} (largest {max(cycle.thermal.ratio):.2f} x rated)"
        )
    planned, optimized = solution.planned, solution.outcome
    assert planned is not None
    if isinstance(solution.scenario, Scenario3D):
        from tpp.cspace.planner import ArmPlan

        assert isinstance(planned, ArmPlan)
        line = (
            f"{args.method} (arm): {planned.points.shape[0]} points, {planned.length:.4f} m, "
            f"traverse at z = {planned.tip_z_m:.3f} m, elbows {planned.elbows[0]:+d}/"
            f"{planned.elbows[1]:+d}, planned in {planned.compute_time_s * 1e3:.1f} ms"
        )
        if optimized is not None and optimized.certificate is not None:
            clear = ", ".join(
                f"{k} {v * 1e3:.1f} mm"
                for k, v in optimized.certificate.group("clearance_m").items()
            )
            line += (
                f"; trajectory {optimized.duration_s:.3f} s [{optimized.status.value}], "
                f"clearance {clear}"
            )
        if planned.signature is not None:
            line += f"; class {planned.signature}"
        lines = [line]
        for k, alt in enumerate(doc.get("alternatives", ())):
            est, cert = alt["estimated_duration"], alt.get("certified_duration")
            timing = "estimate " + (f"{est:.3f} s" if est is not None else "-")
            timing += f", certified {cert:.3f} s" if cert is not None else ""
            timing += " (chosen)" if alt.get("chosen") else ""
            lines.append(
                f"  class {k}: {alt['signature']}, elbows {alt['elbows'][0]:+d}/"
                f"{alt['elbows'][1]:+d}, traverse z = {alt['tip_z']:.3f} m, {timing}"
            )
        return "\n".join(lines)
    line = (
        f"{args.method}: {planned.points.shape[0]} points, {planned.length:.4f} m, "
        f"planned in {planned.compute_time_s * 1e3:.1f} ms"
    )
    if planned.signature is not None:
        line += f", class {planned.signature}"
    if optimized is not None:
        line += f"; trajectory {optimized.duration_s:.3f} s [{optimized.status.value}]"
    lines = [line]
    for k, alt in enumerate(doc.get("alternatives", ())):
        timing = ""
        if "elbow" in alt:
            est, cert = alt["estimated_duration"], alt["certified_duration"]
            timing = f", elbow {alt['elbow']:+d}, estimate " + (
                f"{est:.3f} s" if est is not None else "-"
            )
            timing += f", certified {cert:.3f} s" if cert is not None else ""
            timing += " (chosen)" if alt["chosen"] else ""
        label = "candidate" if "elbow" in alt else "class"
        lines.append(f"  {label} {k}: {alt['signature']}, {alt['length']:.4f} m{timing}")
    return "\n".join(lines)
