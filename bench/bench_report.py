"""Time and size of the HTML report for a 5 s trajectory (1 ms samples), median of several runs.

Run from the repository root::

    .venv/bin/python bench/bench_report.py [--runs 7] [--duration 5.0]

Targets: write < 2 s, file < 5 MB (Meshcat's static viewer alone is ~2.2 MB).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from optimization import report
from tests.report.synthetic import example_data

T = TypeVar("T")


def _timed(fn: Callable[..., T], *args: Any) -> tuple[T, float]:
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--duration", type=float, default=5.0, help="trajectory length [s]")
    args = parser.parse_args()

    data = example_data(duration_s=args.duration)
    assert data.trajectory is not None
    samples = data.trajectory.t.size
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "report.html"
        _, cold = _timed(report.write_report, data, target)  # imports pydrake, matplotlib
        totals, scenes, figures = [], [], []
        for _ in range(args.runs):
            _, total = _timed(report.write_report, data, target)
            _, scene = _timed(report.meshcat_scene_html, data)
            _, figs = _timed(
                lambda: (
                    report._png(report._map_figure(data)),
                    report._png(report._joint_figure(data)),
                )
            )
            totals.append(total)
            scenes.append(scene)
            figures.append(figs)
        size = target.stat().st_size
        path_only = Path(tmp) / "path_only.html"
        report.write_report(example_data(with_trajectory=False), path_only)
        path_only_size = path_only.stat().st_size

    print(
        f"trajectory: {args.duration:.1f} s, {samples} samples, "
        f"{int(args.duration * report.ANIMATION_FPS) + 1} animation frames"
    )
    print(f"write_report, first call (cold imports): {cold:.3f} [s]")
    print(
        f"write_report, median of {args.runs}: {statistics.median(totals):.3f} [s] "
        f"(min {min(totals):.3f}, max {max(totals):.3f})"
    )
    print(
        f"  of which Meshcat scene: {statistics.median(scenes):.3f} [s], "
        f"figures: {statistics.median(figures):.3f} [s]"
    )
    print(
        f"report size: {size / 1e6:.2f} [MB] ({size} bytes); path-only: "
        f"{path_only_size / 1e6:.2f} [MB]"
    )


if __name__ == "__main__":
    main()
