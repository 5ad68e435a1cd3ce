"""Cycles whose legs, chosen one at a time, lock themselves out (issue 22, second point): the
first leg takes its natural elbow branch (+1, the faster one), arrives at B on it, and from B on
+1 no leg reaches C: a post stands where C's link 2 would be on +1, and the map keeps the tool
inside radius 0.64 m, so the arm can never straighten to change branch. The same cycle entirely
on -1 is collision-free; the legs' branches are then chosen for the whole cycle."""

import pytest

from optimization.cycle.plan import _leg_planner, _legs, plan_cycle
from scara import Scara
from tpp.errors import NoPathError
from tpp.load import parse_scenario

ROBOT = Scara()
LOCKOUT = {
    "version": 2,
    "name": "lockout",
    "map": {"origin": [-0.45, -0.45], "size": [0.9, 0.9], "resolution": 0.01},
    "safety_margin": 0.01,
    "obstacles": [
        {
            "id": "post",
            "type": "circle",
            "center": [0.3571, 0.2746],
            "radius": 0.025,
            "height": 0.35,
        }
    ],
    "cycle": {
        "stations": [
            {"id": "A", "point": [-0.1255, -0.4365, 0.05]},
            {"id": "B", "point": [0.3724, -0.3325, 0.05]},
            {"id": "C", "point": [0.3642, 0.3722, 0.05]},
        ],
        "closed": False,
    },
}


@pytest.fixture(scope="module")
def lockout():
    return parse_scenario(LOCKOUT)


def test_the_legs_chosen_one_at_a_time_lock_themselves_out(lockout):
    """The scene is what it claims: leg by leg (as before), no path from B to C."""
    timed_leg = _leg_planner(lockout, ROBOT, "tpp", None, 0, 1e-3)
    for change_elbow in (True, False):
        with pytest.raises(NoPathError, match="from B to C"):
            _legs(lockout, timed_leg, change_elbow)


def test_a_cycle_that_locks_itself_out_leg_by_leg_is_planned_on_the_other_branch(lockout):
    result = plan_cycle(lockout, robot=ROBOT)
    assert [lm.leg.label for lm in result.legs] == ["from A to B", "from B to C"]
    assert all(lm.plan.elbows == (-1, -1) for lm in result.legs)
    assert all(lm.optimized.certificate.ok for lm in result.legs)
    # Consecutive legs meet at their station on the same configuration.
    a, b = result.legs
    assert (a.plan.q[-1, :2] == b.plan.q[0, :2]).all()


def test_with_no_chain_the_error_names_the_leg_and_every_pair_of_branches():
    """Fixed to +1 at A, the cycle has no chain at all: say which leg and why."""
    scenario = parse_scenario({**LOCKOUT, "start_elbow": 1})
    with pytest.raises(NoPathError) as info:
        plan_cycle(scenario, robot=ROBOT)
    assert str(info.value) == (
        "from B to C on any elbow branch (elbow +1 to +1: no path; elbow +1 to -1: no path)"
    )
