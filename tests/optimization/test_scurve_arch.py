"""Joint 3's time-optimal S-curve and the arch motion that hides it in the traverse."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optimization.core.limits import JointLimits
from optimization.core.timing import time_line
from optimization.cycle.arch import arch_motion
from optimization.cycle.scurve import FILL, s_curve_phases, vertical_move
from scara import Scara, ik

ROBOT = Scara()
G = 9.81  # the standard gravity of the model [m/s^2]


# An independent simulation of a phase list -----------------------------------------------------
def simulate(phases, *, per_phase=200):
    """Integrate piecewise-constant jerk from rest: times and ``(s, v, a)`` at ``per_phase``
    points inside every phase and at every boundary, ``(N,)`` and ``(N, 3)``."""
    t_all, rows = [0.0], [np.zeros(3)]
    t0, s, v, a = 0.0, 0.0, 0.0, 0.0
    for duration, jerk in phases:
        h = np.linspace(0.0, duration, per_phase + 1)[1:]
        rows.append(
            np.column_stack(
                [
                    s + v * h + a * h**2 / 2 + jerk * h**3 / 6,
                    v + a * h + jerk * h**2 / 2,
                    a + jerk * h,
                ]
            )
        )
        t_all.extend(t0 + h)
        s, v, a = rows[-1][-1]
        t0 += duration
    return np.asarray(t_all), np.vstack([np.atleast_2d(r) for r in rows])


def ruckig_duration(distance, v, a, j):
    """Ruckig's time-optimal rest-to-rest duration of one degree of freedom [s]."""
    import ruckig

    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [distance]
    inp.current_velocity = inp.current_acceleration = [0.0]
    inp.target_velocity = inp.target_acceleration = [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, traj)
    assert result == ruckig.Result.Working, result
    return traj.duration


# s_curve_phases ---------------------------------------------------------------------------------
def check_phases(distance, v, a, j):
    phases = s_curve_phases(distance, v, a, j)
    assert all(t > 0 for t, _ in phases)
    assert {jj for _, jj in phases} <= {j, 0.0, -j}
    _, state = simulate(phases)
    s, vel, acc = state.T
    np.testing.assert_allclose(s[-1], distance, rtol=1e-9)
    np.testing.assert_allclose(vel[-1], 0.0, atol=1e-9 * v)  # at rest at the end
    np.testing.assert_allclose(acc[-1], 0.0, atol=1e-9 * a)
    assert np.all(np.diff(s) >= -1e-12 * distance)  # never backs up
    assert vel.max() <= v * (1 + 1e-9) and vel.min() >= -1e-12 * v
    assert np.abs(acc).max() <= a * (1 + 1e-9)
    return phases


@pytest.mark.parametrize(
    ("distance", "v", "a", "j", "kinds"),
    [
        # (every bound reached: cruise and constant-acceleration phases)
        (0.5, 0.3, 2.0, 20.0, 7),
        # (a reached, v not: no cruise)
        (0.05, 0.3, 2.0, 20.0, 6),
        # (neither: jerk ramps only)
        (0.025, 0.3, 2.0, 20.0, 4),
        # (v bounds before a can be reached: no constant acceleration, a cruise)
        (0.5, 0.1, 2.0, 20.0, 5),
    ],
)
def test_the_s_curve_has_the_phases_each_regime_needs(distance, v, a, j, kinds):
    phases = check_phases(distance, v, a, j)
    assert len(phases) == kinds
    total = sum(t for t, _ in phases)
    np.testing.assert_allclose(total, ruckig_duration(distance, v, a, j), rtol=1e-6)


@settings(max_examples=300)
@given(
    distance=st.floats(1e-4, 0.5),
    v=st.floats(0.02, 2.0),
    a=st.floats(0.2, 30.0),
    j=st.floats(2.0, 1000.0),
)
def test_the_s_curve_is_time_optimal_like_ruckig(distance, v, a, j):
    phases = check_phases(distance, v, a, j)
    total = sum(t for t, _ in phases)
    reference = ruckig_duration(distance, v, a, j)
    assert total == pytest.approx(reference, rel=1e-6), (distance, v, a, j)


@pytest.mark.parametrize(
    "args",
    [
        (0.0, 0.3, 2.0, 20.0),
        (-0.1, 0.3, 2.0, 20.0),
        (0.1, 0.0, 2.0, 20.0),
        (0.1, 0.3, 2.0, math.inf),
    ],
)
def test_the_s_curve_refuses_what_is_not_positive_and_finite(args):
    with pytest.raises(ValueError, match="positive finite"):
        s_curve_phases(*args)


# vertical_move ---------------------------------------------------------------------------------
def dense(motion, dt_s=1e-4):
    t = np.union1d(
        np.append(np.arange(0.0, motion.duration_s, dt_s), motion.duration_s),
        motion.breakpoints_s(),
    )
    return t, motion.evaluate(t)


@pytest.mark.parametrize("payload_kg", [0.0, 2.0, 4.5, 5.0])
@pytest.mark.parametrize("lifting", [True, False])
def test_a_vertical_move_keeps_joint_3_within_its_force_with_the_payload(payload_kg, lifting):
    limits = JointLimits.arm(ROBOT, payload_kg)
    low, high = np.array([0.4, 0.9, 0.18]), np.array([0.4, 0.9, 0.01])  # d3 grows downwards
    start, end = (low, high) if lifting else (high, low)
    move = vertical_move(ROBOT, limits, start, end)
    _, (q, qd, qdd, qddd) = dense(move)
    np.testing.assert_array_equal(q[0], start)
    np.testing.assert_allclose(q[-1], end, atol=1e-15)
    np.testing.assert_array_equal(q[:, :2], np.broadcast_to(start[:2], (q.shape[0], 2)))
    for x in (qd, qdd):
        np.testing.assert_array_equal(x[[0, -1]], 0.0)  # rest to rest
    assert np.all(np.diff(q[:, 2]) * np.sign(end[2] - start[2]) >= 0)
    mass = ROBOT.m3_kg + payload_kg
    f3 = mass * (qdd[:, 2] - G)
    assert np.abs(f3).max() <= ROBOT.d3_force * (1 + 1e-12)
    assert np.abs(qd[:, 2]).max() <= ROBOT.d3_velocity
    assert np.abs(qdd[:, 2]).max() <= ROBOT.d3_acceleration
    assert np.abs(qddd[:, 2]).max() <= ROBOT.d3_jerk
    # The tighter of joint 3's acceleration and what its force leaves binds, nearly exactly.
    accel = min(ROBOT.d3_acceleration, ROBOT.d3_force / mass - G)
    assert np.abs(qdd[:, 2]).max() >= (1 - 1e-3) * accel
    if payload_kg == 5.0:  # the force binds: 6 kg leave 60 / 6 - 9.81 = 0.19 m/s^2
        assert np.abs(f3).max() >= (1 - 1e-3) * ROBOT.d3_force
    # Time-optimal under those bounds (each used times FILL).
    reference = ruckig_duration(
        abs(end[2] - start[2]), FILL * ROBOT.d3_velocity, FILL * accel, FILL * ROBOT.d3_jerk
    )
    assert move.duration_s == pytest.approx(reference, rel=1e-6)


def test_a_vertical_move_refuses_to_turn_the_arm():
    limits = JointLimits.arm(ROBOT)
    with pytest.raises(ValueError, match="joints 1-2"):
        vertical_move(ROBOT, limits, [0.4, 0.9, 0.18], [0.41, 0.9, 0.01])


# ArchMotion ------------------------------------------------------------------------------------
DEPART_M, APPROACH_M = 0.01, 0.015


def parts(payload_kg=1.0):
    """A traverse (one straight joint segment at d3 = 0.05) between two stations at d3 = 0.16
    and 0.15, and the S-curves up and down to it."""
    limits = JointLimits.arm(ROBOT, payload_kg)
    qa = np.append(ik(ROBOT, (0.30, 0.25), elbow=1), 0.16)
    qb = np.append(ik(ROBOT, (0.10, 0.50), elbow=1), 0.15)
    top_a, top_b = np.append(qa[:2], 0.05), np.append(qb[:2], 0.05)
    traverse = time_line(ROBOT, limits, top_a, top_b)
    rise = vertical_move(ROBOT, limits, qa, top_a)
    descent = vertical_move(ROBOT, limits, top_b, qb)
    return qa, qb, traverse, rise, descent


@pytest.fixture(scope="module")
def arch_parts():
    return parts()


def windows(m):
    """The part boundaries of an arch motion [s]."""
    return {
        "start": 0.0,
        "theta_start": m.theta_start_s,
        "theta_end": m.theta_end_s,
        "rise_end": m.rise.duration_s,
        "descent_start": m.descent_start_s,
        "end": m.duration_s,
    }


@pytest.mark.parametrize("blend", [1.0, 0.5, 0.0])
def test_the_arch_holds_joints_1_2_still_outside_the_traverse_and_follows_its_parts(
    arch_parts, blend
):
    qa, qb, traverse, rise, descent = arch_parts
    m = arch_motion(traverse, rise, descent, depart_m=DEPART_M, approach_m=APPROACH_M, blend=blend)
    t, (q, qd, qdd, qddd) = dense(m)
    before, after = t < m.theta_start_s, t > m.theta_end_s
    assert before.any() and after.any()
    np.testing.assert_array_equal(q[before, :2], np.broadcast_to(qa[:2], (before.sum(), 2)))
    np.testing.assert_allclose(q[after, :2], np.broadcast_to(qb[:2], (after.sum(), 2)), atol=1e-12)
    for x in (qd, qdd, qddd):
        np.testing.assert_array_equal(x[before | after, :2], 0.0)
    # Joints 1-2 are the traverse shifted in time; joint 3 the rise, then still, then the descent.
    inside = ~(before | after)
    ref = traverse.evaluate(t[inside] - m.theta_start_s)
    for mine, theirs in zip((q, qd, qdd, qddd), ref, strict=True):
        np.testing.assert_allclose(mine[inside, :2], theirs[:, :2], atol=1e-12)
    up, down = t <= rise.duration_s, t >= m.descent_start_s
    np.testing.assert_allclose(q[up, 2], rise.evaluate(t[up])[0][:, 2], atol=1e-15)
    np.testing.assert_allclose(
        q[down, 2], descent.evaluate(t[down] - m.descent_start_s)[0][:, 2], atol=1e-15
    )
    still = ~(up | down)
    np.testing.assert_allclose(q[still, 2], 0.05, atol=1e-15)
    np.testing.assert_array_equal(qd[still, 2], 0.0)
    # The rules: still until the tool has risen DEPART_M; still over the last APPROACH_M.
    d3_at = lambda s: float(m.evaluate([s])[0][0, 2])  # noqa: E731
    assert d3_at(m.theta_start_s) <= qa[2] - DEPART_M + 1e-12
    assert d3_at(m.theta_end_s) <= qb[2] - APPROACH_M + 1e-12
    if blend == 1.0:  # exactly at those heights: nothing more to overlap
        assert d3_at(m.theta_start_s) == pytest.approx(qa[2] - DEPART_M, abs=1e-12)
        assert d3_at(m.theta_end_s) == pytest.approx(qb[2] - APPROACH_M, abs=1e-12)
    if blend == 0.0:
        sequential = rise.duration_s + traverse.duration_s + descent.duration_s
        assert m.duration_s == pytest.approx(sequential, rel=1e-12)
    # Rest to rest at the stations.
    np.testing.assert_array_equal(q[0], qa)
    np.testing.assert_allclose(q[-1], qb, atol=1e-15)
    for x in (qd, qdd):
        np.testing.assert_array_equal(x[[0, -1]], 0.0)


@pytest.mark.parametrize("blend", [1.0, 0.5, 0.0])
def test_the_arch_is_continuous_at_its_part_boundaries_which_are_breakpoints(arch_parts, blend):
    _, _, traverse, rise, descent = arch_parts
    m = arch_motion(traverse, rise, descent, depart_m=DEPART_M, approach_m=APPROACH_M, blend=blend)
    bps = m.breakpoints_s()
    assert np.all(np.diff(bps) > 0) and bps[0] == 0.0 and bps[-1] == m.duration_s
    for name, b in windows(m).items():
        assert np.min(np.abs(bps - b)) <= 1e-12, name
    for inner, shift in ((traverse, m.theta_start_s), (rise, 0.0), (descent, m.descent_start_s)):
        for b in inner.breakpoints_s() + shift:
            assert np.min(np.abs(bps - b)) <= 1e-12
    eps = 1e-9
    for name, b in windows(m).items():
        if not 0.0 < b < m.duration_s:
            continue
        left, right = m.evaluate([b - eps]), m.evaluate([b + eps])
        # position, velocity, acceleration continuous (the jerk may jump)
        for k, tol in enumerate((1e-9, 1e-7, 1e-6)):
            np.testing.assert_allclose(left[k], right[k], atol=tol, err_msg=f"{name}, order {k}")


def test_more_blend_is_never_slower_and_the_blend_is_checked(arch_parts):
    _, _, traverse, rise, descent = arch_parts
    durations = [
        arch_motion(
            traverse, rise, descent, depart_m=DEPART_M, approach_m=APPROACH_M, blend=b
        ).duration_s
        for b in (0.0, 0.25, 0.5, 0.75, 1.0)
    ]
    assert np.all(np.diff(durations) < 0)
    for bad in (-0.1, 1.1, math.nan):
        with pytest.raises(ValueError, match="blend"):
            arch_motion(
                traverse, rise, descent, depart_m=DEPART_M, approach_m=APPROACH_M, blend=bad
            )
