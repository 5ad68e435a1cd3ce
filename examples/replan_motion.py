"""Replan a motion under way when the cell changes: a box is dropped on the rest of the path.

    python examples/replan_motion.py [--at 0.2] [--out replanned.json]

It plans the default scenario, then, as a camera would report it at ``--at`` seconds into the
motion, adds a box where the tool will be 1.2 s after the start, and asks the Python API
(``optimization.replan.replan``) what to do from the arm's exact state 50 ms later: keep the
motion, continue around the box, stop safely, or (too late) say what will be hit and when. It
prints the answer and writes the whole motion as executed (``--out``), which
``scara-tpp export`` turns into set-points.
"""

import argparse
import copy
import json
import sys
from pathlib import Path

from optimization import result_document, solve
from optimization.replan import replan
from optimization.replan.document import replan_document
from optimization.result import write_result
from tpp import load_scenario
from tpp.load import parse_scenario

HERE = Path(__file__).resolve().parent
#: The box: where the default motion's tool point is 1.2 s after the start.
BOX = {"type": "circle", "center": [0.3467, 0.2289], "radius": 0.015, "id": "box"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--at", type=float, default=0.2, help="when the box is seen [s]")
    ap.add_argument("--out", type=Path, default=Path("replanned.json"))
    args = ap.parse_args()
    scenario = load_scenario(HERE / "scenarios" / "default.json")
    doc = result_document(solve(scenario))
    cell = copy.deepcopy(doc["scenario"])
    cell["obstacles"].append(BOX)
    answer = replan(doc, parse_scenario(cell), args.at)
    print(f"{answer.outcome.value}: {answer.reason}")
    if answer.motion is None:
        return 1
    print(
        f"motion as executed: {answer.motion.duration_s:.3f} s (was "
        f"{doc['trajectory']['duration']:.3f} s), new motion from t = {answer.junction_s:.3f} s, "
        f"computed in {answer.plan_time_s * 1e3:.0f} ms"
    )
    write_result(args.out, replan_document(answer, doc))
    print(f"wrote {args.out}")
    print(json.dumps(answer.block()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
