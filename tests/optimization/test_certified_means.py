"""What certified means is the same in every problem: the plane's and the arm's certificates apply
the same tolerances (tpp.tolerances) to the same checks (docs/formats.md, "What certified means").

Each case takes a certified motion of either problem and moves it just past one tolerance, or
just inside it: both certificates must agree.
"""

from dataclasses import dataclass

import numpy as np
import pytest

from optimization.arm.checks import arm_certificate
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion
from optimization.core.timing import time_line
from optimization.plane.checks import plane_certificate
from scara import Scara, fk
from tpp.problem.scenario import MapSpec, Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.tolerances import JOINT_TOL, REST_TOL

ROBOT = Scara()
MAP = MapSpec(origin=(-1.0, -1.0), size=(2.0, 2.0), resolution_m=0.01)


@dataclass(frozen=True)
class Moved:
    """``base`` moved by ``offset`` plus ``drift`` per second in every joint."""

    base: Motion
    offset: np.ndarray
    drift: np.ndarray

    @property
    def duration_s(self):
        return self.base.duration_s

    def breakpoints_s(self):
        return self.base.breakpoints_s()

    def evaluate(self, t):
        q, qd, qdd, qddd = self.base.evaluate(t)
        tt = np.asarray(t, dtype=float).reshape(-1, 1)
        return q + self.offset + self.drift * tt, qd + self.drift, qdd, qddd


def plane_case():
    """A rest-to-rest move of joints 1-2 that ends with theta2 on its upper limit."""
    q0, q1 = np.array([0.3, 2.0]), np.array([0.6, ROBOT.q_upper()[1]])
    motion = time_line(ROBOT, JointLimits.plane(ROBOT), q0, q1)
    scenario = Scenario(
        map=MAP,
        safety_margin_m=1e-3,
        start=tuple(fk(ROBOT, q0).tolist()),
        goal=tuple(fk(ROBOT, q1).tolist()),
    )

    def certify(m):
        return plane_certificate(m, scenario, robot=ROBOT)

    return motion, certify, 2


def arm_case():
    """A rest-to-rest move of the whole arm that ends with the quill fully up (d3 = 0)."""
    q0, q1 = np.array([0.3, 1.0, 0.1]), np.array([0.6, 1.5, 0.0])
    limits = JointLimits.arm(ROBOT)
    motion = time_line(ROBOT, limits, q0, q1)
    scenario = Scenario3D(map=MAP, safety_margin_m=1e-3, start=(0, 0, 0), goal=(0, 0, 0))

    def certify(m):
        return arm_certificate(m, scenario, robot=ROBOT, limits=limits, start=q0, goal=q1)

    return motion, certify, 3


CASES = {"plane": plane_case, "arm": arm_case}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    return CASES[request.param]()


def test_the_motion_resting_on_a_joint_limit_is_certified(case):
    motion, certify, _ = case
    cert = certify(motion)
    assert cert.ok, cert.failures


@pytest.mark.parametrize(("factor", "fails"), [(10.0, True), (0.1, False)])
def test_a_joint_limit_is_kept_to_joint_tol(case, factor, fails):
    motion, certify, dof = case
    # The last joint of the case ends on a limit (theta2 upper, d3 lower): move it past by a
    # multiple of the tolerance.
    offset = np.zeros(dof)
    offset[-1] = factor * JOINT_TOL * (1.0 if dof == 2 else -1.0)
    cert = certify(Moved(motion, offset, np.zeros(dof)))
    assert ("joint_position" in cert.failed_checks) is fails, cert.failures
    assert set(cert.failed_checks) <= {"joint_position"}


@pytest.mark.parametrize(("factor", "fails"), [(10.0, True), (0.1, False)])
def test_rest_at_both_ends_is_kept_to_rest_tol(case, factor, fails):
    motion, certify, dof = case
    # A drift into the joint box (the case's last joint ends on a limit: inward is down for
    # theta2 on its upper limit, up for d3 on its lower one).
    drift = np.full(dof, factor * REST_TOL * (-1.0 if dof == 2 else 1.0))
    cert = certify(Moved(motion, np.zeros(dof), drift))
    assert ("rest" in cert.failed_checks) is fails, cert.failures
    assert set(cert.failed_checks) <= {"rest"}
    if fails:
        assert any(f.startswith("not at rest at an end") for f in cert.failures)


def test_a_rate_limit_breaks_the_same_way_in_both(case):
    motion, certify, _ = case
    from optimization.core.motion import ScaledMotion

    cert = certify(ScaledMotion(motion, 0.9))  # 10 % faster: past its binding limit
    assert not cert.ok
    assert set(cert.failed_checks) & {"velocity", "acceleration", "jerk", "effort"}
    assert all(" of joint " in f for f in cert.failures)
