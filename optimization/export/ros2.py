"""ROS 2 ``trajectory_msgs/msg/JointTrajectory`` messages, as a bag (MCAP) or as YAML.

ROS 2's ``joint_trajectory_controller`` joins two points by the spline their fields allow:
linear with positions only, a cubic with velocities, a quintic with accelerations too. The
export chooses the points among the certified trajectory's (its samples and knots: the ends and
the knots always), as few as it can while the motion the controller will run through them, at
the requested fields, passes the certificate of a planned motion
(:class:`~optimization.export.executed.Interpolated`; :meth:`Source.certificate`): all of them
first (when even that spline fails, the export says why), then every ``s``-th with the largest
stride ``s`` whose spline still passes, found by bisection.

With positions only the velocity jumps at every point (at the start from rest), with velocities
the acceleration does: an unbounded acceleration or jerk, which no point set avoids; the export
says so (the joint, the time, the size of the jump) and writes nothing.

The bag is written with ``rosbags`` (``pip install 'scara-tpp[ros]'``), which needs no ROS
installation; a cycle gives one message per leg, in leg order, each stamped in the bag at the
time its leg starts on the cycle's clock (the rest before it included).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from optimization.export.executed import Interpolated
from optimization.export.source import Piece, Source

__all__ = ["FIELDS", "RosPoints", "choose_points", "messages_yaml", "write_bag"]

Array = NDArray[np.float64]
#: The ``--fields`` choices and the degree of the controller's spline for each.
FIELDS = {
    "positions": 1,
    "positions,velocities": 3,
    "positions,velocities,accelerations": 5,
}
DEFAULT_TOPIC = "/scara_controller/joint_trajectory"
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
_ORDER_NAMES = {1: ("velocity", "acceleration"), 2: ("acceleration", "jerk")}


@dataclass(frozen=True)
class RosPoints:
    """One message's points: ``t`` from 0, and what each carries (``qd``, ``qdd`` empty when
    the fields leave them out)."""

    label: str
    start_s: float
    t: Array
    q: Array
    qd: Array
    qdd: Array
    candidates: int


@dataclass(frozen=True)
class Chosen:
    """The messages, or the reason none passes; the certificate of each executed leg."""

    messages: tuple[RosPoints, ...]
    failure: str | None
    executed: tuple[Interpolated, ...]


def _executed(piece: Piece, idx: NDArray[np.int64], degree: int) -> Interpolated:
    ref = piece.reference
    return Interpolated.through(ref.t[idx], ref.q[idx], ref.qd[idx], ref.qdd[idx], degree)


def _subset(piece: Piece, stride: int) -> NDArray[np.int64]:
    n = piece.reference.t.size
    keep = np.zeros(n, dtype=bool)
    keep[::stride] = True
    if piece.required is not None:
        keep |= piece.required
    keep[[0, -1]] = True
    return np.flatnonzero(keep)


def _jump_failure(motion: Interpolated, label: str) -> str | None:
    jumps = motion.jumps()
    if not jumps:
        return None
    worst = max(jumps, key=lambda j: j.size)
    rate, unbounded = _ORDER_NAMES[worst.order]
    unit = ("rad/s", "rad/s^2") if worst.joint < 2 else ("m/s", "m/s^2")
    return (
        f"{label}the controller's {'linear' if worst.order == 1 else 'cubic'} interpolation "
        f"jumps joint {worst.joint + 1}'s {rate} by {worst.size:.6g} {unit[worst.order - 1]} at "
        f"t = {worst.t_s:.4f} s: its {unbounded} is unbounded (export with --fields "
        "positions,velocities,accelerations)"
    )


def choose_points(source: Source, degree: int) -> Chosen:
    """The fewest points per motion that the controller's spline of ``degree`` keeps
    certified (module docstring)."""
    messages, executed = [], []
    start = 0.0
    for piece in source.pieces:
        label = f"{piece.label}: " if source.is_cycle else ""
        n = piece.reference.t.size

        def passes(
            stride: int, piece: Piece = piece, label: str = label
        ) -> tuple[bool, str | None, Interpolated]:
            motion = _executed(piece, _subset(piece, stride), degree)
            jump = _jump_failure(motion, label)
            if jump is not None:
                return False, jump, motion
            cert = source.certificate(piece, motion)
            return cert.ok, (label + cert.failures[0]) if cert.failures else None, motion

        ok, why, motion = passes(1)
        if not ok:
            return Chosen((), why, ())
        lo, hi = 1, max(1, n - 1)
        best = motion
        while lo < hi:  # the largest stride that passes (assumed monotone; each is checked)
            mid = (lo + hi + 1) // 2
            ok, _, motion = passes(mid)
            if ok:
                lo, best = mid, motion
            else:
                hi = mid - 1
        messages.append(
            RosPoints(
                piece.label,
                start,
                best.t.copy(),
                best.q.copy(),
                best.qd.copy() if degree >= 3 else np.zeros((0, source.dof)),
                best.qdd.copy() if degree >= 5 else np.zeros((0, source.dof)),
                n,
            )
        )
        executed.append(best)
        start += piece.duration_s + piece.dwell_after_s
    return Chosen(tuple(messages), None, tuple(executed))


def _duration(t: float) -> tuple[int, int]:
    """``builtin_interfaces/Duration`` of ``t`` seconds: whole seconds and nanoseconds."""
    ns = round(t * 1e9)
    return ns // 1_000_000_000, ns % 1_000_000_000


def _typestore():  # type: ignore[no-untyped-def]
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _message(store, names: tuple[str, ...], pts: RosPoints):  # type: ignore[no-untyped-def]
    types = store.types
    empty = np.zeros(0, dtype=np.float64)
    points = []
    for k in range(pts.t.size):
        sec, nsec = _duration(float(pts.t[k]))
        points.append(
            types["trajectory_msgs/msg/JointTrajectoryPoint"](
                positions=np.asarray(pts.q[k], dtype=np.float64),
                velocities=np.asarray(pts.qd[k], dtype=np.float64) if pts.qd.size else empty,
                accelerations=np.asarray(pts.qdd[k], dtype=np.float64) if pts.qdd.size else empty,
                effort=empty,
                time_from_start=types["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nsec),
            )
        )
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=""
    )
    return types[MSGTYPE](header=header, joint_names=list(names), points=points)


def write_bag(source: Source, chosen: Chosen, out: Path, topic: str) -> None:
    """Write the messages as a ROS 2 bag (MCAP) at the directory ``out``, which must not
    exist: built beside it, then renamed into place (nothing half-written)."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = _typestore()
    out = Path(out)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        bag = Path(tmp) / "bag"
        with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
            conn = writer.add_connection(topic, MSGTYPE, typestore=store)
            for pts in chosen.messages:
                msg = _message(store, source.joint_names, pts)
                data = store.serialize_cdr(msg, MSGTYPE)
                writer.write(conn, round(pts.start_s * 1e9), bytes(data))
        bag.rename(out)


def _yaml_list(values: Array) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def messages_yaml(source: Source, chosen: Chosen) -> str:
    """The messages as YAML, one document each (``---`` between), as ``ros2 topic pub
    --once TOPIC trajectory_msgs/msg/JointTrajectory "$(cat FILE)"`` takes one."""
    docs = []
    for pts in chosen.messages:
        lines = [
            "header:",
            "  stamp: {sec: 0, nanosec: 0}",
            "  frame_id: ''",
            "joint_names: [" + ", ".join(f"'{n}'" for n in source.joint_names) + "]",
            "points:",
        ]
        for k in range(pts.t.size):
            sec, nsec = _duration(float(pts.t[k]))
            lines.append(f"- positions: {_yaml_list(pts.q[k])}")
            lines.append(f"  velocities: {_yaml_list(pts.qd[k]) if pts.qd.size else '[]'}")
            lines.append(f"  accelerations: {_yaml_list(pts.qdd[k]) if pts.qdd.size else '[]'}")
            lines.append("  effort: []")
            lines.append(f"  time_from_start: {{sec: {sec}, nanosec: {nsec}}}")
        docs.append("\n".join(lines) + "\n")
    return "---\n".join(docs)


def point_counts(chosen: Chosen) -> tuple[int, int]:
    """The points written and the certified trajectory's points they were chosen from."""
    return (
        sum(p.t.size for p in chosen.messages),
        sum(p.candidates for p in chosen.messages),
    )


def max_errors(source: Source, chosen: Chosen) -> tuple[float, float]:
    """The largest position and velocity difference between the executed and the certified
    motion, every millisecond and at every point."""
    pos = vel = 0.0
    for piece, motion in zip(source.pieces, chosen.executed, strict=True):
        t = np.union1d(
            np.linspace(0.0, piece.duration_s, math.ceil(piece.duration_s / 1e-3) + 1), motion.t
        )
        a, b = motion.evaluate(t), piece.reference.evaluate(t)
        pos = max(pos, float(np.abs(a[0] - b[0]).max()))
        vel = max(vel, float(np.abs(a[1] - b[1]).max()))
    return pos, vel
