"""``scara-tpp export RESULT.json --to FORMAT --out FILE``: a result file for its controller.

The formats (:mod:`optimization.export`): ``ros2`` (a bag of ROS 2 ``JointTrajectory``
messages, MCAP), ``ros2-yaml`` (the same messages as YAML for ``ros2 topic pub``) and ``csp``
(set-points per controller cycle, CSV). Each export rebuilds the motion its consumer will run
from exactly what it writes and certifies it; when that fails it exits 1 naming the limit and
the time and writes nothing. Unless ``--quiet``, one JSON object on stdout says what was
checked: ``{"ok", "points", "max_position_error", "max_velocity_error", "checks"}``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from optimization.app.usage import EXIT_FAILED, EXIT_OK, UsageError, check_writable, finite
from tpp.errors import ScenarioError
from tpp.problem.files import write_atomic

__all__ = ["add_export", "export_command", "read_json"]

FORMATS = ("ros2", "ros2-yaml", "csp")
#: The shortest and longest controller period a CSP export takes [s].
MIN_PERIOD_S, MAX_PERIOD_S = 1e-5, 1.0
#: The most rows a CSP export writes (as many as a result file's samples).
MAX_ROWS = 1_000_000
_EXAMPLES = """examples:
  scara-tpp export result.json --to ros2 --out motion_bag
  scara-tpp export result.json --to ros2-yaml --out motion.yaml
  scara-tpp export result.json --to csp --period 0.002 --drive-interpolation hold --out sp.csv
"""


def add_export(sub: Any, fmt: type[argparse.HelpFormatter]) -> None:
    """The ``export`` command's options."""
    from optimization.export.ros2 import DEFAULT_TOPIC, FIELDS

    e = sub.add_parser(
        "export",
        help="export a result for a controller (ROS 2 bag or YAML, CSP set-points), certified "
        "as executed",
        description="Export a result file (version 1, version 2, a cycle) for its controller, "
        "and certify the motion the controller will run from exactly what is written.",
        formatter_class=fmt,
        epilog=_EXAMPLES,
    )
    e.add_argument("result", metavar="RESULT.json", help="a result file of scara-tpp plan")
    e.add_argument("--to", choices=FORMATS, required=True, help="the format")
    e.add_argument(
        "--out", required=True, metavar="FILE", help="the file (ros2: the bag's directory)"
    )
    e.add_argument(
        "--fields",
        choices=list(FIELDS),
        default=None,
        help="ros2, ros2-yaml: what every point carries (default "
        "positions,velocities,accelerations)",
    )
    e.add_argument("--topic", default=None, help=f"ros2: the topic (default {DEFAULT_TOPIC})")
    e.add_argument(
        "--period",
        type=finite(float, low=MIN_PERIOD_S, high=MAX_PERIOD_S),
        default=None,
        metavar="SECONDS",
        help="csp: the controller cycle (default 0.001)",
    )
    e.add_argument(
        "--drive-interpolation",
        choices=["hold", "linear"],
        default=None,
        help="csp: how the drive moves between two set-points (default linear)",
    )
    e.add_argument("--quiet", action="store_true", help="print nothing on success")


def _refuse(args: argparse.Namespace) -> None:
    """Options that do not apply to the format."""
    given = {
        "--fields": args.fields is not None,
        "--topic": args.topic is not None,
        "--period": args.period is not None,
        "--drive-interpolation": args.drive_interpolation is not None,
    }
    applies = {
        "ros2": {"--fields", "--topic"},
        "ros2-yaml": {"--fields"},
        "csp": {"--period", "--drive-interpolation"},
    }[args.to]
    for option, present in given.items():
        if present and option not in applies:
            raise UsageError(f"{option}: does not apply to --to {args.to}")
    if args.topic is not None and not (args.topic.startswith("/") and len(args.topic) > 1):
        raise UsageError(f"--topic: must be an absolute ROS 2 topic name, got {args.topic!r}")


def _out(args: argparse.Namespace) -> Path:
    if args.to != "ros2":
        path = check_writable("--out", args.out)
        assert path is not None
        return path
    path = Path(args.out)
    if path.exists() or path.is_symlink():
        raise UsageError(
            f"--out: {args.out} exists (a bag is a directory the export creates: remove it or "
            "name another)"
        )
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"--out: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise UsageError(f"--out: directory {str(parent)!r} is not writable")
    return path


def read_json(path: str) -> Any:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UsageError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise UsageError(f"{path}: is a directory") from None
    except UnicodeDecodeError:
        raise UsageError(f"{path}: not UTF-8 text") from None
    except OSError as exc:
        raise UsageError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise UsageError(f"{path}: nested too deeply") from None


def export_command(args: argparse.Namespace) -> int:
    """Run ``scara-tpp export`` (module docstring); the exit status."""
    _refuse(args)
    out = _out(args)
    doc = read_json(args.result)
    from optimization.export.source import read_result

    try:
        source = read_result(doc)
    except ScenarioError as exc:
        raise UsageError(f"{args.result}: {exc}") from None
    if args.to == "csp":
        report, write = _csp(args, source)
    else:
        report, write = _ros2(args, source)
    if not report["ok"]:
        import sys

        sys.stderr.write(f"error: the executed motion is not certified: {report['failure']}\n")
        return EXIT_FAILED
    write(out)
    if not args.quiet:
        print(json.dumps(report, allow_nan=False))
    return EXIT_OK


def _csp(args: argparse.Namespace, source: Any) -> tuple[dict[str, Any], Any]:
    from optimization.export.csp import check_csp, csp_stream, csp_text
    from optimization.result.common import finite_or_none

    period = args.period if args.period is not None else 0.001
    interpolation = args.drive_interpolation or "linear"
    total = sum(p.duration_s + p.dwell_after_s for p in source.pieces)
    if total / period > MAX_ROWS:
        raise UsageError(
            f"--period: {period:g} s gives more than {MAX_ROWS} rows for {total:.3f} s of motion"
        )
    stream = csp_stream(source, period)
    checked = check_csp(source, stream, interpolation)
    clearance = checked.checks["clearance_m"]
    assert isinstance(clearance, dict)
    checked.checks["clearance_m"] = {k: finite_or_none(v) for k, v in clearance.items()}
    report = {
        "ok": checked.failure is None,
        "format": "csp",
        "points": int(stream.t.size),
        "period": period,
        "drive_interpolation": interpolation,
        "max_position_error": checked.max_position_error,
        "max_velocity_error": checked.max_velocity_error,
        "checks": checked.checks,
        "failure": checked.failure,
    }
    text = csp_text(source, stream) if checked.failure is None else ""
    return report, lambda out: write_atomic(out, text)


def _ros2(args: argparse.Namespace, source: Any) -> tuple[dict[str, Any], Any]:
    from optimization.export.ros2 import (
        DEFAULT_TOPIC,
        FIELDS,
        choose_points,
        max_errors,
        messages_yaml,
        point_counts,
        write_bag,
    )
    from optimization.export.source import smallest_clearances
    from optimization.result.common import finite_or_none

    if args.to == "ros2":
        try:
            import rosbags  # noqa: F401
        except ImportError:
            raise UsageError("--to ros2: needs rosbags (pip install 'scara-tpp[ros]')") from None
    fields = args.fields or "positions,velocities,accelerations"
    chosen = choose_points(source, FIELDS[fields])
    report: dict[str, Any] = {"ok": chosen.failure is None, "format": args.to, "fields": fields}
    if chosen.failure is not None:
        report["failure"] = chosen.failure
        return report, None
    written, candidates = point_counts(chosen)
    pos, vel = max_errors(source, chosen)
    certs = [source.certificate(p, m) for p, m in zip(source.pieces, chosen.executed, strict=True)]
    report.update(
        points=written,
        messages=[
            {"label": m.label, "points": int(m.t.size), "of": m.candidates} for m in chosen.messages
        ],
        max_position_error=pos,
        max_velocity_error=vel,
        checks={
            "limit_ratios": {
                name: max(max(c.ratios.get(name, (0.0,))) for c in certs)
                for name in ("velocity", "acceleration", "jerk", "effort")
            },
            "clearance_m": {k: finite_or_none(v) for k, v in smallest_clearances(certs).items()},
            "candidates": candidates,
        },
    )
    if args.to == "ros2":
        topic = args.topic or DEFAULT_TOPIC
        report["topic"] = topic
        return report, lambda out: write_bag(source, chosen, out, topic)
    text = messages_yaml(source, chosen)
    return report, lambda out: write_atomic(out, text)
