"""What the full benchmark runs: its settings and the tasks they expand to.

:class:`BenchConfig` holds every knob of ``scara-tpp bench`` (the defaults are the published
run); :func:`plan_tasks` turns it and the generated scenarios into :class:`Task` values, each a
unit of work that a process pool or a Dask worker runs on its own and that writes its own rows of
``results.csv`` (the ``task`` column holds :attr:`Task.key`, which is how ``--resume`` knows what
is done).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from tpp.plane.planner import DEFAULT_ALPHA, PRM_RADIUS_M
from tpp.problem.scenario import Scenario

__all__ = ["OMPL_PLANNERS", "BenchConfig", "Task", "TaskKind", "plan_tasks"]

#: The OMPL planners the bench runs, by the name used in ``results.csv``.
OMPL_PLANNERS = ("bitstar", "rrtstar", "prmstar", "rrtconnect")


class TaskKind(enum.StrEnum):
    """The kinds of work, one per group of rows in ``results.csv``."""

    MAIN = "main"  # exact optimum, the three planners, paper metrics, optimisation stage
    PRM = "prm"  # PRM over 10 seeds and over sample counts; TPP and TPP* rerun (zero spread)
    ALPHA = "alpha"  # TPP against alpha
    SCALING = "scaling"  # TPP and TPP* plan time on finer grids of the same scene
    NAIVE = "naive"  # peer: the TPP polyline followed exactly, stopping at every vertex
    OMPL = "ompl"  # peer: OMPL's planners with this toolkit's exact validity checks

    @property
    def peer(self) -> bool:
        """Whether the task measures a peer (skipped by ``--no-peers``)."""
        return self in (TaskKind.NAIVE, TaskKind.OMPL)


@dataclass(frozen=True)
class BenchConfig:
    """Settings of the full benchmark (times in s, lengths in m).

    Attributes
    ----------
    count, seed : int
        Scenarios from ``tpp.random_scenarios(count, seed)`` (the paper's table 3).
    repeats : int
        Timed runs per measured plan (the median is reported, after one untimed warm-up run).
    alpha : float
        TPP's alpha for the method comparison (units of 1 cm).
    alphas : tuple of float
        The alpha sweep.
    prm_seeds : int
        Seeds ``0 .. prm_seeds - 1`` for PRM's spread and its sample sweep.
    prm_samples : tuple of int
        Sample counts of the sweep (neighbour radius ``prm_radius_m``).
    ompl_budgets_s : tuple of float
        OMPL's wall-time budgets.
    ompl_seeds : int
        Seeds per OMPL planner and budget.
    scale_resolutions_m : tuple of float
        Cell sizes of the scaling run (1 cm is the paper's 60 x 60 grid).
    scale_count : int
        How many of the scenarios (the first ones) the scaling run uses.
    peers : bool
        Run the peers (OMPL, the naive polyline, the ruckig bound) when installed.
    """

    count: int = 100
    seed: int = 2023
    repeats: int = 5
    alpha: float = DEFAULT_ALPHA
    alphas: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
    prm_seeds: int = 10
    prm_samples: tuple[int, ...] = (50, 100, 200, 500, 1000, 2000)
    prm_radius_m: float = PRM_RADIUS_M
    ompl_budgets_s: tuple[float, ...] = (0.005, 0.05, 0.5)
    ompl_seeds: int = 3
    scale_resolutions_m: tuple[float, ...] = (0.01, 0.005, 0.0025, 0.002, 0.0015, 0.001)
    scale_count: int = 10
    peers: bool = True

    def __post_init__(self) -> None:
        for name in ("count", "repeats", "prm_seeds", "ompl_seeds"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")
        if self.scale_count < 0:
            raise ValueError(f"scale_count: must be >= 0, got {self.scale_count!r}")
        for name in ("alphas", "prm_samples", "ompl_budgets_s", "scale_resolutions_m"):
            if not getattr(self, name):
                raise ValueError(f"{name}: must not be empty")

    def fingerprint(self) -> dict[str, Any]:
        """The settings that fix the rows' values: a resumed run must match them.

        ``count`` and ``peers`` are left out: a resumed run may add scenarios or the peers.
        """
        out = asdict(self)
        del out["count"], out["peers"]
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


@dataclass(frozen=True)
class Task:
    """One unit of work: a kind of measurement on one scenario.

    Attributes
    ----------
    kind : TaskKind
    index : int
        The scenario's position in the generated list.
    scenario : Scenario
    config : BenchConfig
    resolution_m : float or None
        The cell size (``SCALING`` only) [m].
    """

    kind: TaskKind
    index: int
    scenario: Scenario
    config: BenchConfig
    resolution_m: float | None = None

    @property
    def key(self) -> str:
        """The task's id in ``results.csv``, e.g. ``main:table3-seed2023-007``."""
        key = f"{self.kind.value}:{self.scenario.name}"
        if self.resolution_m is not None:
            key += f"@{self.resolution_m * 1000:g}mm"
        return key


def plan_tasks(
    config: BenchConfig, scenarios: Sequence[Scenario], *, skip: frozenset[TaskKind] = frozenset()
) -> list[Task]:
    """Every task of the run in the order of the merged ``results.csv``.

    OMPL tasks come first among each scenario's, so that with a pool the long ones start early;
    the order of the output does not depend on the order in which tasks finish. Kinds in
    ``skip`` (a peer that is not installed) and, without ``config.peers``, the peers are left out.
    """
    kinds = [TaskKind.OMPL, TaskKind.MAIN, TaskKind.NAIVE, TaskKind.PRM, TaskKind.ALPHA]
    kinds = [k for k in kinds if k not in skip and (config.peers or not k.peer)]
    tasks = [
        Task(kind, i, scenario, config) for i, scenario in enumerate(scenarios) for kind in kinds
    ]
    for i, scenario in enumerate(scenarios[: config.scale_count]):
        tasks += [
            Task(TaskKind.SCALING, i, scenario, config, resolution_m=res)
            for res in config.scale_resolutions_m
        ]
    return tasks
