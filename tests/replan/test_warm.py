"""The warm replanner's quick answer: ``unchanged`` at once only where the full certificate of
the rest of the motion in the new cell agrees; anything else as ``replan`` answers it."""

from __future__ import annotations

import numpy as np
import pytest

from optimization.replan import Outcome, Replanner, replan
from optimization.replan.cell import Cell
from optimization.replan.motions import Window
from scara import Scara
from scara.kinematics import fk, tip_points
from tests.replan.conftest import read, with_obstacles
from tests.replan.test_replan import ACROSS, BESIDE
from tpp.errors import ScenarioError
from tpp.load import parse_scenario

ROBOT = Scara()


def _near_path(doc, rng, count, version):
    """Disks whose distance to the tool path straddles the margin (some clear, some not)."""
    warm = Replanner.of(doc)
    ref = warm.source.pieces[0].reference
    t = np.linspace(0.0, ref.duration_s, 400)
    q = ref.evaluate(t)[0]
    path = fk(ROBOT, q[:, :2]) if version == 1 else tip_points(ROBOT, q)[:, :2]
    margin = doc["scenario"]["safety_margin"]
    out = []
    while len(out) < count:
        k = int(rng.integers(len(path)))
        angle = rng.uniform(0, 2 * np.pi)
        r = 0.01
        # The tool path for the plane; for the whole arm its links sweep a band beside it.
        offset = margin + r + rng.uniform(-0.005, 0.02 if version == 1 else 0.15)
        c = path[k] + offset * np.array([np.cos(angle), np.sin(angle)])
        o = {"type": "circle", "center": [float(c[0]), float(c[1])], "radius": r, "id": "near"}
        if version == 2:
            o["height"] = 0.3
        try:
            out.append(parse_scenario(with_obstacles(doc, o)))
        except ScenarioError:
            continue
    return warm, out


@pytest.mark.parametrize(("name", "version", "count"), [("default", 1, 40), ("arm_post", 2, 16)])
def test_the_quick_unchanged_agrees_with_the_full_certificate(planned, name, version, count):
    doc = read(planned[name])
    warm, cells = _near_path(doc, np.random.default_rng(7), count, version)
    piece = warm.source.pieces[0]
    rest = Window(piece.reference, 0.3, piece.duration_s)
    quick = refused = 0
    for cell in cells:
        bound = warm.quick_clearance(cell, 0.3)
        full = Cell(cell, ROBOT, piece.limits).certify(rest)
        assert bound is not None
        if bound >= 0.0:
            quick += 1
            assert full.ok  # never "unchanged" where the full certificate would not say so
        refused += not full.ok
    assert quick > 0 and refused > 0  # both sides of the margin were drawn


def test_the_warm_replanner_answers_as_replan_does_otherwise(planned):
    doc = read(planned["default"])
    warm = Replanner.of(doc)
    beside = warm.replan(parse_scenario(with_obstacles(doc, BESIDE)), 0.2)
    assert beside.outcome is Outcome.UNCHANGED and beside.certificate is None
    assert "clears the obstacles added or moved" in beside.reason
    across = parse_scenario(with_obstacles(doc, ACROSS))
    a, b = warm.replan(across, 0.2), replan(doc, across, 0.2)
    assert a.outcome is b.outcome is Outcome.CONTINUED
    assert a.motion.duration_s == b.motion.duration_s
    # The same checks as replan: another goal is bad input.
    other = with_obstacles(doc, BESIDE)
    other["goal"] = [0.45, 0.2]
    with pytest.raises(ScenarioError, match="goal"):
        warm.replan(parse_scenario(other), 0.2)
