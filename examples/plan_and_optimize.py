"""Plan one scenario with TPP, optimise it into a certified trajectory, write result and report.

python examples/plan_and_optimize.py [SCENARIO.json] [--out-dir out]
"""

import argparse
from pathlib import Path

from optimization.app.report import ReportData, write_report
from optimization.plane.pipeline import optimize
from optimization.result import result_document, write_result
from tpp import load_scenario, plan

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "default.json")
    ap.add_argument("--out-dir", type=Path, default=Path("out"))
    args = ap.parse_args()

    scenario = load_scenario(args.scenario)
    path = plan(scenario, method="tpp")  # raises tpp.NoPathError if there is none
    print(f"TPP path: {len(path.points)} waypoints, {path.length:.3f} m")

    result = optimize(scenario, path.points, dt_s=0.01)  # certified, or CertificationError
    cert = result.certificate
    print(
        f"trajectory: {result.duration_s:.3f} s [{result.status.value}], "
        f"{result.duration_ratio:.2f} x toppra's time-optimal duration"
    )
    print(
        f"certified at {cert.dt_s * 1e3:.0f} ms: torque margin {cert.margins['effort']:.3f} N m, "
        f"clearance margin {cert.margins['clearance_m'] * 1e3:.1f} mm"
    )

    doc = result_document(path, robot=result.robot, optimized=result)  # the documented JSON
    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_result(args.out_dir / "result.json", doc)
    report = write_report(
        ReportData.from_result_json(
            scenario,
            doc,
            roadmap=path.roadmap,
            corridor=(result.corridor.centers, result.corridor.radii),
        ),
        args.out_dir / "report.html",
    )
    print(f"wrote {args.out_dir / 'result.json'} and {report}")


if __name__ == "__main__":
    main()
