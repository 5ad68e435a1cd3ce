"""The full benchmark behind ``scara-tpp bench``: every method, the optimisation stage, the peers.

:func:`run_bench` plans the tasks (:mod:`~optimization.app.bench.config`), skips those already in
``DIR/results.csv`` when resuming, runs the rest (:mod:`~optimization.app.bench.execute`: here, in a
process pool or on a Dask cluster), checkpoints ``results.csv`` while it runs (atomically, at most
every :data:`CHECKPOINT_S` seconds and at the end, also after an interrupt), then writes
``table4.md``, ``table5.md``, ``summary.json``, the figures (PNG) and ``index.html``, all through
``tpp.problem.files.write_atomic``. :func:`main` is the command's front end and prints the tables.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import os
import platform
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from optimization.app.bench.config import BenchConfig, Task, TaskKind, plan_tasks
from optimization.app.bench.execute import dask_client, execute
from optimization.app.bench.results import Row, derive, group_by_task, read_rows, write_rows
from tpp.problem.files import write_atomic

__all__ = [
    "CHECKPOINT_S",
    "OUTPUTS",
    "BenchError",
    "from_arguments",
    "main",
    "output_dir",
    "run_bench",
]

#: Most seconds between two checkpoints of ``results.csv``.
CHECKPOINT_S = 15.0
#: The files every run writes into its directory (besides the figures).
OUTPUTS = ("results.csv", "table4.md", "table5.md", "summary.json", "index.html", "config.json")
_VERSIONS = ("numpy", "scipy", "drake", "toppra", "ompl", "ruckig", "distributed", "matplotlib")


class BenchError(ValueError):
    """A run that cannot start as asked (a resumed directory from other settings, a bad file)."""


def output_dir(path: str | os.PathLike[str], *, resume: bool) -> Path:
    """Check (and create) the output directory; with ``resume`` it must exist already.

    Raises
    ------
    BenchError
        With a message naming the option (``--out`` or ``--resume``) and the reason.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise BenchError(f"--out: {out} exists and is not a directory")
    if resume and not out.is_dir():
        raise BenchError(f"--resume: {out} does not exist, there is nothing to resume")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BenchError(f"--out: cannot create {out} ({exc.strerror or exc})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise BenchError(f"--out: directory {out} is not writable")
    return out


def _machine() -> dict[str, Any]:
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        memory = math.nan
    versions: dict[str, str | None] = {}
    for name in _VERSIONS:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "platform": platform.platform(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gib": round(memory, 1) if math.isfinite(memory) else None,
        "python": platform.python_version(),
        "versions": versions,
    }


def _skipped(config: BenchConfig) -> dict[str, str]:
    """The peers this run leaves out, each with the reason."""
    from optimization.app.bench.peers import missing_peers

    if not config.peers:
        return {p: "--no-peers" for p in ("ompl", "ruckig", "naive")}
    return missing_peers()


def _resumed(out: Path, config: BenchConfig, tasks: Sequence[Task]) -> dict[str, list[Row]]:
    """The rows of ``out/results.csv`` whose tasks this run plans (a resumed run's done work)."""
    saved = out / "config.json"
    if saved.is_file():
        try:
            before = json.loads(saved.read_text())["settings"]
        except (ValueError, KeyError) as exc:
            raise BenchError(f"--resume: {saved} is not a bench config ({exc})") from None
        if before != config.fingerprint():
            now = config.fingerprint()
            changed = sorted(k for k in before.keys() | now.keys() if before.get(k) != now.get(k))
            raise BenchError(f"--resume: {out} was run with other settings ({', '.join(changed)})")
    csv = out / "results.csv"
    if not csv.is_file():
        return {}
    try:
        groups = group_by_task(read_rows(csv))
    except (ValueError, UnicodeDecodeError) as exc:
        raise BenchError(f"--resume: cannot read {csv}: {exc}") from None
    keys = {t.key for t in tasks}
    return {k: v for k, v in groups.items() if k in keys}


def _ordered(tasks: Sequence[Task], done: dict[str, list[Row]]) -> list[Row]:
    return [r for t in tasks if t.key in done for r in done[t.key]]


def run_bench(
    config: BenchConfig,
    out: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    command: str = "",
) -> dict[str, Any]:
    """Run the benchmark into ``out`` (created if missing); return ``summary.json``'s content.

    Parameters
    ----------
    config : BenchConfig
    out : Path
        The output directory.
    workers : int, keyword-only
        Processes of the local pool (1: this process).
    scheduler : str, keyword-only
        A Dask scheduler's address; the tasks then run on its workers.
    resume : bool, keyword-only
        Keep the rows of ``out/results.csv`` whose tasks are planned here and run only the rest.
    progress : bool, keyword-only
        A tqdm bar on stderr.
    command : str, keyword-only
        The command line, recorded in ``summary.json``.

    Raises
    ------
    BenchError
        If a resumed directory was written with other settings, or its files do not parse.
    SchedulerError
        If the Dask scheduler cannot be used.
    OSError
        If ``out`` cannot be written.
    """
    from optimization.app.bench.peers import bound_function
    from tpp.generate.plane import random_scenarios

    t0 = time.perf_counter()
    if scheduler is not None:
        dask_client(scheduler).close()  # fail before any work when it cannot be used
    skipped = _skipped(config)
    skip = frozenset({TaskKind.OMPL} if "ompl" in skipped else set())
    tasks = plan_tasks(config, random_scenarios(config.count, config.seed), skip=skip)
    out.mkdir(parents=True, exist_ok=True)
    done = _resumed(out, config, tasks) if resume else {}
    resumed = len(done)
    settings = {"settings": config.fingerprint(), "count": config.count, "peers": config.peers}
    write_atomic(out / "config.json", json.dumps(settings, indent=2) + "\n")
    todo = [t for t in tasks if t.key not in done]
    bound = bound_function() if "ruckig" not in skipped else None
    last = time.monotonic()

    def checkpoint() -> None:
        write_rows(out / "results.csv", derive(_ordered(tasks, done), bound=bound))

    def on_done(task: Task, rows: list[Row]) -> None:
        nonlocal last
        done[task.key] = rows
        if time.monotonic() - last >= CHECKPOINT_S:
            checkpoint()
            last = time.monotonic()

    try:
        execute(todo, on_done, workers=workers, scheduler=scheduler, progress=progress)
    finally:
        checkpoint()
    rows = derive(_ordered(tasks, done), bound=bound)
    facts = {
        "command": command,
        "machine": _machine(),
        "workers": workers if scheduler is None else None,
        "scheduler": scheduler,
        "tasks": {"planned": len(tasks), "run": len(todo), "resumed": resumed},
        "rows": len(rows),
        "wall_time_s": None,  # set once the tables and figures are written
        "skipped_peers": skipped,
    }
    return _write_outputs(out, config, rows, facts, started=t0)


def _write_outputs(
    out: Path, config: BenchConfig, rows: list[Row], facts: dict[str, Any], *, started: float
) -> dict[str, Any]:
    from optimization.app.bench import figures, page, tables
    from optimization.app.bench.summary import summarise

    results = summarise(rows)
    t4, t5 = tables.table4(results, config), tables.table5(results)
    extra = [tables.planner_table(results), tables.ompl_table(results, config)]
    write_atomic(out / "table4.md", t4.markdown(level=1))
    write_atomic(out / "table5.md", t5.markdown(level=1))
    pngs = figures.render_all(rows, results)
    for name, data in pngs.items():
        write_atomic(out / name, data)
    captions = {name: caption for name, caption, _ in figures.FIGURES}
    facts["wall_time_s"] = time.perf_counter() - started
    summary = {
        "version": 1,
        "run": facts,
        "config": {**config.fingerprint(), "count": config.count, "peers": config.peers},
        "results": results,
    }
    text = json.dumps(_finite(summary), indent=2, allow_nan=False) + "\n"
    write_atomic(out / "summary.json", text)
    page_text = page.index_html(
        facts=facts, tables=[t4, t5, *extra], figures=pngs, captions=captions
    )
    write_atomic(out / "index.html", page_text)
    return summary


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main(
    config: BenchConfig,
    out: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    command: str = "",
) -> int:
    """Run :func:`run_bench` and print the tables and where the files are; return 0."""
    from optimization.app.bench import tables

    summary = run_bench(
        config,
        out,
        workers=workers,
        scheduler=scheduler,
        resume=resume,
        progress=progress,
        command=command,
    )
    results, run = summary["results"], summary["run"]
    for table in (
        tables.planner_table(results),
        tables.table4(results, config),
        tables.table5(results),
        tables.ompl_table(results, config),
    ):
        print(table.markdown(level=3))
    for peer, why in run["skipped_peers"].items():
        print(f"skipped peer {peer}: {why}")
    t = run["tasks"]
    print(
        f"tasks: {t['planned']} planned, {t['run']} run, {t['resumed']} resumed; "
        f"{run['rows']} rows; wall time {run['wall_time_s']:.1f} [s]"
    )
    print(f"wrote {out / 'index.html'} (and results.csv, table4.md, table5.md, summary.json)")
    return 0


def from_arguments(args: argparse.Namespace, *, progress: bool) -> int | None:
    """Run ``scara-tpp bench [all]`` from the parsed command line; None for another benchmark.

    Raises
    ------
    BenchError
        For bad usage (one line naming the option): an option of the full bench given to another
        benchmark, ``--resume`` without ``--out``, ``--workers`` with ``--scheduler``, an
        unusable ``--out``, a Dask scheduler that is not installed or does not answer.
    """
    from optimization.app.bench.execute import SchedulerError

    given = {
        "--workers": args.workers is not None,
        "--resume": args.resume,
        "--scheduler": args.scheduler is not None,
        "--no-peers": args.no_peers,
    }
    if args.which != "all":
        for option in (o for o, on in given.items() if on):
            raise BenchError(f"{option}: only applies to the full bench, not bench {args.which}")
        return None
    if args.against is not None:
        raise BenchError("--against: only applies to bench golden")
    if args.resume and args.out is None:
        raise BenchError("--resume: needs --out DIR, the directory of the run to resume")
    if args.scheduler is not None and args.workers is not None:
        raise BenchError("--workers: not used with --scheduler (the cluster's workers run it)")
    out = args.out or "bench-out"
    command = f"scara-tpp bench --count {args.count} --seed {args.seed} --out {out}"
    command += "".join(f" {o}" for o in ("--resume", "--no-peers") if given[o])
    for option, value in (("--workers", args.workers), ("--scheduler", args.scheduler)):
        command += f" {option} {value}" if value is not None else ""
    config = BenchConfig(count=args.count, seed=args.seed, peers=not args.no_peers)
    try:
        if args.scheduler is not None:  # before anything is created
            dask_client(args.scheduler).close()
        return main(
            config,
            output_dir(out, resume=args.resume),
            workers=args.workers or 1,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=progress,
            command=command,
        )
    except SchedulerError as exc:
        raise BenchError(f"--scheduler: {exc}") from None
