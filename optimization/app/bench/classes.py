"""Homotopy classes and elbow branches: plan time with alternatives, and what ``--objective
time`` gains over ``--objective length`` on the generator's scenarios.

``scara-tpp bench classes --count 100 --seed 2023`` prints, per scenario and summarised: the plan
time with ``alternatives=k`` (median of ``repeats`` runs after a warm-up), the number of classes
found, the certified duration of ``--objective length`` and of ``--objective time``, whether the
fastest motion is in another class than the shortest path's or on the other elbow branch, the
time saved, and the end-to-end time of ``--objective time``.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from optimization.plane.objective import fastest_motion
from optimization.plane.pipeline import optimize
from scara import Scara
from tpp import Candidate, NoPathError, plan, plan_path, random_scenarios

__all__ = ["ClassRow", "main", "run"]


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


def main(count: int = 100, seed: int = 2023, k: int = 5) -> int:
    """Run the benchmark and print it."""
    print(report(run(count, seed, k=k), k))
    return 0
