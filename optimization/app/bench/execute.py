"""Run the benchmark's tasks: in this process, in a process pool, or on a Dask cluster.

:func:`run_task` is the one unit of work (picklable arguments, rows back); every executor calls
it, so the three give the same rows (timings aside). Results are handed to ``on_done`` as they
arrive; the caller merges them in the tasks' own order, so the order of completion never shows.

Each process warms itself up once before its first timed task (:func:`warm_up`), and runs one
task at a time even when a Dask worker has several threads (the Drake model cache and OMPL's
generator are per process; start workers with ``--nthreads 1`` not to waste threads).
"""

from __future__ import annotations

import functools
import importlib
import logging
import multiprocessing
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from optimization.app.bench.config import Task, TaskKind
from optimization.app.bench.results import Row

__all__ = ["CLUSTER_EXTRA", "SchedulerError", "execute", "run_task", "warm_up"]

#: What to install for ``--scheduler``.
CLUSTER_EXTRA = "pip install 'scara-tpp[cluster]'"
#: One task at a time per process (see the module docstring).
_ONE_AT_A_TIME = threading.Lock()
#: Seconds to wait for a Dask scheduler to answer.
_CONNECT_TIMEOUT_S = 20

Done = Callable[[Task, list[Row]], None]


class SchedulerError(RuntimeError):
    """The Dask scheduler cannot be used (not installed, or not reachable)."""


@functools.cache
def warm_up() -> None:
    """Pay the one-off costs of this process (imports, the Drake model, caches) before timing."""
    import numpy as np

    from optimization.plane.pipeline import follow_polyline, optimize
    from tpp.core.plan import Method
    from tpp.generate.plane import random_scenario
    from tpp.plane.planner import plan_path

    logging.getLogger("toppra").setLevel(logging.ERROR)  # expected failures are statuses here
    scenario = random_scenario(np.random.default_rng(0), name="warm-up")
    for method in Method:
        plan_path(scenario, method)
        plan_path(scenario, method, waypoints="paper")
    path = plan_path(scenario, Method.TPP).points
    optimize(scenario, path)
    follow_polyline(scenario, path)
    from optimization.app.bench.peers import missing_peers, solve_ompl

    if "ompl" not in missing_peers():  # the bindings' first calls
        solve_ompl(scenario, "rrtconnect", budget_s=0.005, seed=1)


def run_task(task: Task) -> list[Row]:
    """Run one task and return its rows (at least one)."""
    from optimization.app.bench import ours, peers

    runners: dict[TaskKind, Callable[[Task], list[Row]]] = {
        TaskKind.MAIN: ours.main_rows,
        TaskKind.PRM: ours.prm_rows,
        TaskKind.ALPHA: ours.alpha_rows,
        TaskKind.SCALING: ours.scaling_rows,
        TaskKind.NAIVE: ours.naive_rows,
        TaskKind.OMPL: peers.ompl_rows,
    }
    with _ONE_AT_A_TIME:
        warm_up()
        rows = runners[task.kind](task)
    if not rows:
        raise RuntimeError(f"task {task.key} returned no rows")
    return rows


def execute(
    tasks: Sequence[Task],
    on_done: Done,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
) -> None:
    """Run ``tasks`` and call ``on_done(task, rows)`` for each as it finishes.

    Parameters
    ----------
    tasks : sequence of Task
    on_done : callable
        Called in this process, one task at a time.
    workers : int, keyword-only
        1 runs the tasks here; more runs them in a pool of that many processes (spawned, each
        warming up once).
    scheduler : str, keyword-only
        Address of a Dask distributed scheduler (``tcp://host:8786``); the tasks run on its
        workers, which must have this package installed.
    progress : bool, keyword-only
        Show a tqdm bar on stderr.

    Raises
    ------
    SchedulerError
        If dask.distributed is not installed or the scheduler does not answer.
    """
    from tqdm import tqdm

    with tqdm(total=len(tasks), desc="bench", unit="task", disable=not progress) as bar:

        def done(task: Task, rows: list[Row]) -> None:
            on_done(task, rows)
            bar.update(1)

        if not tasks:
            return
        if scheduler is not None:
            _on_dask(tasks, done, scheduler)
        elif workers <= 1:
            for task in tasks:
                done(task, run_task(task))
        else:
            _in_pool(tasks, done, workers)


def _in_pool(tasks: Sequence[Task], done: Done, workers: int) -> None:
    """A pool of spawned processes (no fork of a process that has loaded Drake)."""
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        pending: dict[Future[list[Row]], Task] = {pool.submit(run_task, t): t for t in tasks}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    task = pending.pop(future)
                    done(task, future.result())
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def dask_client(address: str, *, timeout_s: float = _CONNECT_TIMEOUT_S) -> Any:
    """A ``distributed.Client`` connected to ``address``, waiting up to ``timeout_s`` for it.

    Raises
    ------
    SchedulerError
        If dask.distributed is not installed or the scheduler does not answer.
    """
    try:
        distributed = importlib.import_module("distributed")
    except ImportError:
        raise SchedulerError(f"dask.distributed is not installed: {CLUSTER_EXTRA}") from None
    try:
        return distributed.Client(address, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SchedulerError(f"cannot connect to the scheduler at {address} ({exc})") from None


def _on_dask(tasks: Sequence[Task], done: Done, address: str) -> None:
    distributed = importlib.import_module("distributed")
    client = dask_client(address)
    try:
        futures = client.map(run_task, list(tasks), pure=False)
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for future in distributed.as_completed(futures):
            done(by_key[future.key], future.result())
    finally:
        client.close()
