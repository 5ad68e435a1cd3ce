"""Time and size of the HTML report for a 5 s trajectory (1 ms samples), median of several runs.

``scara-tpp bench report [--runs 7]``. Targets: write < 2 s, file < 5 MB (Meshcat's static
viewer alone is ~2.2 MB). The input is the synthetic plane solution
(:func:`optimization.app.report.synthetic_solution`); the report plans the other two methods
itself, which the total includes.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from optimization.app import report
from optimization.app.report import plane_scene, synthetic_solution
from optimization.app.report.content import figure
from optimization.app.report.joints import joint_figure, plane_rows
from optimization.app.report.plane_map import map_figure
from optimization.app.report.plane_view import plane_view
from scara import Scara

__all__ = ["main"]

T = TypeVar("T")


def _timed(fn: Callable[..., T], *args: Any) -> tuple[T, float]:
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def main(runs: int = 7, duration_s: float = 5.0) -> int:
    """Write the report of a synthetic ``duration_s`` trajectory ``runs`` times; print the
    median times and the size."""
    solution = synthetic_solution(duration_s=duration_s)
    assert solution.outcome is not None and solution.outcome.trajectory is not None
    traj, limits = solution.outcome.trajectory, solution.outcome.limits
    robot = Scara()
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "report.html"
        _, cold = _timed(report.write_report, solution, target)  # imports pydrake, matplotlib
        view = plane_view(solution, robot)
        totals, scenes, figure_times = [], [], []
        for _ in range(runs):
            _, total = _timed(report.write_report, solution, target)
            _, scene = _timed(plane_scene.plane_scene_html, view)
            _, figs = _timed(
                lambda: (
                    figure("map", map_figure(view)),
                    figure(
                        "joints",
                        joint_figure(traj.t, plane_rows(traj, limits), title="", height_in=10.0),
                    ),
                )
            )
            totals.append(total)
            scenes.append(scene)
            figure_times.append(figs)
        size = target.stat().st_size
        path_only = Path(tmp) / "path_only.html"
        report.write_report(synthetic_solution(with_trajectory=False), path_only)
        path_only_size = path_only.stat().st_size

    print(
        f"trajectory: {duration_s:.1f} s, {traj.num_samples} samples, "
        f"{int(duration_s * report.ANIMATION_FPS) + 1} animation frames"
    )
    print(f"write_report, first call (cold imports): {cold:.3f} [s]")
    print(
        f"write_report, median of {runs}: {statistics.median(totals):.3f} [s] "
        f"(min {min(totals):.3f}, max {max(totals):.3f})"
    )
    print(
        f"  of which Meshcat scene: {statistics.median(scenes):.3f} [s], "
        f"figures: {statistics.median(figure_times):.3f} [s]"
    )
    print(
        f"report size: {size / 1e6:.2f} [MB] ({size} bytes); path-only: "
        f"{path_only_size / 1e6:.2f} [MB]"
    )
    return 0
