"""Starts and goals on the map's edge (issue 21, defect 10): a version-2 end within the map's
1e-6 m tolerance outside it loaded, then answered "no path" after 10-24 s, where the same end on
the edge planned. The first-order speed bound cannot prove a piece that leaves a tool tip resting
on the edge; the map's box gives a second-order one."""

import numpy as np
import pytest

from scara import Scara, ik
from tpp.cspace.checker import ArmChecker
from tpp.load import parse_scenario
from tpp.planning import plan

ROBOT = Scara()
#: The map x in [-0.5, 0.5], y in [-0.5, 0.3].
MAP = {"origin": [-0.5, -0.5], "size": [1.0, 0.8], "resolution": 0.01}


def _scenario(start):
    return parse_scenario(
        {
            "version": 2,
            "map": MAP,
            "safety_margin": 0.01,
            "obstacles": [
                {"type": "circle", "center": [-0.25, -0.1], "radius": 0.05, "height": 0.3}
            ],
            "start": [*start, 0.1],
            "goal": [0.0, -0.3, 0.05],
        }
    )


@pytest.mark.parametrize("side", ["right", "left", "bottom", "top"])
@pytest.mark.parametrize("outside_m", [0.0, 9e-7])
def test_an_end_on_or_just_outside_the_map_edge_plans(side, outside_m):
    start = {
        "right": (0.5 + outside_m, 0.1),
        "left": (-0.5 - outside_m, 0.1),
        "bottom": (0.0, -0.5 - outside_m),
        "top": (0.1, 0.3 + outside_m),
    }[side]
    result = plan(_scenario(start), method="tpp")  # raised NoPathError
    np.testing.assert_allclose(result.points[0][:2], start, atol=1e-12)
    assert result.q.shape[0] >= 2


def _checker():
    scenario = _scenario((0.5, 0.1))
    return ArmChecker.from_scenario(scenario, ROBOT, float(ROBOT.d3_of_z_tip(0.1)))


def test_a_piece_leaving_a_tip_on_the_edge_is_proven():
    checker = _checker()
    for outside_m in (0.0, 5e-7, 9.9e-7):
        q = ik(ROBOT, (0.5 + outside_m, 0.1), elbow=1)
        inward = ik(ROBOT, (0.45, 0.12), elbow=1)
        assert checker.segments_free(q[None], inward[None])[0]
    beyond = ik(ROBOT, (0.5 + 2e-6, 0.1), elbow=1)
    assert not checker.segments_free(beyond[None], inward[None])[0]


def test_proven_segments_keep_the_tip_inside_the_map_everywhere():
    """The second-order bound is sound: every densely sampled point of a proven segment near the
    edge has its tool tip within the map's tolerance (an independent forward kinematics)."""
    checker = _checker()
    rng = np.random.default_rng(21)
    edge = ik(ROBOT, (0.5, 0.1), elbow=1)
    a = edge + rng.uniform(-0.05, 0.05, (400, 2))
    b = edge + rng.uniform(-0.3, 0.3, (400, 2))
    proven = checker.segments_free(a, b)
    assert 20 < proven.sum() < 400
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    for qa, qb in zip(a[proven], b[proven], strict=True):
        q = qa + s * (qb - qa)
        t1, t12 = q[:, 0], q[:, 0] + q[:, 1]
        x = ROBOT.l1_m * np.cos(t1) + ROBOT.l2_m * np.cos(t12)
        y = ROBOT.l1_m * np.sin(t1) + ROBOT.l2_m * np.sin(t12)
        assert np.all((x >= -0.5 - 1e-6) & (x <= 0.5 + 1e-6))
        assert np.all((y >= -0.5 - 1e-6) & (y <= 0.3 + 1e-6))
