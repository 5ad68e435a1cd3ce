"""Plan the whole arm in 3-D (a version-2 scenario): the path in configuration space, one map per
quill height, then a certified three-joint trajectory; print each body's clearance.

python examples/plan_arm.py [SCENARIO.json] [--out result.json]
"""

import argparse
from pathlib import Path

from optimization import result_document, solve, write_result
from tpp import load_scenario

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "arm_low_block.json")
    ap.add_argument("--out", type=Path, default=Path("arm_result.json"))
    args = ap.parse_args()

    scenario = load_scenario(args.scenario)  # version 2: obstacle heights, the tool tip's z
    solution = solve(scenario, "tpp")
    plan, motion = solution.planned, solution.outcome
    print(
        f"path: {len(plan.q)} joint waypoints [theta1, theta2, d3], traverse at "
        f"z = {plan.tip_z_m:.3f} m, elbows {plan.elbows[0]:+d}/{plan.elbows[1]:+d}"
    )
    print(f"trajectory: {motion.duration_s:.3f} s [{motion.route.value}], certified")
    for body, clearance in motion.certificate.group("clearance_m").items():
        print(f"  {body}: {clearance * 1e3:.1f} mm beyond the safety margin, at every instant")
    write_result(args.out, result_document(solution))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
