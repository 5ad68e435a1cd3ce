"""``scara-tpp replan RESULT.json NEW_SCENARIO.json --at T [--commit S] --out NEW.json``.

The arm follows RESULT's motion until the junction ``T + S``; NEW.json holds the whole motion
as executed (the old one up to the junction, then the new one) and a ``replan`` block
(:mod:`optimization.replan`). Exit 1 when even the fastest stop collides (``error: unavoidable:
link2 meets box_3 at t = 1.234 s``, nothing written); exit 2 for a result that does not belong
to the scenario or a ``T`` outside the motion. Unless ``--quiet``, one JSON object on stdout:
the ``replan`` block with the executed motion's ``duration`` (a cycle: its new cycle time).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from optimization.app.export_command import read_json
from optimization.app.usage import EXIT_FAILED, EXIT_OK, UsageError, check_writable, finite
from tpp.errors import ScenarioError

__all__ = ["add_replan", "replan_command"]

#: The longest commit a replan takes [s].
MAX_COMMIT_S = 60.0
_EXAMPLES = """examples:
  scara-tpp replan result.json cell_now.json --at 0.8 --out replanned.json
  scara-tpp replan result.json cell_now.json --at 0.8 --commit 0.1 --out replanned.json
"""


def add_replan(sub: Any, fmt: type[argparse.HelpFormatter]) -> None:
    """The ``replan`` command's options."""
    from optimization.replan import DEFAULT_COMMIT_S

    r = sub.add_parser(
        "replan",
        help="replan a motion under way in a changed cell (continue, keep, or stop safely)",
        description="Replan the motion of a result file from the state the arm is in at "
        "T + S, in the cell as it is now; write the whole motion as executed.",
        formatter_class=fmt,
        epilog=_EXAMPLES,
    )
    r.add_argument("result", metavar="RESULT.json", help="the motion being executed")
    r.add_argument("scenario", metavar="NEW_SCENARIO.json", help="the cell as it is now")
    r.add_argument(
        "--at",
        type=finite(float, low=0.0),
        required=True,
        metavar="T",
        help="the time along the motion when the change is known [s]",
    )
    r.add_argument(
        "--commit",
        type=finite(float, low=0.0, high=MAX_COMMIT_S),
        default=DEFAULT_COMMIT_S,
        metavar="S",
        help="how long the arm keeps the old motion while replanning (default "
        f"{DEFAULT_COMMIT_S} s)",
    )
    r.add_argument("--out", required=True, metavar="NEW.json", help="the replanned result file")
    r.add_argument("--quiet", action="store_true", help="print nothing on success")


def replan_command(args: argparse.Namespace) -> int:
    """Run ``scara-tpp replan`` (module docstring); the exit status."""
    import sys

    from optimization.replan import Outcome, replan
    from optimization.replan.document import replan_document
    from optimization.result import dumps_result
    from tpp.load import load_scenario
    from tpp.problem.files import write_atomic

    out = check_writable("--out", args.out)
    assert out is not None
    doc = read_json(args.result)
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        raise UsageError(f"{args.scenario}: {exc}") from None
    try:
        replanned = replan(doc, scenario, args.at, commit_s=args.commit)
    except ScenarioError as exc:
        raise UsageError(f"{args.result}: {exc}") from None
    if replanned.outcome is Outcome.UNAVOIDABLE:
        sys.stderr.write(f"error: unavoidable: {replanned.collision}\n")
        return EXIT_FAILED
    result = replan_document(replanned, doc)
    write_atomic(out, dumps_result(result))
    if not args.quiet:  # the motion's duration, or the cycle's time
        duration = result.get("cycle_time_s", result.get("trajectory", {}).get("duration"))
        print(json.dumps({**replanned.block(), "duration": duration}))
    return EXIT_OK
