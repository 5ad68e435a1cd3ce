"""Large and degenerate scenario files (issue 21): one polygon rule for the file check and the
version-2 prisms, an obstacle count limit, and the version-2 checks that touch only the obstacles
near the arm (10 000 obstacles took 17-47 s to load)."""

import json

import numpy as np
import pytest

import scara.bodies as bodies
from optimization.app.bench.load import many_obstacles
from scara import Scara
from scara.bodies import base_clearance, body_distances, rectangle_prism
from scara.prisms import polygon_fault
from tpp.errors import ScenarioError
from tpp.load import parse_scenario
from tpp.problem.sections import MAX_OBSTACLES

ROBOT = Scara()

#: A notch whose vertex 3 folds back within 1e-11 m of its edge: shapely calls it valid.
SPIKE = [[0.30, 0.10], [0.40, 0.10], [0.40, 0.20], [0.35, 0.20], [0.45, 0.20 + 1e-11], [0.30, 0.20]]


def _spike_scenario(version: int) -> dict:
    doc = many_obstacles(0, "v1" if version == 1 else "v2")
    doc["obstacles"] = [{"type": "polygon", "vertices": SPIKE}]
    if version == 2:
        doc["obstacles"][0]["height"] = 0.05
    return doc


@pytest.mark.parametrize("version", [1, 2])
def test_a_fold_back_vertex_is_refused_by_the_file_check_in_both_versions(version):
    """Version 2 passed the file check and crashed in the prism code (defect 2); version 1 took
    it. One rule now: the prisms' own, naming the vertex."""
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_spike_scenario(version))
    message = str(info.value)
    assert message.startswith("obstacles[0].vertices[3]: (0.35, 0.2) is the tip of a zero-width")
    assert "\n" not in message


def test_the_polygon_rule_is_the_prisms_rule():
    """Whatever the file check lets through, a prism takes: the same function decides."""
    assert polygon_fault(np.array(SPIKE))[0] == 3
    assert polygon_fault(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)) is None
    bowtie = np.array([[0, 0], [2, 2], [2, 0], [0, 1]], dtype=float)
    assert "simple polygon" in polygon_fault(bowtie)[1]


def test_more_obstacles_than_the_limit_are_refused_naming_the_list():
    doc = many_obstacles(MAX_OBSTACLES + 1, "v2")
    with pytest.raises(ScenarioError, match=r"^obstacles: 10,001 obstacles, over the limit"):
        parse_scenario(doc)


@pytest.mark.parametrize("kind", ["v2", "cycle"])
def test_version_2_checks_compute_exact_distances_only_near_the_arm(kind, monkeypatch):
    """The base and end checks bound every prism by a disk, vectorised, and compute the exact
    distance only where the disk comes within the margin: a file of 2 000 obstacles costs a
    handful of exact distances, not one per obstacle, body and end."""
    calls = []
    exact = bodies._segment_prism_xy
    monkeypatch.setattr(
        bodies, "_segment_prism_xy", lambda a, b, p: calls.append(p.name) or exact(a, b, p)
    )
    scenario = parse_scenario(many_obstacles(2_000, kind))
    assert len(scenario.obstacles) == 2_000
    assert len(calls) < 20, len(calls)


def test_bounded_distances_are_exact_below_the_threshold_and_lower_bounds_above():
    rng = np.random.default_rng(7)
    prisms = [
        rectangle_prism(
            rng.uniform(-0.6, 0.6, 2),
            rng.uniform(0.01, 0.1, 2),
            rng.uniform(0, 3),
            height_m=rng.uniform(0.01, 0.3),
        )
        for _ in range(60)
    ]
    q = np.column_stack(
        [rng.uniform(-2.5, 2.5, 40), rng.uniform(-2.5, 2.5, 40), rng.uniform(0.0, 0.2, 40)]
    )
    full = body_distances(ROBOT, q, prisms)
    fast = body_distances(ROBOT, q, prisms, exact_below_m=0.05)
    for name in full:
        near = fast[name] < 0.05
        assert np.array_equal(fast[name][near], full[name][near])
        assert np.all(fast[name] <= full[name] + 1e-15)
        assert np.array_equal(near, full[name] < 0.05)
    all_exact = base_clearance(ROBOT, prisms)
    bounded = base_clearance(ROBOT, prisms, exact_below_m=0.05)
    assert np.array_equal(bounded[bounded < 0.05], all_exact[bounded < 0.05])
    assert np.all(bounded <= all_exact + 1e-15)


def test_a_version_2_file_of_the_limit_loads(tmp_path):
    """10 000 obstacles load (their time is `scara-tpp bench load`'s, not a test's)."""
    path = tmp_path / "many.json"
    path.write_text(json.dumps(many_obstacles(MAX_OBSTACLES, "v2")), encoding="utf-8")
    from tpp import load_scenario

    assert len(load_scenario(path).obstacles) == MAX_OBSTACLES
