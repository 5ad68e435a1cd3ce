"""Export certified joint set-points at a fixed controller period as CSV (for a PLC or drive).

    python examples/export_setpoints.py [SCENARIO.json] [--period 0.004] [--out setpoints.csv]
    python examples/export_setpoints.py examples/scenarios/cycle_standard.json --thermal enforce

Every row is one controller cycle; the trajectory was certified at 1 ms against the joint,
velocity, acceleration, jerk and torque limits and the obstacles' true shapes before export.
A pick-and-place cycle (a version-2 scenario with a ``cycle``) gives one file for the whole
cycle, three joints, with a ``leg`` and a ``segment`` column (``move`` or ``dwell``) marking the
legs' and dwells' boundaries (each boundary instant is a row of its own).
"""

import argparse
import csv
import io
import math
from pathlib import Path

from optimization.plane.pipeline import optimize
from tpp import load_scenario, plan
from tpp.problem.files import write_atomic

HERE = Path(__file__).resolve().parent
HEADER = [
    "t [s]",
    "theta1 [rad]",
    "theta2 [rad]",
    "omega1 [rad/s]",
    "omega2 [rad/s]",
    "alpha1 [rad/s^2]",
    "alpha2 [rad/s^2]",
    "tau1 [N m]",
    "tau2 [N m]",
    "x [m]",
    "y [m]",
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "default.json")
    ap.add_argument("--period", type=float, default=0.004, help="controller period [s]")
    ap.add_argument("--out", type=Path, default=Path("setpoints.csv"))
    ap.add_argument("--thermal", choices=["report", "enforce"], default="report", help="cycles")
    args = ap.parse_args()
    if not (math.isfinite(args.period) and args.period > 0):
        ap.error(f"--period must be a positive number of seconds, got {args.period}")

    scenario = load_scenario(args.scenario)
    if getattr(scenario, "cycle", None) is not None:
        export_cycle(scenario, args.period, args.out, args.thermal)
        return
    result = optimize(scenario, plan(scenario, method="tpp").points, dt_s=args.period)
    traj = result.trajectory
    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow(HEADER)
    for k in range(traj.num_samples):
        writer.writerow(
            [f"{traj.t[k]:.6f}"]
            + [f"{v:.9f}" for v in (*traj.q[k], *traj.qd[k], *traj.qdd[k])]
            + [f"{v:.6f}" for v in (*traj.tau[k], *traj.ee[k])]
        )
    write_atomic(args.out, text.getvalue())  # never a half-written file for the controller
    print(
        f"wrote {traj.num_samples} set-points every {args.period * 1e3:g} ms "
        f"({traj.duration_s:.3f} s, certified) to {args.out}"
    )


def export_cycle(scenario, period_s: float, out: Path, thermal: str) -> None:
    """The set-points of a whole pick-and-place cycle (module docstring)."""
    from optimization.cycle.plan import plan_cycle, thermal_legs
    from optimization.cycle.setpoints import SetpointLeg, cycle_setpoints_csv
    from scara import Scara

    robot = Scara()
    result = plan_cycle(scenario, robot=robot, thermal=thermal)
    dwell = [lm.leg.end.dwell_s for lm in result.legs]
    if result.extra_dwell_s > 0:  # the thermal fix rests where the least weight is held
        held = [leg.dwell_carried_kg for leg in thermal_legs(result.legs, robot)]
        dwell[held.index(min(held))] += result.extra_dwell_s
    legs = [
        SetpointLeg(lm.leg.start.id, lm.leg.end.id, lm.optimized.motion, lm.optimized.limits, d)
        for lm, d in zip(result.legs, dwell, strict=True)
    ]
    write_atomic(out, cycle_setpoints_csv(legs, robot, period_s))
    print(
        f"wrote the set-points of a {result.cycle_time_s:.3f} s cycle of {len(legs)} legs every "
        f"{period_s * 1e3:g} ms (certified; RMS efforts "
        f"{'hold' if result.thermal.ok else 'exceed the rated ones'}) to {out}"
    )


if __name__ == "__main__":
    main()
