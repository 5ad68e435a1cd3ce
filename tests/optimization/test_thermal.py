"""The thermal check of a repeated cycle: RMS efforts, time scaling, extra dwell, the fix."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import ScaledMotion, sample_times
from optimization.core.timing import polyline_motion
from optimization.cycle.thermal import (
    FixKind,
    ThermalError,
    ThermalLeg,
    cycle_time_s,
    enforce_thermal,
    rms_efforts,
    thermal_check,
)
from scara import Scara, ScaraError
from scara.dynamics import STANDARD_GRAVITY_M_S2 as G

BIG = 1e6  # a rating that never binds


def leg_of(t, tau1, tau2, d3_dd, carried_kg, dwell_s, dwell_carried_kg):
    """A leg from sampled torques and joint 3's acceleration (f3 = m (d3_dd - g))."""
    t = np.asarray(t, dtype=float)
    effort = np.column_stack(
        [np.broadcast_to(v, t.shape) for v in (tau1, tau2, carried_kg * (d3_dd - G))]
    )
    return ThermalLeg(t, effort, carried_kg, dwell_s, dwell_carried_kg)


def rms_by_hand(legs):
    """The cycle's RMS efforts straight from the definition, with numpy's trapezoid."""
    energy = np.zeros(3)
    time = 0.0
    for leg in legs:
        energy += np.trapezoid(leg.effort**2, leg.t, axis=0)
        energy[2] += (leg.dwell_carried_kg * G) ** 2 * leg.dwell_s
        time += leg.t[-1] + leg.dwell_s
    return np.sqrt(energy / time)


def scaled_by_hand(leg, k):
    """The leg run k times slower, its samples rebuilt: t k, tau / k^2, f3 keeping gravity."""
    weight = leg.carried_kg * G
    effort = leg.effort.copy()
    effort[:, :2] /= k**2
    effort[:, 2] = (leg.effort[:, 2] + weight) / k**2 - weight
    return ThermalLeg(leg.t * k, effort, leg.carried_kg, leg.dwell_s, leg.dwell_carried_kg)


def random_legs(seed, n_legs):
    """Irregularly sampled legs with random efforts, not rest to rest (int d3_dd != 0)."""
    rng = np.random.default_rng(seed)
    legs = []
    for _ in range(n_legs):
        n = int(rng.integers(2, 120))
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-3, 2e-2, n - 1))])
        legs.append(
            leg_of(
                t,
                rng.normal(0.0, 2.0, n),
                rng.normal(0.0, 1.0, n),
                rng.normal(rng.uniform(-3, 3), 4.0, n),
                carried_kg=float(rng.uniform(0.0, 3.0)),
                dwell_s=float(rng.choice([0.0, rng.uniform(0.0, 1.0)])),
                dwell_carried_kg=float(rng.uniform(0.0, 3.0)),
            )
        )
    return legs


def holds(legs, rated, **amount):
    return bool(np.all(rms_efforts(legs, **amount) <= np.asarray(rated)))


def least_time_by_bisection(legs, rated, remedy):
    """Cycle time of the least amount of ``remedy`` that holds, by bisection on rms_efforts
    (independent of the module's closed forms; assumes the amounts that hold are a half-line)."""
    key, lo = ("scale", 1.0) if remedy == "scale" else ("extra_dwell_s", 0.0)
    hi = lo + 1.0
    while not holds(legs, rated, **{key: hi}):
        hi = lo + 2.0 * (hi - lo)
        assert hi < 1e9, "the remedy never holds"
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if holds(legs, rated, **{key: mid}) else (mid, hi)
    return cycle_time_s(legs, **{key: hi})


def shorter_amount(legs, fix, remedy, factor=0.98):
    """The amount of ``remedy`` whose cycle is ``factor`` times the fix's (never below none)."""
    if remedy == "scale":
        moving = cycle_time_s(legs, scale=2.0) - cycle_time_s(legs, scale=1.0)
        rest = cycle_time_s(legs, scale=1.0) - moving
        return {"scale": max(1.0, (factor * fix.cycle_time_s - rest) / moving)}
    return {"extra_dwell_s": max(0.0, factor * fix.cycle_time_s - cycle_time_s(legs))}


# Scara's continuous ratings ---------------------------------------------------------------------
def test_rated_continuous_defaults_to_half_the_peaks():
    robot = Scara()
    np.testing.assert_allclose(
        robot.rated_continuous(), [robot.torque[0] / 2, robot.torque[1] / 2, robot.d3_force / 2]
    )
    assert robot.rated_continuous().shape == (3,)


def test_rated_continuous_takes_the_given_fields():
    robot = Scara(continuous_torque=(1.5, 0.3), continuous_d3_force=45)
    np.testing.assert_allclose(robot.rated_continuous(), [1.5, 0.3, 45.0])
    assert isinstance(robot.continuous_d3_force, float)
    only_force = dataclasses.replace(Scara(), continuous_d3_force=20.0)
    np.testing.assert_allclose(only_force.rated_continuous(), [1.0, 0.4, 20.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"continuous_torque": (1.0,)}, r"robot\.continuous_torque must be 2"),
        ({"continuous_torque": (1.0, math.nan)}, r"robot\.continuous_torque must be 2"),
        ({"continuous_torque": (0.0, 0.4)}, r"robot\.continuous_torque\[0\]"),
        ({"continuous_torque": (1.0, 0.9)}, r"robot\.continuous_torque\[1\].*0\.8"),
        ({"continuous_d3_force": -1.0}, r"robot\.continuous_d3_force"),
        ({"continuous_d3_force": 61.0}, r"robot\.continuous_d3_force.*60"),
    ],
)
def test_bad_continuous_ratings_are_refused_by_name(kwargs, match):
    with pytest.raises(ScaraError, match=match):
        Scara(**kwargs)


# Reference values ----------------------------------------------------------------------------
def test_constant_efforts_give_the_exact_rms():
    t1, t2 = np.linspace(0.0, 2.0, 21), np.linspace(0.0, 0.5, 6)
    legs = [
        leg_of(t1, 1.5, -0.5, 0.0, carried_kg=1.2, dwell_s=1.0, dwell_carried_kg=0.8),
        leg_of(t2, 0.5, 0.3, 0.0, carried_kg=2.0, dwell_s=0.25, dwell_carried_kg=1.2),
    ]
    time = 2.0 + 1.0 + 0.5 + 0.25
    expected = np.sqrt(
        [
            (1.5**2 * 2.0 + 0.5**2 * 0.5) / time,
            (0.5**2 * 2.0 + 0.3**2 * 0.5) / time,
            ((1.2 * G) ** 2 * 2.0 + (0.8 * G) ** 2 + (2.0 * G) ** 2 * 0.5 + (1.2 * G) ** 2 * 0.25)
            / time,
        ]
    )
    np.testing.assert_allclose(rms_efforts(legs), expected, rtol=1e-12)
    assert cycle_time_s(legs) == pytest.approx(time, rel=1e-15)


def test_a_sine_gives_the_analytic_rms():
    period, amp_tau, amp_acc, mass = 0.8, 1.7, 3.0, 1.5
    t = np.linspace(0.0, period, 801)
    w = 2.0 * np.pi / period
    leg = leg_of(
        t,
        amp_tau * np.sin(w * t),
        np.zeros_like(t),
        amp_acc * np.sin(w * t),
        carried_kg=mass,
        dwell_s=0.0,
        dwell_carried_kg=mass,
    )
    # int (A sin)^2 = A^2 P / 2; int m^2 (a sin - g)^2 = m^2 (a^2 / 2 + g^2) P (the cross term is 0)
    expected = [amp_tau / math.sqrt(2.0), 0.0, mass * math.sqrt(amp_acc**2 / 2.0 + G**2)]
    np.testing.assert_allclose(rms_efforts([leg]), expected, rtol=1e-9)


@pytest.mark.parametrize("seed", [3, 41, 2024])
def test_rms_matches_the_definition_on_random_legs(seed):
    legs = random_legs(seed, 3)
    np.testing.assert_allclose(rms_efforts(legs), rms_by_hand(legs), rtol=1e-12)


@pytest.mark.parametrize("seed", [5, 77])
@pytest.mark.parametrize("k", [1.0, 1.37, 4.0, 0.8])
def test_time_scaling_equals_resampling_the_slower_motion(seed, k):
    legs = random_legs(seed, 2)
    slower = [scaled_by_hand(leg, k) for leg in legs]
    np.testing.assert_allclose(rms_efforts(legs, scale=k), rms_by_hand(slower), rtol=1e-10)
    assert cycle_time_s(legs, scale=k) == pytest.approx(cycle_time_s(slower), rel=1e-12)


def test_extra_dwell_equals_a_longer_rest_at_the_lightest_hold():
    legs = random_legs(11, 3)
    lightest = min(range(3), key=lambda i: legs[i].dwell_carried_kg)
    longer = list(legs)
    longer[lightest] = dataclasses.replace(legs[lightest], dwell_s=legs[lightest].dwell_s + 0.7)
    np.testing.assert_allclose(
        rms_efforts(legs, extra_dwell_s=0.7), rms_by_hand(longer), rtol=1e-12
    )
    assert cycle_time_s(legs, extra_dwell_s=0.7) == pytest.approx(cycle_time_s(longer))


def test_the_input_is_not_modified_and_legs_are_read_only():
    t = np.linspace(0.0, 1.0, 11)
    effort = np.ones((11, 3))
    leg = ThermalLeg(t, effort, 1.0, 0.5, 1.0)
    effort[0, 0] = 9.0
    assert leg.effort[0, 0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        leg.t[0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t": [0.0]}, r"leg\.t must have shape"),
        ({"t": [0.1, 0.5, 1.0]}, r"leg\.t must be finite and start at 0"),
        ({"t": [0.0, 0.5, 0.5]}, r"strictly increasing, got t\[1\]"),
        ({"effort": np.zeros((3, 2))}, r"leg\.effort must have shape \(3, 3\)"),
        ({"carried_kg": -1.0}, r"leg\.carried_kg"),
        ({"dwell_s": math.inf}, r"leg\.dwell_s"),
    ],
)
def test_malformed_legs_are_refused_by_name(kwargs, match):
    args = {
        "t": [0.0, 0.5, 1.0],
        "effort": np.zeros((3, 3)),
        "carried_kg": 1.0,
        "dwell_s": 0.0,
        "dwell_carried_kg": 1.0,
    }
    with pytest.raises(ValueError, match=match):
        ThermalLeg(**(args | kwargs))


def test_bad_cycles_and_ratings_are_refused():
    leg = leg_of(np.linspace(0, 1, 5), 1.0, 0.0, 0.0, 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="at least one leg"):
        rms_efforts([])
    with pytest.raises(ValueError, match="rated must be 3 positive"):
        thermal_check([leg], [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="scale"):
        rms_efforts([leg], scale=0.0)
    with pytest.raises(ValueError, match="extra_dwell_s"):
        cycle_time_s([leg], extra_dwell_s=-1.0)


# The report and the fix ------------------------------------------------------------------------
def scale_case():
    """Joints 1-2 hot on long legs, joint 3 light: slowing down is the cheaper remedy."""
    t = np.linspace(0.0, 1.0, 1001)
    return [leg_of(t, 2.0, 0.3, 0.0, carried_kg=0.1, dwell_s=0.5, dwell_carried_kg=0.1)]


def dwell_case():
    """Joint 3 hot from carrying a heavy part, a light rest: dwelling is the cheaper remedy
    (slowing down only approaches gravity's floor, sqrt(C / L) = 17.69 N)."""
    t = np.linspace(0.0, 1.0, 1001)
    acc = 8.0 * np.sin(2.0 * np.pi * t)
    return [
        leg_of(t, 0.3 * np.sin(2 * np.pi * t), 0.0, acc, 2.5, dwell_s=0.1, dwell_carried_kg=2.5),
        leg_of(t, 0.2 * np.sin(2 * np.pi * t), 0.0, acc, 0.5, dwell_s=0.2, dwell_carried_kg=0.5),
    ]


CASES = {
    "scale": (scale_case, [1.0, 0.4, 30.0], FixKind.SCALE),
    "dwell": (dwell_case, [1.0, 0.4, 18.5], FixKind.DWELL),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_violating_cycle_is_reported_and_fixed_by_the_cheaper_remedy(name):
    build, rated, kind = CASES[name]
    legs = build()
    before = thermal_check(legs, rated)
    assert not before.ok
    np.testing.assert_allclose(before.ratio, before.rms / np.asarray(rated), rtol=1e-15)
    fix = enforce_thermal(legs, rated)
    assert fix.kind == kind
    assert fix.report.ok
    assert np.all(fix.report.ratio <= 1 + 1e-9)
    assert fix.cycle_time_s == pytest.approx(
        cycle_time_s(legs, scale=fix.scale, extra_dwell_s=fix.extra_dwell_s), rel=1e-15
    )
    # Minimal: the same remedy with a cycle 2 % shorter does not hold.
    assert not holds(legs, rated, **shorter_amount(legs, fix, kind.value))
    # Each remedy's amount matches an independent bisection, and the other one is slower.
    assert fix.cycle_time_s == pytest.approx(
        least_time_by_bisection(legs, rated, kind.value), rel=1e-6
    )
    other = "dwell" if kind == FixKind.SCALE else "scale"
    assert least_time_by_bisection(legs, rated, other) > 1.02 * fix.cycle_time_s


def test_scaling_always_wins_when_only_joints_1_2_are_hot():
    # The slow-down that makes joint i hold gives T_scale = E_i k^-3 / r_i^2, while a dwell needs
    # T_dwell = E_i / r_i^2: slowing down is k^3 times cheaper.
    for seed in (1, 8, 23):
        legs = random_legs(seed, 2)
        rated = [0.5 * rms_efforts(legs)[0], 0.4 * rms_efforts(legs)[1], BIG]
        fix = enforce_thermal(legs, rated)
        assert fix.kind == FixKind.SCALE
        dwell_time = least_time_by_bisection(legs, rated, "dwell")
        assert fix.cycle_time_s * fix.scale**3 <= dwell_time * (1 + 1e-6)


def test_a_cycle_that_holds_needs_no_fix():
    legs = scale_case()
    fix = enforce_thermal(legs, [BIG, BIG, BIG])
    assert (fix.kind, fix.scale, fix.extra_dwell_s) == (FixKind.NONE, 1.0, 0.0)
    assert fix.kind == "none"
    assert fix.cycle_time_s == cycle_time_s(legs)


def test_gravity_beyond_the_rated_force_raises_naming_joint_3():
    t = np.linspace(0.0, 1.0, 101)
    legs = [leg_of(t, 0.1, 0.1, 0.5 * np.sin(2 * np.pi * t), 2.5, 0.5, 2.5)]
    assert not thermal_check(legs, [1.0, 1.0, 20.0]).ok
    with pytest.raises(ThermalError, match=r"^joint 3: .*24\.525 N") as info:
        enforce_thermal(legs, [1.0, 1.0, 20.0])
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_a_heavy_rest_caps_the_dwell_and_scaling_fixes_it():
    # The rest holds more than joint 3's rating: dwelling only heats it; slowing down helps.
    t = np.linspace(0.0, 1.0, 1001)
    legs = [leg_of(t, 2.0, 0.0, 0.0, 0.2, dwell_s=0.1, dwell_carried_kg=2.5)]
    rated = [1.0, 1.0, 20.0]
    fix = enforce_thermal(legs, rated)
    assert fix.kind == FixKind.SCALE
    assert fix.report.ok


def test_joints_1_2_needing_more_rest_than_joint_3_can_afford_raises_naming_joint_3():
    # Joint 3 holds at first (a downward acceleration offsets gravity) but both remedies heat
    # it: slowing down restores gravity (-> 24.5 N), resting holds 2.5 kg (24.5 N > 16 N); joint
    # 1 needs 2.9 s more rest, joint 3 affords 0.22 s.
    t = np.linspace(0.0, 1.0, 1001)
    legs = [leg_of(t, 2.0, 0.0, 5.0, 2.5, dwell_s=0.1, dwell_carried_kg=2.5)]
    rated = [1.0, 1.0, 16.0]
    assert thermal_check(legs, rated).ratio[2] < 1
    with pytest.raises(ThermalError, match=r"^joint 3: "):
        enforce_thermal(legs, rated)
    assert not holds(legs, rated, extra_dwell_s=2.9)
    assert holds(legs, [1.0, 1.0, BIG], extra_dwell_s=2.9)


def test_reports_and_fixes_are_plain_json():
    legs = dwell_case()
    fix = enforce_thermal(legs, [1.0, 0.4, 18.5])
    report = json.loads(json.dumps(thermal_check(legs, [1.0, 0.4, 18.5]).to_json()))
    assert set(report) == {"rms", "rated", "ratio", "ok"}
    assert report["ok"] is False
    assert len(report["rms"]) == 3
    out = json.loads(json.dumps(fix.to_json()))
    assert out["kind"] == "dwell"
    assert out["report"]["ok"] is True


# Properties ------------------------------------------------------------------------------------
@settings(max_examples=80)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_legs=st.integers(1, 3),
    factors=st.tuples(*(st.floats(0.3, 1.5),) * 3),
)
def test_the_fix_always_holds_and_is_minimal(seed, n_legs, factors):
    legs = random_legs(seed, n_legs)
    rated = np.maximum(rms_efforts(legs) * np.array(factors), 1e-3)
    try:
        fix = enforce_thermal(legs, rated)
    except ThermalError as error:
        assert str(error).startswith("joint 3:")
        for k in np.geomspace(1.0, 1e4, 60):
            assert not holds(legs, rated, scale=float(k))
            assert not holds(legs, rated, extra_dwell_s=float(k - 1.0) * cycle_time_s(legs))
        return
    assert fix.report.ok
    assert np.all(fix.report.ratio <= 1 + 1e-9), f"seed={seed} n_legs={n_legs}"
    np.testing.assert_allclose(
        fix.report.rms, rms_efforts(legs, scale=fix.scale, extra_dwell_s=fix.extra_dwell_s)
    )
    if fix.kind == FixKind.NONE:
        assert thermal_check(legs, rated).ok
        return
    assert not holds(legs, rated, **shorter_amount(legs, fix, fix.kind.value))
    # Neither remedy reaches the ratings on a shorter cycle (checked on a grid of times).
    base = cycle_time_s(legs)
    moving = cycle_time_s(legs, scale=2.0) - base
    for time in np.linspace(base, fix.cycle_time_s * (1 - 1e-6), 40):
        assert not holds(legs, rated, scale=1.0 + (time - base) / moving)
        assert not holds(legs, rated, extra_dwell_s=time - base)


@settings(max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), n_legs=st.integers(1, 3))
def test_rms_of_joints_1_2_never_rises_with_the_slow_down(seed, n_legs):
    legs = random_legs(seed, n_legs)
    rms = np.array([rms_efforts(legs, scale=k)[:2] for k in np.geomspace(1.0, 50.0, 40)])
    assert np.all(np.diff(rms, axis=0) <= 1e-12 * rms[:-1])


# A real motion ---------------------------------------------------------------------------------
PAYLOAD_KG = 0.5
WAYPOINTS = np.array([[0.0, 0.0, 0.0], [0.6, -0.5, 0.0], [0.6, -0.5, 0.12], [0.0, 0.0, 0.0]])


@pytest.fixture(scope="module")
def real_motion():
    robot = Scara()
    limits = JointLimits.arm(robot, PAYLOAD_KG)
    return robot, limits, polyline_motion(robot, limits, WAYPOINTS)


def sampled_leg(robot, limits, motion, t, *, dwell_s):
    q, qd, qdd, _ = motion.evaluate(t)
    carried = robot.m3_kg + limits.payload_kg
    return ThermalLeg(t, efforts(robot, limits, q, qd, qdd), carried, dwell_s, carried)


def test_a_real_motion_holds_its_weight_at_rest(real_motion):
    robot, limits, motion = real_motion
    t = sample_times(motion.duration_s, 1e-3)
    leg = sampled_leg(robot, limits, motion, t, dwell_s=0.3)
    rests = np.clip(motion.starts_s, 0.0, motion.duration_s)  # every part is rest to rest
    _, qd, qdd, _ = motion.evaluate(rests)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    at_rest = efforts(robot, limits, motion.evaluate(rests)[0], qd, qdd)
    np.testing.assert_allclose(at_rest[:, 2], -(robot.m3_kg + PAYLOAD_KG) * G, rtol=1e-6)
    np.testing.assert_allclose(at_rest[:, :2], 0.0, atol=1e-6)
    np.testing.assert_allclose(leg.effort[[0, -1], 2], -(robot.m3_kg + PAYLOAD_KG) * G, rtol=1e-6)


def test_the_thermal_report_of_a_real_motion_is_finite_and_consistent(real_motion):
    robot, limits, motion = real_motion
    rated = robot.rated_continuous()
    t = sample_times(motion.duration_s, 1e-3)
    leg = sampled_leg(robot, limits, motion, t, dwell_s=0.3)
    report = thermal_check([leg], rated)
    assert np.all(np.isfinite(report.rms)) and np.all(report.rms > 0)
    np.testing.assert_allclose(report.ratio, report.rms / rated, rtol=1e-15)
    assert report.ok == bool(np.all(report.ratio <= 1))
    np.testing.assert_allclose(report.rms, rms_by_hand([leg]), rtol=1e-12)
    # Bounded by the peaks and, for joint 3, at least the mean force (Cauchy-Schwarz).
    assert np.all(report.rms <= np.max(np.abs(leg.effort), axis=0) * (1 + 1e-12))
    mean_f3 = (np.trapezoid(leg.effort[:, 2], t) - (leg.dwell_carried_kg * G) * 0.3) / (t[-1] + 0.3)
    assert report.rms[2] >= abs(mean_f3)
    # The trapezoid rule has converged at 1 ms: four times denser agrees.
    finer = sampled_leg(robot, limits, motion, sample_times(motion.duration_s, 2.5e-4), dwell_s=0.3)
    np.testing.assert_allclose(rms_efforts([finer]), report.rms, rtol=1e-3)


@pytest.mark.parametrize("k", [1.6, 3.0])
def test_scaling_a_real_motion_matches_its_dynamics(real_motion, k):
    robot, limits, motion = real_motion
    t = sample_times(motion.duration_s, 1e-3)
    leg = sampled_leg(robot, limits, motion, t, dwell_s=0.3)
    slower = sampled_leg(robot, limits, ScaledMotion(motion, k), t * k, dwell_s=0.3)
    np.testing.assert_allclose(rms_efforts([leg], scale=k), rms_efforts([slower]), rtol=1e-9)


def test_a_real_cycle_is_fixed_to_its_ratings(real_motion):
    robot, limits, motion = real_motion
    t = sample_times(motion.duration_s, 1e-3)
    legs = [sampled_leg(robot, limits, motion, t, dwell_s=0.2)]
    rated = 0.5 * rms_efforts(legs)  # hot everywhere, gravity's floor included
    rated[2] = max(rated[2], 1.05 * (robot.m3_kg + PAYLOAD_KG) * G)
    fix = enforce_thermal(legs, rated)
    assert fix.kind in (FixKind.SCALE, FixKind.DWELL)
    assert fix.report.ok
    assert not holds(legs, rated, **shorter_amount(legs, fix, fix.kind.value))
