"""Where the time of a motion goes: the active limits along real toppra motions."""

import dataclasses
import json
import math

import numpy as np
import pytest

from optimization.core.limits import JointLimits
from optimization.core.motion import ScaledMotion
from optimization.core.timing import polyline_motion
from optimization.cycle.activity import JOINT_KINDS, LimitKind, active_limits
from scara import Scara
from scara.bodies import circle_prism

ROBOT = Scara()
LIMITS = JointLimits.arm(ROBOT)
#: Joints 1-2 ten times stronger: acceleration and jerk bind instead of torque.
STRONG = dataclasses.replace(LIMITS, effort=LIMITS.effort * np.array([10.0, 10.0, 1.0]))
THETA2 = 1.5  # rad: joint 2's torque stays well below its bound while joint 1 turns


def _joint1_move(limits, span_rad):
    q = np.array([[-0.5 * span_rad, THETA2, 0.05], [0.5 * span_rad, THETA2, 0.05]])
    return polyline_motion(ROBOT, limits, q)


@pytest.fixture(scope="module")
def long_move():
    return _joint1_move(LIMITS, 2.0)


@pytest.fixture(scope="module")
def strong_move():
    return _joint1_move(STRONG, 2.0)


def _block(mask):
    """First and last index of the True samples, asserting that they are contiguous."""
    idx = np.flatnonzero(mask)
    assert idx.size > 0
    assert np.all(np.diff(idx) == 1), "the active samples are not one block"
    return int(idx[0]), int(idx[-1])


def test_a_long_move_cruises_at_joint_1s_velocity_limit_and_ramps_on_its_torque(long_move):
    act = active_limits(long_move, ROBOT, LIMITS, [], 0.02)
    vel = act.active[LimitKind.VELOCITY]
    first, last = _block(vel[:, 0])
    n = act.t_s.size
    assert first > 0 and last < n - 1  # rest at both ends
    assert act.summary().kinds[LimitKind.VELOCITY].parts[0] > 0.2
    # The ramps, before and after the cruise: joint 1's torque (the default motor binds first).
    torque = act.active[LimitKind.TORQUE][:, 0]
    assert torque[:first].any() and torque[last + 1 :].any()
    assert not torque[first : last + 1].any()  # no torque to hold a constant speed
    for kind in JOINT_KINDS:
        assert not act.active[kind][:, 1:].any(), kind
    assert not act.active[LimitKind.CLEARANCE].any()


def test_with_strong_motors_the_ramps_bind_acceleration_and_jerk(strong_move):
    act = active_limits(strong_move, ROBOT, STRONG, [], 0.02)
    first, last = _block(act.active[LimitKind.VELOCITY][:, 0])
    assert act.summary().kinds[LimitKind.VELOCITY].share > 0.3
    for kind in (LimitKind.ACCELERATION, LimitKind.JERK):
        mask = act.active[kind][:, 0]
        assert mask[:first].any() and mask[last + 1 :].any(), kind
        assert not mask[first : last + 1].any(), kind
    assert not act.active[LimitKind.TORQUE].any()
    for kind in JOINT_KINDS:
        assert not act.active[kind][:, 1:].any(), kind


def test_a_short_move_never_reaches_the_velocity_limit():
    act = active_limits(_joint1_move(LIMITS, 0.05), ROBOT, LIMITS, [], 0.02)
    share = act.summary().kinds[LimitKind.VELOCITY]
    assert share.share == 0.0 and share.seconds == 0.0 and share.parts == (0.0, 0.0, 0.0)
    assert not act.active[LimitKind.VELOCITY].any()
    assert act.summary().first_to_relax is not None  # something else binds a toppra motion


def test_a_slowed_motion_has_nothing_active(long_move):
    act = active_limits(ScaledMotion(long_move, 2.0), ROBOT, LIMITS, [], 0.02)
    summary = act.summary()
    assert summary.first_to_relax is None
    assert summary.none_share == pytest.approx(1.0)
    assert all(part.share == 0.0 for part in summary.kinds.values())
    assert act.to_json()["first_to_relax"] is None


def _point_segment_dense(p, a, b, n=4001):
    """Distance from points ``p`` (N, 2) to segments ``[a, b]`` (N, 2) by dense sampling."""
    s = np.linspace(0.0, 1.0, n)
    pts = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    return np.min(np.linalg.norm(pts - p[:, None, :], axis=2), axis=1)


def test_clearance_is_active_only_where_a_body_passes_close_to_a_column():
    """A tall column just beyond the tool's circle: the arm passes close to it mid-sweep only;
    the clearances are recomputed by hand (plan-view distances, the column above every body)."""
    theta2, d3 = 1.0, 0.1
    motion = polyline_motion(ROBOT, LIMITS, np.array([[-0.6, theta2, d3], [0.6, theta2, d3]]))
    l1, l2 = ROBOT.l1_m, ROBOT.l2_m
    reach = math.hypot(l1 + l2 * math.cos(theta2), l2 * math.sin(theta2))
    angle = math.atan2(l2 * math.sin(theta2), l1 + l2 * math.cos(theta2))
    margin, band, radius = 0.02, 0.01, 0.02
    out = reach + 0.04 + radius + margin + 0.004  # link 2 (radius 0.04) passes 4 mm clear
    center = np.array([out * math.cos(angle), out * math.sin(angle)])
    column = circle_prism(center, radius, height_m=0.5)
    act = active_limits(motion, ROBOT, LIMITS, [column], margin, clearance_band_m=band)

    q = motion.evaluate(act.t_s)[0]
    elbow = np.column_stack([l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0])])
    tip = elbow + np.column_stack([l2 * np.cos(q[:, 0] + q[:, 1]), l2 * np.sin(q[:, 0] + q[:, 1])])
    c = np.broadcast_to(center, tip.shape)
    clear = (
        np.column_stack(
            [
                _point_segment_dense(c, np.zeros_like(elbow), elbow) - radius - 0.05,
                _point_segment_dense(c, elbow, tip) - radius - 0.04,
                np.linalg.norm(tip - center, axis=1) - radius - 0.015,
            ]
        )
        - margin
    )
    expected = clear <= band
    got = act.active[LimitKind.CLEARANCE]
    unsure = np.abs(clear - band) < 1e-6  # the dense sampling's error
    assert np.array_equal(got[~unsure], expected[~unsure])
    assert clear.min() == pytest.approx(0.004, abs=1e-4)
    # Close mid-sweep only: one block strictly inside the motion.
    first, last = _block(got.any(axis=1))
    assert first > 0 and last < act.t_s.size - 1
    share = act.summary().kinds[LimitKind.CLEARANCE]
    assert 0.0 < share.share < 0.8
    assert share.parts[1] == share.share  # link 2 is the closest body
    assert json.loads(json.dumps(act.to_json()))["clearance"]["bodies"]["link2"] == share.parts[1]


@pytest.mark.parametrize("seed", [5, 41])
def test_shares_are_fractions_and_seconds_are_shares_of_the_duration(seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform([-1.2, 0.4, 0.0], [1.2, 2.2, 0.2], size=(3, 3))
    motion = polyline_motion(ROBOT, LIMITS, q)
    act = active_limits(motion, ROBOT, LIMITS, [], 0.02, dt_s=2e-3)
    summary = act.summary()
    assert act.weights_s.sum() == pytest.approx(motion.duration_s, rel=1e-12)
    for kind, part in summary.kinds.items():
        assert 0.0 <= part.share <= 1.0, (seed, kind)
        assert part.seconds == pytest.approx(part.share * motion.duration_s, rel=1e-12, abs=0)
        assert all(0.0 <= p <= part.share + 1e-12 for p in part.parts), (seed, kind)
        assert part.share <= sum(part.parts) + 1e-12
    busy = 1.0 - summary.none_share
    assert max(p.share for p in summary.kinds.values()) <= busy + 1e-12
    assert busy <= sum(p.share for p in summary.kinds.values()) + 1e-12
    best = max(summary.kinds.values(), key=lambda p: p.share)
    assert summary.first_to_relax is not None
    assert summary.kinds[summary.first_to_relax].share == best.share
    data = json.loads(json.dumps(act.to_json()))
    assert set(data) == {*(k.value for k in LimitKind), "none", "first_to_relax", "duration_s"}
    assert data["velocity"]["joints"] == list(summary.kinds[LimitKind.VELOCITY].parts)
    assert data["first_to_relax"] == summary.first_to_relax.value


def test_activity_agrees_with_the_sampled_values(long_move):
    """Each joint kind's mask is exactly ``|value| >= ratio * bound`` at the samples."""
    act = active_limits(long_move, ROBOT, LIMITS, [], 0.02, ratio=0.9)
    _, qd, qdd, qddd = long_move.evaluate(act.t_s)
    for kind, value, bound in (
        (LimitKind.VELOCITY, qd, LIMITS.velocity),
        (LimitKind.ACCELERATION, qdd, LIMITS.acceleration),
        (LimitKind.JERK, qddd, LIMITS.jerk),
    ):
        assert np.array_equal(act.active[kind], np.abs(value) >= 0.9 * bound), kind
    # A lower ratio only ever adds active samples.
    strict = active_limits(long_move, ROBOT, LIMITS, [], 0.02)
    for kind in LimitKind:
        assert not np.any(strict.active[kind] & ~act.active[kind]), kind


@pytest.mark.parametrize(
    ("option", "value"),
    [("ratio", 0.0), ("ratio", 1.5), ("ratio", math.nan), ("clearance_band_m", math.inf)],
)
def test_bad_options_are_refused_by_name(long_move, option, value):
    with pytest.raises(ValueError, match=option):
        active_limits(long_move, ROBOT, LIMITS, [], 0.02, **{option: value})


def test_a_negative_margin_is_refused(long_move):
    with pytest.raises(ValueError, match="margin_m"):
        active_limits(long_move, ROBOT, LIMITS, [], -0.01)
