"""``scara-tpp export``: every format read back with its consumer's own library, and the
executed-motion certificate shown to reject what it must."""

import csv
import json
import math

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from optimization.app.cli import main
from optimization.export.csp import check_csp, csp_stream
from optimization.export.ros2 import _executed, choose_points
from optimization.export.source import read_result

STORE = get_typestore(Stores.ROS2_HUMBLE)
NAMES = {"default": ["joint1", "joint2"], "arm_post": ["joint1", "joint2", "joint3"]}


def _export(capsys, *argv):
    status = main(["export", *map(str, argv)])
    out, err = capsys.readouterr()
    return status, (json.loads(out) if status == 0 and out.strip() else None), err


def _source(path):
    return read_result(json.loads(path.read_text()))


@pytest.mark.parametrize("name", ["default", "arm_post", "cycle_standard"])
def test_the_bag_reads_back_as_the_certified_trajectory(results, tmp_path, capsys, name):
    bag = tmp_path / "bag"
    status, report, _ = _export(capsys, results[name], "--to", "ros2", "--out", bag)
    assert status == 0 and report["ok"]
    source = _source(results[name])
    with Reader(bag) as reader:
        (conn,) = reader.connections
        assert conn.topic == "/scara_controller/joint_trajectory"
        assert conn.msgtype == "trajectory_msgs/msg/JointTrajectory"
        messages = [STORE.deserialize_cdr(raw, conn.msgtype) for _, _, raw in reader.messages()]
        stamps = [stamp for _, stamp, _ in reader.messages()]
    assert len(messages) == len(source.pieces)  # a cycle: one per leg, in order
    start = 0.0
    for msg, piece, stamp in zip(messages, source.pieces, stamps, strict=True):
        assert msg.joint_names == [f"joint{k + 1}" for k in range(source.dof)]
        t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
        q = np.array([p.positions for p in msg.points])
        qd = np.array([p.velocities for p in msg.points])
        qdd = np.array([p.accelerations for p in msg.points])
        ref = piece.reference.evaluate(t)
        np.testing.assert_allclose(q, ref[0], atol=1e-12)
        np.testing.assert_allclose(qd, ref[1], atol=1e-9)
        np.testing.assert_allclose(qdd, ref[2], atol=1e-6)
        assert t[0] == 0.0 and t[-1] == pytest.approx(piece.duration_s, abs=1e-9)
        assert stamp == round(start * 1e9)
        start += piece.duration_s + piece.dwell_after_s
    # Far fewer points than the trajectory's samples, and the count is reported.
    assert report["points"] == sum(len(m.points) for m in messages)
    assert report["points"] < 0.5 * report["checks"]["candidates"]
    assert report["max_position_error"] < 1e-6


def test_the_yaml_is_the_same_message(results, tmp_path, capsys):
    bag, text = tmp_path / "bag", tmp_path / "motion.yaml"
    assert _export(capsys, results["arm_post"], "--to", "ros2", "--out", bag)[0] == 0
    assert _export(capsys, results["arm_post"], "--to", "ros2-yaml", "--out", text)[0] == 0
    with Reader(bag) as reader:
        (conn,) = reader.connections
        ((_, _, raw),) = list(reader.messages())
        from_bag = STORE.deserialize_cdr(raw, conn.msgtype)
    (doc,) = list(yaml.safe_load_all(text.read_text()))
    types = STORE.types
    rebuilt = types["trajectory_msgs/msg/JointTrajectory"](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](**doc["header"]["stamp"]),
            frame_id=doc["header"]["frame_id"],
        ),
        joint_names=doc["joint_names"],
        points=[
            types["trajectory_msgs/msg/JointTrajectoryPoint"](
                positions=np.array(p["positions"], dtype=np.float64),
                velocities=np.array(p["velocities"], dtype=np.float64),
                accelerations=np.array(p["accelerations"], dtype=np.float64),
                effort=np.array(p["effort"], dtype=np.float64),
                time_from_start=types["builtin_interfaces/msg/Duration"](**p["time_from_start"]),
            )
            for p in doc["points"]
        ],
    )
    # Serialised, the YAML's message is the bag's, byte for byte.
    assert bytes(STORE.serialize_cdr(rebuilt, conn.msgtype)) == bytes(
        STORE.serialize_cdr(from_bag, conn.msgtype)
    )


@pytest.mark.parametrize("fields", ["positions", "positions,velocities"])
def test_fields_whose_spline_jumps_are_refused_and_nothing_is_written(
    results, tmp_path, capsys, fields
):
    bag = tmp_path / "bag"
    status, _, err = _export(
        capsys, results["default"], "--to", "ros2", "--out", bag, "--fields", fields
    )
    assert status == 1 and not bag.exists()
    rate = "velocity" if fields == "positions" else "acceleration"
    assert err.startswith("error: the executed motion is not certified: ")
    assert f"'s {rate} by " in err and " at t = " in err and err.count("\n") == 1


def test_a_too_sparse_point_set_is_rejected(results):
    # The ends and every 40th sample, the motion's knots left out: the controller's quintics
    # between them break the jerk limit, which the samples of the certified motion keep.
    source = _source(results["default"])
    (piece,) = source.pieces
    sparse = np.unique(np.r_[0 : piece.reference.t.size : 40, piece.reference.t.size - 1])
    cert = source.certificate(piece, _executed(piece, sparse, 5))
    assert not cert.ok
    assert source.certificate(piece, piece.reference).ok
    chosen = choose_points(source, 5)
    assert chosen.failure is None
    assert source.certificate(piece, chosen.executed[0]).ok


@pytest.mark.parametrize("name", ["default", "arm_post", "cycle_standard"])
@pytest.mark.parametrize("period", [0.001, 0.004])
def test_csp_rows_are_the_trajectory_at_every_cycle(results, tmp_path, capsys, name, period):
    out = tmp_path / "sp.csv"
    status, report, _ = _export(
        capsys, results[name], "--to", "csp", "--out", out, "--period", period
    )
    assert status == 0 and report["ok"]
    source = _source(results[name])
    with out.open() as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    n = source.dof
    assert header[0] == "t [s]" and header[1 : 1 + n] == [
        f"joint{k + 1} [{'m' if k == 2 else 'rad'}]" for k in range(n)
    ]
    assert len(body) == report["points"]
    t = np.array([float(r[0]) for r in body])
    np.testing.assert_allclose(np.diff(t), period, atol=1e-9)  # one row per cycle, no extras
    values = np.array([[float(x) for x in r[1 : 1 + 4 * n]] for r in body])
    total = sum(p.duration_s + p.dwell_after_s for p in source.pieces)
    assert t[-1] >= total - 1e-9 and t[-1] - total < period
    np.testing.assert_allclose(values[-1, n : 3 * n], 0.0, atol=1e-9)  # at rest at the end
    first = source.pieces[0]
    moving = t < first.duration_s
    ref = first.reference.evaluate(t[moving])
    np.testing.assert_allclose(values[moving, :n], ref[0], atol=1e-12)
    np.testing.assert_allclose(values[moving, n : 2 * n], ref[1], atol=1e-9)
    if source.is_cycle:
        assert header[-2:] == ["leg", "segment"]
        assert {r[-1] for r in body} <= {"move", "dwell"}


def _closest_concave_side(source, piece):
    """A point at ``margin + gap`` from the tool's path, on the side of its centre of curvature
    where the path bends most (a chord of the path lies on that side)."""
    from scara import fk

    t = np.linspace(0.0, piece.duration_s, 4001)
    q = piece.reference.evaluate(t)[0]
    p = fk(source.robot, q)
    v = np.gradient(p, t, axis=0)
    a = np.gradient(v, t, axis=0)
    speed = np.linalg.norm(v, axis=1)
    curvature = (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.maximum(speed, 1e-9) ** 3
    # Well inside the motion, moving fast, bending.
    score = np.abs(curvature) * speed**2
    score[(t < 0.3 * t[-1]) | (t > 0.7 * t[-1])] = 0.0
    k = int(np.argmax(score))
    normal = np.array([-v[k, 1], v[k, 0]]) / speed[k] * np.sign(curvature[k])
    return p, k, normal


def test_a_linear_csp_that_cuts_an_obstacle_corner_is_rejected(results, tmp_path, capsys):
    # A small disc on the inside of the tool's bend, clear of the certified trajectory by 0.5 mm
    # beyond the margin: the reference passes, the drive's straight segments between set-points
    # 0.2 s apart cut into the margin, and the export refuses (at 1 ms it passes).
    doc = json.loads(results["default"].read_text())
    source = read_result(doc)
    p, k, normal = _closest_concave_side(source, source.pieces[0])
    margin = doc["scenario"]["safety_margin"]
    radius = 0.005
    centre = p[k] + normal * (margin + radius + 5e-4)
    gap = np.min(np.linalg.norm(p - centre, axis=1)) - radius - margin
    assert gap > 1e-4  # the whole path stays clear, not only its closest point
    doc["scenario"]["obstacles"].append(
        {"type": "circle", "center": centre.tolist(), "radius": radius}
    )
    near = tmp_path / "near.json"
    near.write_text(json.dumps(doc))
    source = _source(near)
    assert source.certificate(source.pieces[0], source.pieces[0].reference).ok
    checked = check_csp(source, csp_stream(source, 0.2), "linear")
    assert checked.failure is not None and "inside the safety margin" in checked.failure
    out = tmp_path / "sp.csv"
    status, _, err = _export(capsys, near, "--to", "csp", "--out", out, "--period", 0.2)
    assert status == 1 and not out.exists() and "inside the safety margin" in err
    assert _export(capsys, near, "--to", "csp", "--out", out, "--period", 0.001)[0] == 0


def test_hold_lags_by_up_to_a_period_and_linear_does_not(results):
    source = _source(results["default"])
    stream = csp_stream(source, 0.004)
    hold, linear = (check_csp(source, stream, i) for i in ("hold", "linear"))
    assert hold.failure is None and linear.failure is None
    v_max = float(source.pieces[0].limits.velocity.max())
    assert linear.max_position_error < 1e-4 < hold.max_position_error <= v_max * 0.004 * 1.0001


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--to", "csp", "--fields", "positions"], "--fields: does not apply to --to csp"),
        (["--to", "ros2-yaml", "--period", "0.001"], "--period: does not apply"),
        (["--to", "ros2", "--topic", "nope"], "--topic: must be an absolute"),
        (["--to", "csp", "--period", "0"], "--period"),
        (["--to", "csp", "--period", "nan"], "--period"),
    ],
)
def test_bad_options(results, tmp_path, capsys, argv, message):
    out = tmp_path / "x"
    status = main(["export", str(results["default"]), "--out", str(out), *argv])
    err = capsys.readouterr().err
    assert status == 2 and message in err and err.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("scenario"), "scenario: missing"),
        (lambda d: d.pop("trajectory"), "trajectory: missing (a path-only result"),
        (lambda d: d["trajectory"].update(t=[0.0, 0.0]), "trajectory.t: "),
        (lambda d: d["trajectory"]["q"].pop(), "trajectory.q: needs"),
        (lambda d: d["scenario"].update(version=2), "scenario."),
        (lambda d: d.update(version=3), "version: must be 1 or 2"),
    ],
)
def test_bad_result_files(results, tmp_path, capsys, edit, message):
    doc = json.loads(results["default"].read_text())
    edit(doc)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    out = tmp_path / "sp.csv"
    status = main(["export", str(bad), "--to", "csp", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and message in err and err.count("\n") == 1 and not out.exists()


def test_not_json_and_no_file(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    for path in (bad, tmp_path / "missing.json"):
        assert main(["export", str(path), "--to", "csp", "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {path}: ") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_quiet_prints_nothing(results, tmp_path, capsys):
    out = tmp_path / "sp.csv"
    assert (
        main(["export", str(results["default"]), "--to", "csp", "--out", str(out), "--quiet"]) == 0
    )
    assert capsys.readouterr().out == "" and out.exists()
    assert math.isfinite(float(out.read_text().splitlines()[-1].split(",")[0]))
