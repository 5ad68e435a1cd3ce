"""Plan one scenario of the plane with TPP, optimise it into a certified trajectory, write the
result file and the report.

python examples/plan_and_optimize.py [SCENARIO.json] [--out-dir out]
"""

import argparse
from pathlib import Path

from optimization import result_document, solve, write_result
from optimization.app.report import write_report
from tpp import load_scenario

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "default.json")
    ap.add_argument("--out-dir", type=Path, default=Path("out"))
    args = ap.parse_args()

    scenario = load_scenario(args.scenario)
    solution = solve(scenario, "tpp", dt_s=0.01)  # NoPathError / CertificationError if none
    path, result = solution.planned, solution.outcome
    print(f"TPP path: {len(path.points)} waypoints, {path.length:.3f} m")
    print(
        f"trajectory: {result.duration_s:.3f} s [{result.status.value}], "
        f"{result.duration_ratio:.2f} x toppra's time-optimal duration"
    )
    margins = result.certificate.margins  # sampled slacks; the bounds between samples hold too
    print(
        f"certified at {result.certificate.dt_s * 1e3:.0f} ms: torque margin "
        f"{margins['effort']:.3f} (share of the limit), clearance margin "
        f"{margins['clearance_m'] * 1e3:.1f} mm"
    )

    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_result(args.out_dir / "result.json", result_document(solution))  # the documented JSON
    report = write_report(solution, args.out_dir / "report.html")
    print(f"wrote {args.out_dir / 'result.json'} and {report}")


if __name__ == "__main__":
    main()
