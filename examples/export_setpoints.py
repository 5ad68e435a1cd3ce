"""Export certified joint set-points at a fixed controller period as CSV (for a PLC or drive).

    python examples/export_setpoints.py [SCENARIO.json] [--period 0.004] [--out setpoints.csv]
    python examples/export_setpoints.py examples/scenarios/cycle_standard.json --thermal enforce

It plans the scenario (``scara-tpp plan``) and exports the result for a drive in cyclic
synchronous position mode (``scara-tpp export --to csp``): one row per controller cycle with
position, velocity, acceleration and effort feed-forward per joint, units in the header; a
pick-and-place cycle is one stream (legs and rests in order) with ``leg`` and ``segment``
columns. The export certifies the motion the drive will run between the set-points (straight
segments, ``--drive-interpolation``) against every limit and the obstacles before it writes.
"""

import argparse
import sys
import tempfile
from pathlib import Path

from optimization.app.cli import main as scara_tpp

HERE = Path(__file__).resolve().parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=HERE / "scenarios" / "default.json")
    ap.add_argument("--period", default="0.004", help="controller period [s]")
    ap.add_argument("--out", type=Path, default=Path("setpoints.csv"))
    ap.add_argument("--thermal", choices=["report", "enforce"], default="report", help="cycles")
    ap.add_argument("--drive-interpolation", choices=["hold", "linear"], default="linear")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        result = Path(tmp) / "result.json"
        plan = ["plan", str(args.scenario), "--out", str(result), "--quiet"]
        status = scara_tpp([*plan, "--thermal", args.thermal])
        if status != 0:
            return status
        return scara_tpp(
            [
                "export",
                str(result),
                "--to",
                "csp",
                "--period",
                str(args.period),
                "--drive-interpolation",
                args.drive_interpolation,
                "--out",
                str(args.out),
            ]
        )


if __name__ == "__main__":
    sys.exit(main())
