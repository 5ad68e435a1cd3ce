"""The whole pipeline on generated scenarios: what `scara-tpp plan` writes obeys every limit."""

import json

import numpy as np
import pytest
import shapely

from optimization.app.cli import main
from scara import Scara, fk
from scara.drake_model import DrakeInverseDynamics
from tests.scenarios import true_shapes
from tpp import dump_scenario, random_scenarios

ROBOT = Scara()
SCENARIO_COUNT = 12


@pytest.fixture(scope="session")
def scenarios():
    """The generator's scenarios for seed 99, made once per session (not at import)."""
    return random_scenarios(SCENARIO_COUNT, 99)


@pytest.fixture(scope="module")
def drake_torque():
    return DrakeInverseDynamics()


@pytest.mark.slow
@pytest.mark.parametrize("index", range(SCENARIO_COUNT))
def test_written_trajectory_obeys_every_limit(index, scenarios, tmp_path, drake_torque, capsys):
    scenario = scenarios[index]
    path = tmp_path / "s.json"
    dump_scenario(scenario, path)
    out = tmp_path / "r.json"
    status = main(["plan", str(path), "--method", "tpp", "--dt", "0.001", "--out", str(out)])
    assert status == 0, capsys.readouterr().err
    doc = json.loads(out.read_text())
    traj = {k: np.asarray(v) for k, v in doc["trajectory"].items() if k != "metrics"}
    limits = {k: np.asarray(v) for k, v in doc["limits"].items()}
    for key, name in (("qd", "velocity"), ("qdd", "acceleration"), ("qddd", "jerk")):
        assert np.all(np.abs(traj[key]) <= limits[name] * (1 + 1e-9)), key
    # Torque recomputed from the written states with the Drake plant, not taken on trust.
    tau = drake_torque(traj["q"], traj["qd"], traj["qdd"])
    np.testing.assert_allclose(tau, traj["tau"], atol=1e-9)
    assert np.all(np.abs(tau) <= limits["torque"] * (1 + 1e-9))
    assert np.all(traj["q"] >= ROBOT.q_lower()) and np.all(traj["q"] <= ROBOT.q_upper())
    # At rest at start and goal; the tool point is where forward kinematics puts it.
    np.testing.assert_allclose(traj["ee"], fk(ROBOT, traj["q"]), atol=1e-12)
    np.testing.assert_allclose(traj["ee"][0], scenario.start, atol=1e-6)
    np.testing.assert_allclose(traj["ee"][-1], scenario.goal, atol=1e-6)
    for key in ("qd", "qdd"):
        np.testing.assert_allclose(traj[key][[0, -1]], 0.0, atol=1e-9)
    # The sampled tool path keeps the margin from the true shapes (independent geometry).
    clearance = shapely.distance(true_shapes(scenario), shapely.LineString(traj["ee"]))
    assert clearance >= scenario.safety_margin_m - 1e-6
    # Samples at k * dt, the last in (0, dt] after the one before.
    steps = np.diff(traj["t"])
    np.testing.assert_allclose(steps[:-1], 1e-3, atol=1e-12)
    assert 0 < steps[-1] <= 1e-3 + 1e-12
    assert doc["optimization"]["certificate"]["ok"] is True
