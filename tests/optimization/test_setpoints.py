"""Set-points of a whole cycle on one clock, checked against the legs' motions."""

import csv
import io
import math

import numpy as np
import pytest

from optimization.core.limits import JointLimits
from optimization.core.timing import polyline_motion
from optimization.cycle.setpoints import COLUMNS, SetpointLeg, cycle_setpoints_csv
from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2, inverse_dynamics_v2

ROBOT = Scara()
PERIOD = 0.01
PICK = np.array([0.2, 1.5, 0.15])
PLACE = np.array([0.9, 1.1, 0.12])
ABOVE_PICK = np.array([0.2, 1.5, 0.05])
ABOVE_PLACE = np.array([0.9, 1.1, 0.05])
JOINTS = ("theta1 [rad]", "theta2 [rad]", "d3 [m]")
VELOCITIES = ("omega1 [rad/s]", "omega2 [rad/s]", "d3_d [m/s]")
ACCELERATIONS = ("alpha1 [rad/s^2]", "alpha2 [rad/s^2]", "d3_dd [m/s^2]")
EFFORTS = ("tau1 [N m]", "tau2 [N m]", "f3 [N]")
TIP = ("x [m]", "y [m]", "z [m]")


def _leg(start_id, end_id, q, payload, dwell):
    limits = JointLimits.arm(ROBOT, payload)
    return SetpointLeg(start_id, end_id, polyline_motion(ROBOT, limits, np.array(q)), limits, dwell)


@pytest.fixture(scope="module")
def legs():
    """A closed cycle: pick -> place with 1.5 kg, place -> pick empty; dwells off the grid."""
    return (
        _leg("pick", "place", [PICK, ABOVE_PICK, ABOVE_PLACE, PLACE], 1.5, 0.123456),
        _leg("place", "pick", [PLACE, ABOVE_PLACE, ABOVE_PICK, PICK], 0.0, 0.0987654),
    )


def _read(text):
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    return header, body


def _table(text):
    header, body = _read(text)
    cols = {name: [r[i] for r in body] for i, name in enumerate(header)}
    num = {name: np.array(v, dtype=float) for name, v in cols.items() if "[" in name}
    return cols, num


def _starts(legs):
    """Per leg: its start and its dwell's start on the cycle's clock [s]."""
    out, t = [], 0.0
    for leg in legs:
        out.append((t, t + leg.motion.duration_s))
        t += leg.motion.duration_s + leg.dwell_s
    return out, t


@pytest.fixture(scope="module")
def table(legs):
    return _table(cycle_setpoints_csv(legs, ROBOT, PERIOD))


def test_the_header_names_every_column_with_its_unit(legs):
    header, _ = _read(cycle_setpoints_csv(legs, ROBOT, PERIOD))
    assert header == list(COLUMNS)
    assert header[:5] == ["t [s]", "leg", "segment", "from", "to"]
    units = {name.split(" [")[0]: name.split(" [")[1].rstrip("]") for name in header if "[" in name}
    assert units["theta1"] == units["theta2"] == "rad" and units["d3"] == "m"
    assert units["omega1"] == "rad/s" and units["d3_d"] == "m/s"
    assert units["alpha2"] == "rad/s^2" and units["d3_dd"] == "m/s^2"
    assert units["tau1"] == units["tau2"] == "N m" and units["f3"] == "N"
    assert units["x"] == units["y"] == units["z"] == "m"


def test_one_clock_from_zero_to_the_cycle_time_never_a_step_over_the_period(legs, table):
    _, num = table
    t = num["t [s]"]
    _, cycle = _starts(legs)
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(cycle, abs=1e-12)
    steps = np.diff(t)
    assert np.all(steps > 0)
    assert np.all(steps <= PERIOD + 1e-9)
    # Nearly every row is on the grid; the few others are boundaries.
    off_grid = np.abs(t / PERIOD - np.round(t / PERIOD)) > 1e-6
    assert 0 < off_grid.sum() <= 2 * len(legs) + 1


def test_every_leg_and_dwell_start_is_a_row_where_the_leg_or_segment_changes(legs, table):
    cols, num = table
    t = num["t [s]"]
    leg_col = np.array(cols["leg"], dtype=int)
    seg = np.array(cols["segment"])
    starts, _ = _starts(legs)
    for k, (t_leg, t_dwell) in enumerate(starts):
        i = int(np.argmin(np.abs(t - t_leg)))
        assert t[i] == pytest.approx(t_leg, abs=1e-12), k
        assert leg_col[i] == k and seg[i] == "move"
        assert cols["from"][i] == legs[k].start_id and cols["to"][i] == legs[k].end_id
        if k > 0:
            assert leg_col[i - 1] == k - 1 and seg[i - 1] == "dwell"
        j = int(np.argmin(np.abs(t - t_dwell)))
        assert t[j] == pytest.approx(t_dwell, abs=1e-12), k
        assert leg_col[j] == k and seg[j] == "dwell" and seg[j - 1] == "move"
    # The leg index only ever steps up by one.
    assert set(np.diff(leg_col)) <= {0, 1}
    assert leg_col[0] == 0 and leg_col[-1] == len(legs) - 1


def test_positions_are_continuous_across_the_boundaries(legs, table):
    _, num = table
    t = num["t [s]"]
    q = np.column_stack([num[c] for c in JOINTS])
    # Between rows no joint moves faster than its velocity bound allows.
    bound = JointLimits.arm(ROBOT).velocity
    assert np.all(np.abs(np.diff(q, axis=0)) <= bound * np.diff(t)[:, None] * (1 + 1e-6) + 1e-12)
    starts, _ = _starts(legs)
    for k, (t_leg, _) in enumerate(starts):
        i = int(np.argmin(np.abs(t - t_leg)))
        start = legs[k].motion.evaluate(np.zeros(1))[0][0]
        np.testing.assert_allclose(q[i], start, rtol=0, atol=1e-12)
        if k > 0:  # the row before is the previous leg's dwell, at its end, = this leg's start
            np.testing.assert_allclose(q[i - 1], start, rtol=0, atol=1e-9)
    np.testing.assert_allclose(q[-1], q[0], rtol=0, atol=1e-9)  # a closed cycle


def test_dwell_rows_rest_and_hold_what_the_next_leg_carries(legs, table):
    cols, num = table
    seg = np.array(cols["segment"])
    leg_col = np.array(cols["leg"], dtype=int)
    for k in range(len(legs)):
        rows = (seg == "dwell") & (leg_col == k)
        assert rows.sum() >= int(legs[k].dwell_s / PERIOD)
        carried = legs[(k + 1) % len(legs)].limits.payload_kg
        expected = -(ROBOT.m3_kg + carried) * STANDARD_GRAVITY_M_S2
        np.testing.assert_allclose(num["f3 [N]"][rows], expected, rtol=1e-15, atol=0)
        for name in (*VELOCITIES, *ACCELERATIONS, "tau1 [N m]", "tau2 [N m]"):
            assert np.all(num[name][rows] == 0.0), (k, name)
        end = legs[k].motion.evaluate(np.array([legs[k].motion.duration_s]))[0][0]
        for i, name in enumerate(JOINTS):
            np.testing.assert_allclose(num[name][rows], end[i], rtol=0, atol=1e-12)
    # Leg 0 carries 1.5 kg, so at place (after it) the quill holds leg 1's 0 kg, and back at
    # pick leg 0's 1.5 kg: the two dwells differ.
    assert legs[0].limits.payload_kg != legs[1].limits.payload_kg


def test_move_rows_equal_the_motion_at_the_same_time(legs, table):
    cols, num = table
    t = num["t [s]"]
    seg = np.array(cols["segment"])
    leg_col = np.array(cols["leg"], dtype=int)
    starts, _ = _starts(legs)
    checked = 0
    for k, leg in enumerate(legs):
        rows = (seg == "move") & (leg_col == k)
        local = t[rows] - starts[k][0]
        q, qd, qdd, _ = leg.motion.evaluate(local)
        tau = inverse_dynamics_v2(ROBOT, q, qd, qdd, payload_kg=leg.limits.payload_kg)
        for names, want in ((JOINTS, q), (VELOCITIES, qd), (ACCELERATIONS, qdd), (EFFORTS, tau)):
            got = np.column_stack([num[c][rows] for c in names])
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        # The tool tip by hand: planar kinematics and z = 0.22 - d3.
        l1, l2 = ROBOT.l1_m, ROBOT.l2_m
        x = l1 * np.cos(q[:, 0]) + l2 * np.cos(q[:, 0] + q[:, 1])
        y = l1 * np.sin(q[:, 0]) + l2 * np.sin(q[:, 0] + q[:, 1])
        z = 0.22 - q[:, 2]
        got_tip = np.column_stack([num[c][rows] for c in TIP])
        np.testing.assert_allclose(got_tip, np.column_stack([x, y, z]), rtol=0, atol=1e-12)
        checked += int(rows.sum())
    assert checked > 100


def test_an_open_cycle_holds_the_final_payload_in_its_last_dwell():
    leg = _leg("pick", "place", [ABOVE_PICK, ABOVE_PLACE], 1.0, 0.05)
    for final, carried in ((None, 1.0), (0.0, 0.0), (2.0, 2.0)):
        cols, num = _table(cycle_setpoints_csv([leg], ROBOT, 0.02, final_payload_kg=final))
        rows = np.array(cols["segment"]) == "dwell"
        assert rows.sum() >= 2
        expected = -(ROBOT.m3_kg + carried) * STANDARD_GRAVITY_M_S2
        np.testing.assert_allclose(num["f3 [N]"][rows], expected, rtol=1e-15, atol=0)
        # The moves' last row (before the dwell) holds what the leg itself carries.
        last_move = np.flatnonzero(~rows)[-1]
        assert num["f3 [N]"][last_move] == pytest.approx(
            -(ROBOT.m3_kg + 1.0) * STANDARD_GRAVITY_M_S2, abs=0.5
        )


def test_a_zero_dwell_has_no_rows_and_the_next_leg_starts_at_once():
    a = _leg("a", "b", [ABOVE_PICK, ABOVE_PLACE], 0.0, 0.0)
    b = _leg("b", "a", [ABOVE_PLACE, ABOVE_PICK], 0.0, 0.0)
    cols, num = _table(cycle_setpoints_csv([a, b], ROBOT, 0.005))
    assert "dwell" not in cols["segment"]
    t = num["t [s]"]
    assert t[-1] == pytest.approx(a.motion.duration_s + b.motion.duration_s, abs=1e-12)
    i = int(np.argmin(np.abs(t - a.motion.duration_s)))
    assert t[i] == pytest.approx(a.motion.duration_s, abs=1e-12)
    assert cols["leg"][i] == "1" and cols["leg"][i - 1] == "0"
    assert cols["leg"][-1] == "1" and cols["segment"][-1] == "move"


def test_the_numbers_read_back_exactly(legs):
    text = cycle_setpoints_csv(legs, ROBOT, 0.05)
    _, num = _table(text)
    t = num["t [s]"]
    q = legs[0].motion.evaluate(t[1:3])[0]
    np.testing.assert_array_equal(np.column_stack([num[c][1:3] for c in JOINTS]), q)
    assert "0.15," in text  # grid instants print short
    assert "-0.0," not in text


@pytest.mark.parametrize("period", [0.0, -0.01, math.nan, math.inf])
def test_a_bad_period_is_refused(legs, period):
    with pytest.raises(ValueError, match="period_s"):
        cycle_setpoints_csv(legs, ROBOT, period)


def test_no_legs_or_a_negative_dwell_is_refused(legs):
    with pytest.raises(ValueError, match="legs"):
        cycle_setpoints_csv([], ROBOT, PERIOD)
    bad = SetpointLeg("a", "b", legs[0].motion, legs[0].limits, -0.1)
    with pytest.raises(ValueError, match=r"legs\[0\]\.dwell_s"):
        cycle_setpoints_csv([bad], ROBOT, PERIOD)
