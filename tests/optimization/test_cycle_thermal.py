"""The thermal check on a real cycle: reported when broken, enforced just enough."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from optimization.cycle.plan import plan_cycle, thermal_legs
from optimization.cycle.thermal import rms_efforts
from scara import Scara
from tpp import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCENE = EXAMPLES / "scenarios" / "cycle_standard.json"
EXE = Path(sys.executable).with_name("scara-tpp")


@pytest.fixture(scope="module")
def reported():
    return plan_cycle(load_scenario(SCENE))


@pytest.fixture(scope="module")
def enforced():
    return plan_cycle(load_scenario(SCENE), thermal="enforce")


def test_the_standard_cycle_breaks_joint_1s_rating_and_says_so(reported):
    robot = Scara()
    assert not reported.thermal.ok
    # Independently: the RMS of the written motions' efforts, dwells holding the load.
    rms = rms_efforts(thermal_legs(reported.legs, robot, dt_s=5e-4))
    np.testing.assert_allclose(reported.thermal.rms, rms, rtol=2e-3)
    assert rms[0] > robot.rated_continuous()[0]


def test_enforce_makes_it_hold_and_is_no_slower_than_needed(reported, enforced):
    robot = Scara()
    assert enforced.thermal.ok and enforced.fix is not None
    rms = rms_efforts(
        thermal_legs(enforced.legs, robot, dt_s=5e-4), extra_dwell_s=enforced.extra_dwell_s
    )
    ratio = rms / robot.rated_continuous()
    assert np.all(ratio <= 1.0 + 1e-3)
    # No slower than needed: the binding joint sits at its rating within 2 %.
    assert ratio.max() >= 0.98
    assert enforced.cycle_time_s > reported.cycle_time_s
    for lm in enforced.legs:  # slowed legs are certified again
        assert lm.optimized.certificate.ok


def test_thermal_enforce_through_the_command(tmp_path):
    out = tmp_path / "r.json"
    proc = subprocess.run(
        [str(EXE), "plan", str(SCENE), "--thermal", "enforce", "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert doc["thermal"]["ok"] is True and doc["thermal"]["enforced"]["kind"] in ("scale", "dwell")
    assert len(doc["legs"]) == 2 and doc["cycle_time_s"] > 0


def test_thermal_is_refused_without_a_cycle(tmp_path):
    proc = subprocess.run(
        [
            str(EXE),
            "plan",
            str(EXAMPLES / "scenarios" / "arm_low_block.json"),
            "--thermal",
            "enforce",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: --thermal:") and "Traceback" not in proc.stderr
