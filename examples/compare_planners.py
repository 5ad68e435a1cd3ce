"""Compare TPP, TPP* and PRM on one scenario: length against the exact optimum, points, time.

python examples/compare_planners.py [SCENARIO.json] [--seeds 5]
"""

import argparse
from pathlib import Path

from tpp import PlanStatus, load_scenario, path_metrics, plan_path
from tpp.plane.visibility import shortest_path

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "default.json")
    ap.add_argument("--seeds", type=int, default=5, help="PRM seeds to try (PRM is random)")
    args = ap.parse_args()

    scenario = load_scenario(args.scenario)
    optimum, _ = shortest_path(scenario)
    print(f"exact shortest path: {optimum * 100:.2f} cm")
    print(
        f"{'method':10} {'seed':>4} {'length [cm]':>12} {'/ optimum':>10} {'points':>7} "
        f"{'paper pts':>9} {'max jerk [deg/s^3]':>19} {'time [ms]':>10}"
    )
    runs = [("tpp", 0), ("tpp-star", 0)] + [("prm", seed) for seed in range(args.seeds)]
    for method, seed in runs:
        result = plan_path(scenario, method, seed=seed)
        if result.status is not PlanStatus.OK:
            print(f"{method:10} {seed:>4}  {result.status.value}: {result.message}")
            continue
        paper = plan_path(scenario, method, seed=seed, waypoints="paper")
        m = path_metrics(paper.points, paper.space.checker.robot, compute_time_s=0.0)
        print(
            f"{method:10} {seed:>4} {result.length * 100:12.2f} {result.length / optimum:10.3f} "
            f"{len(result.points):7d} {m['points']:9d} {m['max_jerk_deg_s3']:19.2f} "
            f"{result.compute_time_s * 1e3:10.2f}"
        )


if __name__ == "__main__":
    main()
