"""Homotopy classes and elbow branches: plan time with alternatives, and what ``--objective
time`` gains over ``--objective length`` on the generator's scenarios.

``scara-tpp bench classes --count 100 --seed 2023`` prints, per scenario and summarised: the plan
time with ``alternatives=k`` (median of ``repeats`` runs after a warm-up), the number of classes
found, the certified duration of ``--objective length`` and of ``--objective time``, whether the
fastest motion is in another class than the shortest path's or on the other elbow branch, the
time saved, and the end-to-end time of ``--objective time``.

Its version-2 part does the same for the whole arm on the generator's version-2 scenarios
(:func:`tpp.generate.arm.random_scenarios3d`, ``count // 4`` of them, at least 8): the plan time
with ``alternatives=k`` against ``alternatives=1``, run in turn in the same process (the ratio of
the medians of ``repeats`` runs each), the arm classes found (:mod:`tpp.cspace.classes`), and the
certified durations of both objectives (:mod:`optimization.arm.objective`): how often another
class or elbow branch (or traverse height) is faster, the time saved, never slower.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from optimization.arm.objective import fastest_arm_motion
from optimization.arm.pipeline import optimize_arm
from optimization.plane.objective import fastest_motion
from optimization.plane.pipeline import optimize
from scara import Scara
from tpp import Candidate, NoPathError, plan, plan_path, random_scenarios
from tpp.cspace.planner import plan_arm_path
from tpp.generate.arm import random_scenarios3d

__all__ = ["ArmClassRow", "ClassRow", "main", "run", "run_arm"]


@dataclass(frozen=True)
class ClassRow:
    """One scenario (times in s)."""

    name: str
    classes: int
    plan_k_s: float
    length_s: float  # certified duration with --objective length
    time_s: float  # certified duration with --objective time
    end_to_end_s: float  # planning with alternatives + fastest_motion
    other_class: bool
    other_elbow: bool

    @property
    def saved(self) -> float:
        """Fraction of the length objective's duration saved."""
        return 1.0 - self.time_s / self.length_s


def _signature(candidate: Candidate) -> str:
    return str(candidate.path.signature) if candidate.path is not None else ""


def run(count: int, seed: int, *, k: int = 5, repeats: int = 5) -> list[ClassRow]:
    """Measure every generated scenario that has a path (module docstring)."""
    robot = Scara()
    rows = []
    scenarios = random_scenarios(count, seed)
    for s in scenarios[:2]:  # warm-up: imports, the Drake model, caches
        fastest_motion(s, plan(s, alternatives=k, robot=robot), robot=robot)
    for s in scenarios:
        try:
            planned = plan(s, alternatives=k, robot=robot)
        except NoPathError:
            continue
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            plan_path(s, alternatives=k, robot=robot)
            times.append(time.perf_counter() - t0)
        length = optimize(s, plan(s, robot=robot).points, robot=robot)
        t0 = time.perf_counter()
        fastest = fastest_motion(s, plan(s, alternatives=k, robot=robot), robot=robot)
        end_to_end = time.perf_counter() - t0
        chosen = fastest.chosen
        default = next(c for c in fastest.candidates if c.default)
        rows.append(
            ClassRow(
                name=str(s.name),
                classes=len(planned.alternatives),
                plan_k_s=statistics.median(times),
                length_s=length.duration_s,
                time_s=fastest.optimized.duration_s,
                end_to_end_s=end_to_end,
                other_class=_signature(chosen) != _signature(default),
                other_elbow=chosen.elbows != default.elbows,
            )
        )
    return rows


def report(rows: list[ClassRow], k: int) -> str:
    """The per-scenario lines and the summary, with units."""
    lines = [
        f"{r.name:>20} classes {r.classes}  plan(k={k}) {r.plan_k_s * 1e3:6.2f} ms  "
        f"length {r.length_s:6.3f} s  time {r.time_s:6.3f} s  saved {100 * r.saved:5.1f} %"
        + ("  other class" if r.other_class else "")
        + ("  other elbow" if r.other_elbow else "")
        for r in rows
    ]
    saved = np.array([r.saved for r in rows])
    changed = [r for r in rows if r.other_class or r.other_elbow]
    gain = np.array([r.saved for r in changed]) if changed else np.zeros(1)
    lines += [
        f"scenarios {len(rows)}: plan time with k = {k}: median "
        f"{statistics.median(r.plan_k_s for r in rows) * 1e3:.2f} [ms], p95 "
        f"{np.percentile([r.plan_k_s for r in rows], 95) * 1e3:.2f} [ms]",
        f"--objective time end to end: median {statistics.median(r.end_to_end_s for r in rows):.3f}"
        f" [s], p95 {np.percentile([r.end_to_end_s for r in rows], 95):.3f} [s]",
        f"fastest motion in another class: {sum(r.other_class for r in rows)}, on the other "
        f"elbow: {sum(r.other_elbow for r in rows)}, either: {len(changed)} of {len(rows)}",
        f"time saved where it changed: median {100 * float(np.median(gain)):.1f} %, max "
        f"{100 * float(gain.max()):.1f} %; never slower: {bool(np.all(saved >= -1e-12))}",
    ]
    return "\n".join(lines)


@dataclass(frozen=True)
class ArmClassRow:
    """One version-2 scenario (times in s)."""

    name: str
    classes: int
    plan_1_s: float
    plan_k_s: float
    length_s: float
    time_s: float
    other_class: bool
    other_elbow: bool
    other_height: bool

    @property
    def saved(self) -> float:
        return 1.0 - self.time_s / self.length_s

    @property
    def ratio(self) -> float:
        return self.plan_k_s / self.plan_1_s


def run_arm(count: int, seed: int, *, k: int = 5, repeats: int = 3) -> list[ArmClassRow]:
    """Measure the version-2 scenarios that have a path (module docstring)."""
    robot = Scara()
    rows = []
    scenarios = random_scenarios3d(count, seed)
    for s in scenarios[:1]:  # warm-up
        fastest_arm_motion(s, plan_arm_path(s, alternatives=k, robot=robot), robot=robot)
    for s in scenarios:
        one = plan_arm_path(s, robot=robot)
        if not one.ok:
            continue
        times: dict[int, list[float]] = {1: [], k: []}
        for _ in range(repeats):
            for kk in (1, k):  # in turn, so that both see the same machine
                t0 = time.perf_counter()
                planned = plan_arm_path(s, alternatives=kk, robot=robot)
                times[kk].append(time.perf_counter() - t0)
        length = optimize_arm(s, one, robot=robot)
        fastest = fastest_arm_motion(s, planned, robot=robot)
        chosen = fastest.chosen
        default = next(c for c in fastest.candidates if c.default)
        rows.append(
            ArmClassRow(
                name=str(s.name),
                classes=len(planned.alternatives),
                plan_1_s=statistics.median(times[1]),
                plan_k_s=statistics.median(times[k]),
                length_s=length.duration_s,
                time_s=fastest.optimized.duration_s,
                other_class=_signature(chosen) != _signature(default),
                other_elbow=chosen.elbows != default.elbows,
                other_height=chosen.tip_z_m != default.tip_z_m,
            )
        )
    return rows


def report_arm(rows: list[ArmClassRow], k: int) -> str:
    """The version-2 part's lines and summary, with units."""
    lines = [
        f"{r.name:>20} classes {r.classes}  plan(k=1) {r.plan_1_s * 1e3:7.1f} ms  "
        f"plan(k={k}) {r.plan_k_s * 1e3:7.1f} ms  x{r.ratio:5.2f}  length {r.length_s:6.3f} s  "
        f"time {r.time_s:6.3f} s  saved {100 * r.saved:5.1f} %"
        + ("  other class" if r.other_class else "")
        + ("  other elbow" if r.other_elbow else "")
        + ("  other height" if r.other_height else "")
        for r in rows
    ]
    if not rows:
        return "version 2: no scenario with a path"
    ratios = np.array([r.ratio for r in rows])
    saved = np.array([r.saved for r in rows])
    changed = [r for r in rows if r.other_class or r.other_elbow or r.other_height]
    gain = np.array([r.saved for r in changed]) if changed else np.zeros(1)
    lines += [
        f"version 2, scenarios {len(rows)}: plan time with k = {k} over k = 1 (same process, in "
        f"turn): median x{float(np.median(ratios)):.2f}, p90 x{np.percentile(ratios, 90):.2f}, "
        f"max x{float(ratios.max()):.2f}; classes found: mean "
        f"{statistics.mean(r.classes for r in rows):.2f}",
        f"fastest motion in another class: {sum(r.other_class for r in rows)}, on another "
        f"elbow pair: {sum(r.other_elbow for r in rows)}, at another height: "
        f"{sum(r.other_height for r in rows)}, any: {len(changed)} of {len(rows)}",
        f"time saved where it changed: median {100 * float(np.median(gain)):.1f} %, max "
        f"{100 * float(gain.max()):.1f} %; never slower: {bool(np.all(saved >= -1e-12))}",
    ]
    return "\n".join(lines)


def main(count: int = 100, seed: int = 2023, k: int = 5) -> int:
    """Run the benchmark (the plane, then the whole arm) and print it."""
    print(report(run(count, seed, k=k), k))
    print(report_arm(run_arm(max(8, count // 4), seed, k=k), k))
    return 0
