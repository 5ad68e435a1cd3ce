"""Benchmark of the optimisation stage: path -> certified trajectory.

``run(scenarios, paths)`` optimises every (scenario, path) pair, prints each case and the summary
(:mod:`optimization.bench` does the work; ``scara-tpp bench optimize`` uses it too) and returns
the rows and the summary. ``main()`` runs it on random scenarios built here (six random obstacles
on the paper's 60 x 60 cm map, a straight path or the shortest clear one-waypoint path), or with
``--planner tpp`` on the generator's scenarios planned by TPP. Targets: median end-to-end
<= 0.5 s, duration / toppra-optimal ratio median <= 1.2 and max <= 1.6, 100 % certified.

Usage::

    .venv/bin/python bench/bench_optimize.py --count 30 --seed 1
    .venv/bin/python bench/bench_optimize.py --count 100 --seed 2023 --planner tpp
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from optimization import bench
from optimization.bench import Row
from optimization.pipeline import optimize
from scara import Scara, reachable
from tpp.geometry import ObstacleField
from tpp.scenario import Circle, MapSpec, Polygon, Rectangle, Scenario

Array = NDArray[np.float64]


def _free(scenario: Scenario, field: ObstacleField, robot: Scara, p: Array) -> Array:
    lo = np.asarray(scenario.map.origin)
    hi = lo + np.asarray(scenario.map.size)
    inside = np.all((p >= lo) & (p <= hi), axis=-1)
    clear = field.distance(p) >= scenario.safety_margin_m
    rho = np.hypot(p[..., 0], p[..., 1])
    annulus = (rho >= robot.r_min_m + 1e-3) & (rho <= robot.r_max_m - 1e-3)
    return np.asarray(inside & clear & annulus & reachable(robot, p))


def _path_ok(scenario: Scenario, field: ObstacleField, robot: Scara, path: Array) -> bool:
    if field.polyline_distance(path) < scenario.safety_margin_m:
        return False
    dense = [path[0][None, :]]
    for a, b in itertools.pairwise(path):
        lam = np.linspace(0.0, 1.0, 200)[1:, None]
        dense.append(a + lam * (b - a))
    pts = np.vstack(dense)
    rho = np.hypot(pts[:, 0], pts[:, 1])
    lo = np.asarray(scenario.map.origin)
    hi = lo + np.asarray(scenario.map.size)
    return bool(
        np.all(rho >= robot.r_min_m + 1e-3)
        and np.all(rho <= robot.r_max_m - 1e-3)
        and np.all((pts >= lo) & (pts <= hi))
    )


def random_case(
    rng: np.random.Generator, robot: Scara, *, name: str, margin_m: float = 0.04
) -> tuple[Scenario, Array] | None:
    """Return a random scenario and a clear path (straight or one waypoint), or None."""
    obstacles: list[Circle | Rectangle | Polygon] = []
    for _ in range(6):
        kind = rng.integers(3)
        c = (float(rng.uniform(0.05, 0.55)), float(rng.uniform(0.05, 0.55)))
        if kind == 0:
            obstacles.append(Circle(c, float(rng.uniform(0.015, 0.04))))
        elif kind == 1:
            size = (float(rng.uniform(0.02, 0.07)), float(rng.uniform(0.02, 0.07)))
            obstacles.append(Rectangle(c, size, float(rng.uniform(0, math.pi))))
        else:
            ang = np.sort(rng.uniform(0, 2 * math.pi, 3))
            rad = rng.uniform(0.015, 0.04, 3)
            verts = tuple(
                (c[0] + float(r * math.cos(a)), c[1] + float(r * math.sin(a)))
                for r, a in zip(rad, ang, strict=True)
            )
            obstacles.append(Polygon(verts))
    base = Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=margin_m,
        start=(0.0, 0.0),
        goal=(0.0, 0.0),
        obstacles=tuple(obstacles),
        name=name,
    )
    field = ObstacleField.from_scenario(base)
    cand = rng.uniform(0.0, 0.6, size=(400, 2))
    free = cand[_free(base, field, robot, cand)]
    if free.shape[0] < 2:
        return None
    for _ in range(20):
        i, j = rng.choice(free.shape[0], 2, replace=False)
        start, goal = free[i], free[j]
        if np.linalg.norm(goal - start) < 0.2:
            continue
        scenario = Scenario(
            map=base.map,
            safety_margin_m=margin_m,
            start=(float(start[0]), float(start[1])),
            goal=(float(goal[0]), float(goal[1])),
            obstacles=base.obstacles,
            name=name,
        )
        straight = np.array([start, goal])
        if _path_ok(scenario, field, robot, straight):
            return scenario, straight
        xs = np.arange(0.005, 0.6, 0.01)
        grid = np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
        grid = grid[_free(scenario, field, robot, grid)]
        order = np.argsort(
            np.linalg.norm(grid - start, axis=1) + np.linalg.norm(grid - goal, axis=1)
        )
        for k in order[:400]:
            path = np.array([start, grid[k], goal])
            if _path_ok(scenario, field, robot, path):
                return scenario, path
    return None


def random_cases(count: int, seed: int, robot: Scara | None = None) -> list[tuple[Scenario, Array]]:
    """Return ``count`` random (scenario, path) pairs, deterministic in ``seed``."""
    robot = robot or Scara()
    rng = np.random.default_rng(seed)
    out: list[tuple[Scenario, Array]] = []
    while len(out) < count:
        case = random_case(rng, robot, name=f"random-{seed}-{len(out)}")
        if case is not None:
            out.append(case)
    return out


def run(
    scenarios: Sequence[Scenario], paths: Sequence[Array], *, robot: Scara | None = None
) -> tuple[list[Row], dict[str, float]]:
    """Optimise every path, print each case and the summary; return the rows and the summary."""
    rows = bench.run(scenarios, paths, robot=robot)
    print(bench.report(rows), flush=True)
    return rows, bench.summarise(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark on random scenarios with clear straight or one-waypoint paths."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=30)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--torque", type=float, nargs=2, default=None, help="torque limits [N m] (default: spec)"
    )
    parser.add_argument(
        "--planner",
        choices=["none", "tpp", "tpp-star", "prm"],
        default="none",
        help="plan the generator's scenarios with this method instead of the built-in cases",
    )
    args = parser.parse_args(argv)
    robot = (
        Scara() if args.torque is None else dataclasses.replace(Scara(), torque=tuple(args.torque))
    )
    if args.planner != "none":
        from tpp import plan, random_scenarios

        scenarios = random_scenarios(args.count, args.seed)
        cases = [(s, plan(s, args.planner).points) for s in scenarios]
    else:
        cases = random_cases(args.count, args.seed, robot)
    # Build the Drake model and import toppra before timing (one-off costs).
    optimize(*cases[0], robot=robot)
    run([c[0] for c in cases], [c[1] for c in cases], robot=robot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
