"""Rates and torques bounded between samples (optimization.core.bounds, in the certificate), on
motions of joints 1-2."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optimization.core.bounds import MAX_REFINE
from optimization.core.certificate import certify
from optimization.core.limits import JointLimits
from optimization.core.motion import ScaledMotion, SplineMotion
from optimization.plane.checks import plane_certificate
from scara import Scara, fk, inverse_dynamics
from tpp.problem.scenario import MapSpec, Scenario

ROBOT = Scara()
LIMITS = {
    "velocity": np.asarray(ROBOT.velocity),
    "acceleration": np.asarray(ROBOT.acceleration),
    "jerk": np.asarray(ROBOT.jerk),
    "effort": np.asarray(ROBOT.torque),
}


def rate_bounds(motion, robot, *, dt_s, max_refine=MAX_REFINE):
    """The certificate of ``motion`` with no part but the rates (its ``ratios`` are the bounds)."""
    return certify(motion, robot, JointLimits.plane(robot), dt_s=dt_s, max_refine=max_refine)


def dense_ratios(motion, n=40_001):
    """Each quantity's largest value over ``n`` samples divided by its limit, per joint."""
    t = np.linspace(0.0, motion.duration_s, n)
    q, qd, qdd, qddd = motion.evaluate(t)
    values = {
        "velocity": qd,
        "acceleration": qdd,
        "jerk": qddd,
        "effort": inverse_dynamics(ROBOT, q, qd, qdd),
    }
    return {k: np.abs(v).max(axis=0) / LIMITS[k] for k, v in values.items()}


def spline(cp, duration):
    """A quartic B-spline in time (KTO's order 5) from rest to rest at the ends."""
    cp = np.asarray(cp, dtype=float)
    cp = np.vstack([cp[:1], cp[:1], cp[:1], cp[1:-1], cp[-1:], cp[-1:], cp[-1:]])
    return SplineMotion.from_control_points(cp, 5, duration)


@settings(max_examples=40, deadline=None)
@given(
    cp=st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-2.3, 2.3)), min_size=2, max_size=6).map(
        np.array
    ),
    duration=st.floats(0.3, 3.0),
    dt=st.sampled_from([1e-3, 5e-3, 2e-2]),
)
def test_the_bounds_hold_between_samples(cp, duration, dt):
    motion = spline(cp, duration)
    bound = rate_bounds(motion, ROBOT, dt_s=dt)
    dense = dense_ratios(motion)
    for name, ratios in bound.ratios.items():
        assert np.all(dense[name] <= np.asarray(ratios) * (1 + 1e-9) + 1e-12), name


@pytest.mark.parametrize("seed", [5, 6, 7])
def test_the_halvings_clear_a_motion_just_inside_its_binding_limit(seed):
    # The binding quantity's true peak at 1 - 1e-6 of its limit: the halvings bring its bound
    # below the limit; samples 20 ms apart without them do not.
    rng = np.random.default_rng(seed)
    base = spline(rng.uniform(-1.5, 1.5, size=(5, 2)), 1.0)
    dense0 = dense_ratios(base)
    power = {"velocity": 1, "acceleration": 2, "jerk": 3, "effort": 2}
    factors = {k: float(v.max()) ** (1 / power[k]) for k, v in dense0.items()}
    binding = max(factors, key=factors.__getitem__)
    motion = ScaledMotion(base, factors[binding] / (1 - 1e-6) ** (1 / power[binding]))
    bound = rate_bounds(motion, ROBOT, dt_s=0.02)
    dense = dense_ratios(motion, 400_001)
    assert float(dense[binding].max()) == pytest.approx(1 - 1e-6, abs=1e-8)
    for name, ratios in bound.ratios.items():
        assert np.all(dense[name] <= np.asarray(ratios) * (1 + 1e-9)), name
    assert max(max(r) for r in bound.ratios.values()) <= 1.0 + 1e-9
    coarse = rate_bounds(motion, ROBOT, dt_s=0.02, max_refine=0)
    assert max(coarse.ratios[binding]) > 1.0 + 1e-9


def _scenario(motion):
    q0, q1 = (motion.evaluate(np.array([t]))[0][0] for t in (0.0, motion.duration_s))
    return Scenario(
        map=MapSpec(origin=(-1.0, -1.0), size=(2.0, 2.0), resolution_m=0.01),
        safety_margin_m=0.0,
        start=tuple(fk(ROBOT, q0).tolist()),
        goal=tuple(fk(ROBOT, q1).tolist()),
        obstacles=(),
    )


def test_a_torque_peak_between_samples_fails_the_certificate():
    # Joint 1 swings with joint 2 folded: tau1 peaks once. The torque limit is set 0.05 % below
    # that peak, and the samples fall on either side of it.
    base = spline([[-1.0, 1.2], [0.2, 1.2], [1.0, 1.2]], 1.0)
    slow = max(float(v.max()) ** (1 / p) for v, p in zip(_rates(base), (1, 2, 3), strict=True))
    motion = ScaledMotion(base, 2.0 * slow)  # half the rate limits or less
    t = np.linspace(0.0, motion.duration_s, 200_001)
    q, qd, qdd, _ = motion.evaluate(t)
    tau = np.abs(inverse_dynamics(ROBOT, q, qd, qdd)[:, 0])
    i = int(np.argmax(tau))
    robot = dataclasses.replace(ROBOT, torque=(float(tau[i]) / 1.0005, ROBOT.torque[1]))
    dt = t[i] / 6.5  # the peak midway between two samples
    sampled = inverse_dynamics(robot, *motion.evaluate(np.arange(0, motion.duration_s, dt))[:3])
    assert np.abs(sampled[:, 0]).max() < robot.torque[0]  # every sample keeps the limit
    cert = plane_certificate(motion, _scenario(motion), robot=robot, dt_s=dt)
    assert not cert.ok
    assert cert.failed_checks == ("effort",), cert.failures
    assert "between samples" in cert.failures[0]
    assert cert.margins["effort"] >= 0.0  # the sampled slack, as reported in the result file
    assert max(cert.ratios["effort"]) >= 1.0005 * (1 - 1e-9)  # the true peak
    # With the limit 0.05 % above the peak the same certificate passes.
    robot = dataclasses.replace(ROBOT, torque=(float(tau[i]) * 1.0005, ROBOT.torque[1]))
    assert plane_certificate(motion, _scenario(motion), robot=robot, dt_s=dt).ok


def _rates(motion):
    r = dense_ratios(motion)
    return r["velocity"], r["acceleration"], r["jerk"]
