"""The full benchmark's parts, each against an independent reference (no bench run)."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from optimization.app.bench.config import BenchConfig, TaskKind, plan_tasks
from optimization.app.bench.peers import OmplStatus, rest_to_rest_bound, solve_ompl
from optimization.app.bench.results import COLUMNS, derive, dumps_rows, read_rows, row
from optimization.result.plane import plan_parameters
from scara import Scara
from tests.optimization.cases import example_scenario
from tpp.core.plan import Method
from tpp.generate.plane import random_scenarios
from tpp.plane.free import FreeChecker
from tpp.plane.planner import PRM_SAMPLES, plan_path
from tpp.plane.visibility import shortest_path

ROBOT = Scara()


def _one_joint_min_time(d: float, v: float, a: float, j: float) -> float:
    """Time-optimal rest-to-rest duration of one joint over ``|d|`` under v, a, j limits.

    Written from the S-curve's phases, independently of ruckig: accelerating to a peak speed
    ``vp`` takes ``vp / a + a / j`` when the acceleration limit is reached (``vp >= a^2 / j``),
    else ``2 sqrt(vp / j)``, and covers ``vp * t_acc / 2``; cruise at ``v`` if ``d`` allows,
    otherwise the peak is found by bisection (the distance grows with the peak).
    """
    d = abs(d)

    def t_acc(vp: float) -> float:
        return vp / a + a / j if vp >= a * a / j else 2.0 * math.sqrt(vp / j)

    if d >= v * t_acc(v):
        return 2.0 * t_acc(v) + (d - v * t_acc(v)) / v
    lo, hi = 0.0, v
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mid * t_acc(mid) < d else (lo, mid)
    return 2.0 * t_acc(0.5 * (lo + hi))


@pytest.mark.parametrize("d1, d2", [(0.01, -0.002), (0.2, 0.05), (-0.6, 0.4), (2.5, -1.0)])
def test_the_lower_bound_is_the_slower_joints_time_optimal_duration(d1, d2):
    q0 = np.array([0.3, -1.2])
    expected = max(
        _one_joint_min_time(d, ROBOT.velocity[i], ROBOT.acceleration[i], ROBOT.jerk[i])
        for i, d in enumerate((d1, d2))
    )
    bound = rest_to_rest_bound(q0, q0 + np.array([d1, d2]), ROBOT)
    np.testing.assert_allclose(bound, expected, rtol=1e-6)


def test_ompl_plans_with_our_checker_and_its_paths_are_free():
    scenario = example_scenario()
    checker = FreeChecker.from_scenario(scenario, ROBOT)
    optimum, _ = shortest_path(scenario, ROBOT)
    assert not checker.segments_free([scenario.start], [scenario.goal])[0]  # must go around
    for planner in ("bitstar", "rrtstar", "prmstar", "rrtconnect"):
        res = solve_ompl(scenario, planner, budget_s=0.2, seed=3, checker=checker)
        assert res.status is OmplStatus.SOLVED, planner
        np.testing.assert_allclose(res.points[0], scenario.start, atol=1e-12)
        np.testing.assert_allclose(res.points[-1], scenario.goal, atol=1e-12)
        assert res.points.shape[0] >= 3 and checker.polyline_free(res.points)
        assert res.length_m >= optimum * (1 - 1e-3)


def test_ompl_refuses_a_seed_it_would_ignore():
    with pytest.raises(ValueError, match="seed"):
        solve_ompl(example_scenario(), "bitstar", budget_s=0.01, seed=0)
    with pytest.raises(ValueError, match="planner"):
        solve_ompl(example_scenario(), "rrt-sharp", budget_s=0.01, seed=1)


def test_prm_samples_and_radius_are_parameters_of_the_planner():
    scenario = random_scenarios(1, 11)[0]
    few = plan_path(scenario, Method.PRM, seed=3, prm_samples=30, prm_radius_m=0.05)
    default = plan_path(scenario, Method.PRM, seed=3)
    assert plan_parameters(default)["samples"] == PRM_SAMPLES
    assert plan_parameters(few)["samples"] == 30 and plan_parameters(few)["radius_m"] == 0.05
    assert few.prm_nodes.shape[0] < default.prm_nodes.shape[0]
    with pytest.raises(ValueError, match="prm_samples"):
        plan_path(scenario, Method.PRM, prm_samples=1)


def test_csv_reads_back_what_it_wrote(tmp_path):
    rows = [
        row("main:a", "a", "optimum", "visibility", status="ok", length_m=0.1 + 0.2, points=3),
        row("main:a", "a", "trajectory", "tpp", certified=True, duration_s=math.inf, seed=0),
        row("ompl:a", "a", "ompl", "bitstar", budget_s=0.005, seed=2, status="failed"),
    ]
    assert rows[1]["duration_s"] is None  # non-finite numbers are never written
    text = dumps_rows(rows)
    assert text.splitlines()[0] == ",".join(name for name, _ in COLUMNS)
    target = tmp_path / "results.csv"
    target.write_text(text)
    back = read_rows(target)
    assert [r["length_m"] for r in back] == [0.1 + 0.2, None, None]  # repr: exact round trip
    assert [r["certified"] for r in back] == [None, True, None]
    assert [r["seed"] for r in back] == [None, 0, 2] and back[0]["route"] == ""
    assert dumps_rows(back) == text
    with pytest.raises(KeyError, match="no column"):
        row("t", "s", "plan", "tpp", length=1.0)
    target.write_text("task,scenario\n")
    with pytest.raises(ValueError, match="header"):
        read_rows(target)


def test_derived_columns_come_from_the_scenarios_optimum():
    rows = [
        row("main:a", "a", "optimum", "visibility", length_m=0.5),
        row("main:a", "a", "plan", "tpp", length_m=0.51),
        row("ompl:a", "a", "ompl", "rrtstar", length_m=0.6),
        row("main:b", "b", "plan", "tpp", length_m=0.7),  # no optimum row for b
    ]
    out = derive(rows)
    np.testing.assert_allclose([r["length_ratio"] for r in out[:3]], [1.0, 1.02, 1.2], rtol=1e-12)
    assert out[3]["length_ratio"] is None and out[3]["optimum_m"] is None
    assert rows[1]["length_ratio"] is None  # the input is not modified


def test_tasks_have_unique_keys_and_the_peers_can_be_left_out():
    scenarios = random_scenarios(3, 5)
    config = BenchConfig(count=3, scale_count=2, scale_resolutions_m=(0.01, 0.005))
    tasks = plan_tasks(config, scenarios)
    keys = [t.key for t in tasks]
    assert len(set(keys)) == len(keys) == 3 * 5 + 2 * 2
    assert "scaling:table3-seed5-001@5mm" in keys
    lean = plan_tasks(BenchConfig(count=3, peers=False), scenarios)
    assert not any(t.kind.peer for t in lean)
    no_ompl = plan_tasks(config, scenarios, skip=frozenset({TaskKind.OMPL}))
    assert {t.kind for t in no_ompl} == set(TaskKind) - {TaskKind.OMPL}
    assert "count" not in config.fingerprint() and "peers" not in config.fingerprint()
    json.dumps(config.fingerprint())
    with pytest.raises(ValueError, match="repeats"):
        BenchConfig(repeats=0)


def test_a_missing_peer_is_named_with_what_to_install(monkeypatch):
    from optimization.app.bench.peers import PEERS_EXTRA, missing_peers

    assert missing_peers() == {}  # the test extra installs them
    monkeypatch.setitem(sys.modules, "ruckig", None)  # as if it were not installed
    monkeypatch.setitem(sys.modules, "ompl.geometric", None)
    missing = missing_peers()
    assert set(missing) == {"ompl", "ruckig"}
    assert all(PEERS_EXTRA in why for why in missing.values())
