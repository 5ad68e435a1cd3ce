"""Plan and time a pick-and-place cycle: every leg an arch (the quill's rise and descent
overlapping the traverse), the cycle time, and the motors' thermal check.

python examples/plan_cycle.py [CYCLE.json] [--thermal enforce] [--out result.json]
"""

import argparse
from pathlib import Path

from optimization import result_document, solve, write_result
from tpp import load_scenario

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "cycle_standard.json")
    ap.add_argument("--thermal", choices=["report", "enforce"], default="report")
    ap.add_argument("--out", type=Path, default=Path("cycle_result.json"))
    args = ap.parse_args()

    scenario = load_scenario(args.scenario)  # version 2 with a "cycle": stations in order
    solution = solve(scenario, thermal=args.thermal)
    cycle = solution.cycle
    for lm in cycle.legs:
        print(
            f"{lm.leg.label}: {lm.duration_s:.3f} s, traverse at z = {lm.plan.tip_z_m:.3f} m, "
            f"carrying {lm.leg.payload_kg:g} kg"
        )
    rms = ", ".join(f"{r:.2f}" for r in cycle.thermal.ratio)
    print(f"cycle time {cycle.cycle_time_s:.3f} s; RMS effort / rated per joint: {rms}")
    write_result(args.out, result_document(solution))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
