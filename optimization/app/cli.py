"""The ``scara-tpp`` command: plan, export for a controller, serve planning over OPC UA,
replan a motion under way, generate scenarios, run the benchmarks.

Exit status: 0 success; 1 the pipeline could not produce a certified trajectory; 2 bad input or
usage (one ``error:`` line on stderr, no traceback); 3 no collision-free path. Nothing is written
to ``--out`` or ``--html`` unless the whole run succeeds, and files are replaced atomically.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from optimization.app.usage import (
    EXIT_FAILED,
    EXIT_NO_PATH,
    EXIT_OK,
    EXIT_USAGE,
    Parser,
    UsageError,
    finite,
)

__all__ = ["main"]

#: The largest TPP relaxation taken [cells]: beyond the largest map's size (2000 cells) it only
#: ever gives the whole free space.
MAX_ALPHA = 2000.0
#: The finest sample period of a written trajectory [s]: a tenth of the certificate's step.
MIN_DT_S = 1e-4

_PLAN_EXAMPLES = """examples:
  scara-tpp plan examples/scenarios/default.json --method tpp --out result.json
  scara-tpp plan scen.json --alternatives 5 --no-optimize
  scara-tpp plan scen.json --class '#0:L,#1:R' --out result.json
  scara-tpp plan scen.json --pass column:left --objective time --out result.json
  scara-tpp plan scen.json --method prm --seed 7 --no-optimize --out path.json
  scara-tpp plan scen.json --method tpp --alpha 2 --html report.html
"""
_SCEN_EXAMPLES = """examples:
  scara-tpp scenarios --count 100 --seed 2023 --out scenarios/
"""
_BENCH_EXAMPLES = """examples:
  scara-tpp bench --count 100 --seed 2023 --out bench/ --workers 2
  scara-tpp bench --count 100 --seed 2023 --out bench/ --resume
  scara-tpp bench --count 1000 --out sweep/ --scheduler tcp://scheduler:8786
  scara-tpp bench plan --count 100 --seed 2023
  scara-tpp bench optimize --count 100 --seed 2023
  scara-tpp bench report --runs 7
  scara-tpp bench golden --count 100 --seed 2023 --out new/ --against old/
  scara-tpp bench classes --count 100 --seed 2023
"""


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser (exposed for documentation and tests)."""
    fmt = argparse.RawDescriptionHelpFormatter
    parser = Parser(
        prog="scara-tpp",
        description="Plan collision-free, smooth, torque-feasible SCARA motions (TPP, TPP*, PRM).",
        formatter_class=fmt,
        epilog=_PLAN_EXAMPLES + _SCEN_EXAMPLES + _BENCH_EXAMPLES,
    )
    sub = parser.add_subparsers(
        dest="command", metavar="{plan,export,serve,replan,scenarios,bench}"
    )
    sub.required = True

    from optimization.app.export_command import add_export
    from optimization.app.replan_command import add_replan
    from optimization.app.serve import add_serve

    _add_plan(sub, fmt)
    add_export(sub, fmt)
    add_serve(sub, fmt)
    add_replan(sub, fmt)
    _add_scenarios(sub, fmt)
    _add_bench(sub, fmt)
    return parser


def _add_plan(sub: Any, fmt: type[argparse.HelpFormatter]) -> None:
    """The ``plan`` command's options."""
    p = sub.add_parser(
        "plan",
        help="plan (and by default optimise) one scenario",
        description="Plan a path for one scenario file and, unless --no-optimize, turn it into a "
        "certified joint trajectory.",
        formatter_class=fmt,
        epilog=_PLAN_EXAMPLES,
    )
    p.add_argument(
        "scenario", metavar="SCENARIO.json", help="scenario file (JSON, version 1 or 2, cycles)"
    )
    p.add_argument("--method", choices=["tpp", "tpp-star", "prm"], default="tpp")
    p.add_argument(
        "--alpha",
        type=finite(float, low=0.0, high=MAX_ALPHA),
        default=None,
        help=f"TPP relaxation (0 to {MAX_ALPHA:g})",
    )
    p.add_argument("--seed", type=finite(int, low=0), default=0, help="PRM seed (default 0)")
    p.add_argument(
        "--waypoints",
        choices=["shortcut", "paper", "raw"],
        default="shortcut",
        help="what path.points holds (default shortcut)",
    )
    p.add_argument(
        "--alternatives",
        type=finite(int, low=1),
        default=None,
        metavar="K",
        help="up to K paths in distinct homotopy classes, listed in the result (default 1; "
        "5 with --objective time)",
    )
    p.add_argument(
        "--class",
        dest="klass",
        metavar="SIGNATURE",
        help="only a path of this homotopy class, as --alternatives prints it (e.g. '#0:L,#1:R')",
    )
    p.add_argument(
        "--pass",
        dest="passes",
        action="append",
        default=[],
        metavar="ID:SIDE",
        help="pass the obstacle ID (its id, or #index) on the tool's left or right; repeatable",
    )
    p.add_argument(
        "--objective",
        choices=["length", "time"],
        default="length",
        help="length: the shortest path's certified trajectory (default); time: the fastest "
        "certified trajectory over the best classes and both elbow branches",
    )
    p.add_argument("--no-optimize", action="store_true", help="plan the path only")
    p.add_argument(
        "--thermal",
        choices=["report", "enforce"],
        default="report",
        help="cycles: report the RMS efforts against the rated ones (default), or slow the "
        "cycle down until they hold",
    )
    p.add_argument(
        "--dt",
        type=finite(float, low=MIN_DT_S, high=1.0),
        default=0.01,
        metavar="SECONDS",
        help=f"trajectory sample period in the result ({MIN_DT_S:g} to 1; default 0.01; "
        "certified at 0.001)",
    )
    p.add_argument("--out", metavar="RESULT.json", help="write the result file here")
    p.add_argument("--html", metavar="REPORT.html", help="write a self-contained HTML report")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _add_scenarios(sub: Any, fmt: type[argparse.HelpFormatter]) -> None:
    """The ``scenarios`` command's options."""
    s = sub.add_parser(
        "scenarios",
        help="write random scenarios per the paper's table 3",
        description="Write random scenarios per the paper's table 3 (60 x 60 cm, 1 cm cells, "
        "six obstacles, start (0.15, 0.15) m, goal connected to the start).",
        formatter_class=fmt,
        epilog=_SCEN_EXAMPLES,
    )
    s.add_argument("--count", type=finite(int, low=0), required=True)
    s.add_argument("--seed", type=finite(int, low=0), required=True)
    s.add_argument("--out", metavar="DIR", required=True, help="directory (created if missing)")
    s.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def _add_bench(sub: Any, fmt: type[argparse.HelpFormatter]) -> None:
    """The ``bench`` command's options."""
    b = sub.add_parser(
        "bench",
        help="reproduce the paper's tables 4 and 5, and more",
        description="Benchmarks. Without a subcommand (or with all): the full experiment, "
        "PRM, TPP*, TPP, the optimisation stage and the peers (OMPL, the ruckig lower bound, "
        "the naive polyline; when installed: pip install 'scara-tpp[peers]'), written to --out "
        "as results.csv, table4.md, table5.md, summary.json, figures and index.html "
        "(docs/benchmarks.md). plan: planners against the exact optimum; optimize: the whole "
        "pipeline; report: the HTML report's size and writing time; golden records the "
        "result files of many runs and compares them with an earlier recording; classes: plan "
        "time with alternatives and what --objective time gains; arm: the whole arm (version 2) "
        "over generated scenarios, with independent checks; cycle: the standard pick-and-place "
        "cycle against three references; load: loading time of files of 10 000 obstacles and "
        "30 000 keys; serve: the planning server's latency against the command line and the "
        "in-process call; replan: replanning a motion under way in changed cells, with "
        "independent checks (--count scenarios of each version, three cells each; files in "
        "--out, default bench-out/replan; --count 30 takes about 15 minutes). Times are "
        "medians over runs in one process.",
        formatter_class=fmt,
        epilog=_BENCH_EXAMPLES,
    )
    b.add_argument(
        "which",
        nargs="?",
        default="all",
        choices=[
            "all",
            "plan",
            "optimize",
            "report",
            "golden",
            "classes",
            "arm",
            "cycle",
            "load",
            "serve",
            "replan",
        ],
        help="which benchmark (default all: the full experiment)",
    )
    b.add_argument(
        "--count", type=finite(int, low=1), default=100, help="scenarios (all, plan, optimize)"
    )
    b.add_argument("--seed", type=finite(int, low=0), default=2023, help="generator seed")
    b.add_argument("--runs", type=finite(int, low=1), default=7, help="repeats (report, load)")
    b.add_argument(
        "--out", metavar="DIR", help="output directory (all: default bench-out; golden: required)"
    )
    b.add_argument(
        "--against", metavar="DIR", help="compare with a directory recorded before (golden)"
    )
    b.add_argument(
        "--workers",
        type=finite(int, low=1),
        metavar="N",
        help="all: run the tasks in a pool of N processes (default 1: in this process)",
    )
    b.add_argument(
        "--resume", action="store_true", help="all: skip the tasks already in DIR/results.csv"
    )
    b.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="all: run the tasks on this Dask scheduler's workers (pip install "
        "'scara-tpp[cluster]')",
    )
    b.add_argument("--no-peers", action="store_true", help="all: leave out OMPL, ruckig, naive")
    b.add_argument("--quiet", action="store_true", help="no progress bar")


def _scenarios(args: argparse.Namespace) -> int:
    import numpy as np
    from tqdm import tqdm

    from tpp import dump_scenario, random_scenario

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {args.out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out: cannot create {args.out} ({exc.strerror})") from None
    if not os.access(out, os.W_OK):
        raise UsageError(f"--out: directory {args.out} is not writable")
    rng = np.random.default_rng(args.seed)
    width = max(3, len(str(max(args.count - 1, 0))))
    for i in tqdm(range(args.count), desc="scenarios", unit="scn", disable=args.quiet):
        name = f"table3-seed{args.seed}-{i:0{width}d}"
        dump_scenario(random_scenario(rng, name=name), out / f"{name}.json")
    if not args.quiet:
        print(f"wrote {args.count} scenarios to {out}")
    return EXIT_OK


def _bench(args: argparse.Namespace) -> int:
    progress = not args.quiet
    from optimization.app.bench.full import BenchError, from_arguments

    try:  # the full experiment, and the check that its options are not given elsewhere
        status = from_arguments(args, progress=progress)
    except BenchError as exc:
        raise UsageError(str(exc)) from None
    if status is not None:
        return status
    if args.which == "plan":
        from optimization.app.bench.plan import main as plan_bench

        return plan_bench(count=args.count, seed=args.seed, progress=progress)
    if args.which == "optimize":
        from optimization.app.bench.optimize import main as optimize_bench

        return optimize_bench(count=args.count, seed=args.seed, progress=progress)
    if args.which == "golden":
        from optimization.app.bench.golden import main as golden_bench

        if args.out is None:
            raise UsageError("--out: required by bench golden")
        against = Path(args.against) if args.against is not None else None
        if against is not None and not (against / "golden.json").is_file():
            raise UsageError(f"--against: {args.against} holds no golden.json")
        return golden_bench(
            main, out=Path(args.out), count=args.count, seed=args.seed, against=against
        )
    if args.which == "classes":
        from optimization.app.bench.classes import main as classes_bench

        return classes_bench(count=args.count, seed=args.seed)
    if args.which == "arm":
        from optimization.app.bench.arm import main as arm_bench

        return arm_bench(count=args.count, seed=args.seed)
    if args.which == "cycle":
        from optimization.app.bench.cycle import main as cycle_bench

        return cycle_bench(obstacles=True)
    if args.which == "load":
        from optimization.app.bench.load import main as load_bench

        return load_bench(runs=args.runs)
    if args.which == "replan":
        from optimization.app.bench.replan import main as replan_bench

        return replan_bench(args.count, args.seed, Path(args.out or "bench-out/replan"))
    if args.which == "serve":
        from optimization.app.bench.serve import main as serve_bench

        return serve_bench()
    from optimization.app.bench.report import main as report_bench

    return report_bench(runs=args.runs)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; return the exit status (the console script exits with it)."""
    from optimization.errors import CertificationError
    from tpp.errors import NoPathError, ScenarioError

    try:
        args = build_parser().parse_args(argv)
        if args.command == "plan":
            from optimization.app.plan_command import plan_command

            return plan_command(args)
        if args.command == "export":
            from optimization.app.export_command import export_command

            return export_command(args)
        if args.command == "replan":
            from optimization.app.replan_command import replan_command

            return replan_command(args)
        if args.command == "serve":
            from optimization.app.serve import serve_command

            return serve_command(args)
        if args.command == "scenarios":
            return _scenarios(args)
        return _bench(args)
    except UsageError as exc:
        return _fail(EXIT_USAGE, str(exc))
    except ScenarioError as exc:
        return _fail(EXIT_USAGE, str(exc))
    except NoPathError as exc:
        text = str(exc)  # a cycle's leg: "from pick to place"
        return _fail(
            EXIT_NO_PATH, f"no path {text}" if text.startswith("from ") else f"no path: {text}"
        )
    except CertificationError as exc:
        return _fail(EXIT_FAILED, f"no certified trajectory: {exc}")
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        return _fail(EXIT_USAGE, f"cannot write{where}: {exc.strerror or exc}")


def _fail(status: int, message: str) -> int:
    sys.stderr.write("error: " + " ".join(message.split("\n")).strip() + "\n")
    return status


def console() -> NoReturn:
    """Entry point of the ``scara-tpp`` console script."""
    sys.exit(main())
