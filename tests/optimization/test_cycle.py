"""Pick-and-place cycles planned leg by leg: the vertical ends, the payload, obstacles, the arch.

Every reference here is computed apart from the planner: the tool tip by the arm's forward
kinematics written out, joint 1's torque by the point-mass model written out, distances to an
axis-aligned block by hand, the S-curve's depart time by integrating its jerk phases.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from optimization.cycle.arch import ArchMotion, arch_motion
from optimization.cycle.legs import HIGHER_GAIN, plan_leg
from optimization.cycle.plan import plan_cycle
from optimization.result import result_document
from scara import Scara
from scara.bodies import MOVING_BODIES, body_distances, rectangle_prism
from tpp.errors import NoPathError
from tpp.generate.cycle import random_cycle_scenarios
from tpp.load import load_scenario, parse_scenario
from tpp.problem.cycle import Cycle, CycleScenario, Station
from tpp.problem.scenario import MapSpec, Rectangle

ROBOT = Scara()
G = 9.81  # [m/s^2]
SCENES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"
#: The dense grid on which the tests look at motions (half the certificate's step) [s].
DT_S = 5e-4
#: How far the tool may move in plan view during a depart or an approach (the format) [m].
VERTICAL_TOL_M = 1e-6


def tip(q):
    """The tool tip ``(N, 3)`` of configurations ``(N, 3)``: the two links and the quill."""
    t1, t12 = q[:, 0], q[:, 0] + q[:, 1]
    return np.column_stack(
        [
            ROBOT.l1_m * np.cos(t1) + ROBOT.l2_m * np.cos(t12),
            ROBOT.l1_m * np.sin(t1) + ROBOT.l2_m * np.sin(t12),
            ROBOT.bodies.tip_height_m - q[:, 2],
        ]
    )


def sampled(motion):
    """``t`` every :data:`DT_S` and the end, and the motion's ``(q, qd, qdd, qddd)`` there."""
    t = np.append(np.arange(0.0, motion.duration_s, DT_S), motion.duration_s)
    return t, motion.evaluate(t)


def result_doc(result):
    return result_document(result, robot=ROBOT, dt_s=1e-3, total_s=0.0)


def scene_doc(name):
    return json.loads((SCENES / f"{name}.json").read_text())


# The vertical ends of every leg, over generated cycles -------------------------------------------
GENERATED_SEED = 2023
GENERATED_COUNT = 6


@pytest.fixture(scope="module")
def generated():
    """``(scenario, result or None when a leg has no path)`` for each generated cycle."""
    out = []
    for scenario in random_cycle_scenarios(GENERATED_COUNT, GENERATED_SEED, robot=ROBOT):
        try:
            out.append((scenario, plan_cycle(scenario, robot=ROBOT)))
        except NoPathError:
            out.append((scenario, None))
    return out


def check_leg_ends(lm, where):
    """Rest at both stations; plan view fixed until the depart is done and over the approach."""
    leg = lm.leg
    _, (q, qd, qdd, _) = sampled(lm.optimized.motion)
    p = tip(q)
    a, b = np.asarray(leg.start.point), np.asarray(leg.end.point)
    np.testing.assert_allclose(p[0], a, atol=1e-9, err_msg=f"{where}: start")
    np.testing.assert_allclose(p[-1], b, atol=1e-9, err_msg=f"{where}: end")
    for x, what in ((qd, "velocity"), (qdd, "acceleration")):
        np.testing.assert_allclose(x[[0, -1]], 0.0, atol=1e-9, err_msg=f"{where}: {what}")
    # Until the tip is depart_m above the start (the first sample there included), and from the
    # last sample above the approach height on.
    rising = p[:, 2] < a[2] + leg.depart_m - 1e-12
    first_up = int(np.argmin(rising)) if not rising.all() else rising.size - 1
    depart = p[: first_up + 1] if leg.depart_m > 0 else p[:1]
    sinking = p[:, 2] < b[2] + leg.approach_m - 1e-12
    last_up = int(np.nonzero(~sinking)[0][-1]) if not sinking.all() else 0
    approach = p[last_up:] if leg.approach_m > 0 else p[-1:]
    assert depart.shape[0] >= 2 or leg.depart_m == 0, where
    assert approach.shape[0] >= 2 or leg.approach_m == 0, where
    for part, station, what in ((depart, a, "depart"), (approach, b, "approach")):
        drift = float(np.max(np.linalg.norm(part[:, :2] - station[:2], axis=1)))
        assert drift <= VERTICAL_TOL_M, f"{where}: the {what} moves {drift:.3g} m in plan view"
    # And the tip did get that high: the vertical parts end where the rules say.
    assert p[first_up, 2] >= a[2] + leg.depart_m - 1e-12, where
    assert p[last_up, 2] >= b[2] + leg.approach_m - 1e-12, where


@pytest.mark.slow
def test_every_leg_of_generated_cycles_departs_and_approaches_vertically_and_legs_join(generated):
    planned = [(s, r) for s, r in generated if r is not None]
    assert len(planned) >= 2 * GENERATED_COUNT // 3, (
        f"random_cycle_scenarios({GENERATED_COUNT}, {GENERATED_SEED}): "
        f"{GENERATED_COUNT - len(planned)} have a leg with no path"
    )
    checked_depart = checked_approach = 0
    for scenario, result in planned:
        cycle = scenario.cycle
        n = len(cycle.stations)
        assert len(result.legs) == (n if cycle.closed else n - 1), scenario.name
        for k, lm in enumerate(result.legs):
            where = f"{scenario.name} (seed {GENERATED_SEED}), leg {k} {lm.leg.label}"
            assert lm.optimized.certificate.ok, where
            check_leg_ends(lm, where)
            checked_depart += lm.leg.depart_m > 0
            checked_approach += lm.leg.approach_m > 0
        pairs = list(itertools.pairwise(result.legs))
        if cycle.closed:
            pairs.append((result.legs[-1], result.legs[0]))
        for this, then in pairs:
            where = f"{scenario.name}: {this.leg.label} then {then.leg.label}"
            assert this.leg.end.id == then.leg.start.id, where
            end = this.optimized.motion.evaluate([this.duration_s])[0][0]
            start = then.optimized.motion.evaluate([0.0])[0][0]
            np.testing.assert_allclose(end, start, atol=1e-9, err_msg=where)
            np.testing.assert_allclose(this.plan.q[-1], then.plan.q[0], atol=1e-12, err_msg=where)
            assert this.plan.elbows[1] == then.plan.elbows[0], where
            assert np.sign(end[1]) == np.sign(start[1]) == then.plan.elbows[0], where
    assert checked_depart > 0 and checked_approach > 0


# The payload in the torques ----------------------------------------------------------------------
PAYLOAD_KG = 2.0


def joint1_torque(q, qd, qdd, payload_kg):
    """Joint 1's torque of the two-link arm with point masses ``m1`` at the elbow and
    ``m2 + payload`` at the tip (Lagrange's equations, no gravity about vertical axes) [N m]."""
    l1, l2 = ROBOT.l1_m, ROBOT.l2_m
    m = ROBOT.m2_kg + payload_kg
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    h11 = ROBOT.m1_kg * l1**2 + m * (l1**2 + l2**2 + 2 * l1 * l2 * c2)
    h12 = m * (l2**2 + l1 * l2 * c2)
    coriolis = -m * l1 * l2 * s2 * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2)
    return h11 * qdd[:, 0] + h12 * qdd[:, 1] + coriolis


@pytest.fixture(scope="module")
def payload_cycle():
    """The standard cycle picking PAYLOAD_KG at "pick" and dropping it at "place"."""
    doc = scene_doc("cycle_standard")
    doc["cycle"]["stations"][0]["payload_after_kg"] = PAYLOAD_KG
    scenario = parse_scenario(doc, robot=ROBOT)
    result = plan_cycle(scenario, robot=ROBOT)
    return result, result_doc(result)


def test_joint_3_holds_the_payload_at_the_stations(payload_cycle):
    _, doc = payload_cycle
    loaded, empty = doc["legs"]
    assert (loaded["from"], loaded["to"], loaded["payload_kg"]) == ("pick", "place", PAYLOAD_KG)
    assert (empty["from"], empty["to"], empty["payload_kg"]) == ("place", "pick", 0.0)
    for leg, carried in ((loaded, PAYLOAD_KG), (empty, 0.0)):
        tau = np.asarray(leg["trajectory"]["tau"])
        weight = -(ROBOT.m3_kg + carried) * G
        # At rest at both ends of the leg: no torque on joints 1-2, joint 3 holds the weight.
        for row in (tau[0], tau[-1]):
            np.testing.assert_allclose(row, [0.0, 0.0, weight], rtol=1e-12, atol=1e-9)


def test_the_payload_loads_joint_1_and_slows_the_leg_bound_by_its_torque(payload_cycle):
    """Both legs run joint 1 at its torque limit (they are time-optimal), so the payload does not
    raise joint 1's peak: it shows as a larger torque for the same motion, hence a slower leg on
    the same geometry (the same stations in reverse)."""
    result, doc = payload_cycle
    loaded, empty = doc["legs"]
    np.testing.assert_allclose(
        np.asarray(empty["path"]["q"]), np.asarray(loaded["path"]["q"])[::-1], atol=1e-12
    )
    limit = ROBOT.torque[0]
    peaks = {}
    for leg in (loaded, empty):
        traj = leg["trajectory"]
        q, qd, qdd = (np.asarray(traj[k]) for k in ("q", "qd", "qdd"))
        tau1 = np.asarray(traj["tau"])[:, 0]
        # The written torque is the arm's with the leg's payload at the tip.
        np.testing.assert_allclose(tau1, joint1_torque(q, qd, qdd, leg["payload_kg"]), atol=1e-9)
        peaks[leg["from"]] = float(np.abs(tau1).max())
        assert peaks[leg["from"]] <= limit * (1 + 1e-9)
        assert peaks[leg["from"]] >= 0.99 * limit  # the binding limit
    traj = loaded["trajectory"]
    q, qd, qdd = (np.asarray(traj[k]) for k in ("q", "qd", "qdd"))
    without = float(np.abs(joint1_torque(q, qd, qdd, 0.0)).max())
    assert without < 0.9 * peaks["pick"]  # the payload's share of joint 1's torque
    assert loaded["trajectory"]["duration"] > empty["trajectory"]["duration"] * 1.005
    assert result.legs[0].duration_s == loaded["trajectory"]["duration"]


def test_payload_legs_carry_what_their_start_station_set():
    """The leg payloads of a three-station cycle (a value check of :meth:`Cycle.legs`)."""
    stations = (
        Station("a", (0.3, 0.2, 0.05), payload_after_kg=1.5),
        Station("b", (0.3, 0.4, 0.05)),
        Station("c", (0.1, 0.5, 0.05), payload_after_kg=0.0),
    )
    legs = Cycle(stations=stations, closed=True).legs()
    assert [(leg.start.id, leg.end.id, leg.payload_kg) for leg in legs] == [
        ("a", "b", 1.5),
        ("b", "c", 1.5),
        ("c", "a", 0.0),
    ]
    assert legs[0].label == "from a to b"


# A low obstacle between the stations -------------------------------------------------------------
def quill_to_box(p, center, size, height):
    """The quill's distance (a disk of the quill's radius from the tip up) to an axis-aligned
    box prism standing on the table, at tips ``p`` ``(N, 3)`` [m]."""
    dx = np.maximum(np.abs(p[:, 0] - center[0]) - size[0] / 2, 0.0)
    dy = np.maximum(np.abs(p[:, 1] - center[1]) - size[1] / 2, 0.0)
    flat = np.maximum(np.hypot(dx, dy) - ROBOT.bodies.quill.radius_m, 0.0)
    return np.hypot(flat, np.maximum(p[:, 2] - height, 0.0))


@pytest.fixture(scope="module")
def low_block():
    scenario = load_scenario(SCENES / "cycle_low_block.json", robot=ROBOT)
    result = plan_cycle(scenario, robot=ROBOT)
    return scenario, result, result_doc(result)


def test_the_cycle_lifts_over_a_low_block_and_keeps_its_margin(low_block):
    scenario, result, doc = low_block
    (block,) = scenario.obstacles
    height, margin = block.height_m, scenario.safety_margin_m
    assert (height, margin) == (0.06, 0.02)
    center, size = (0.30, 0.40), (0.20, 0.05)
    prism = rectangle_prism(center, size, 0.0, height_m=height)
    for lm, leg in zip(result.legs, doc["legs"], strict=True):
        assert leg["path"]["tip_z"] >= height + margin
        clearance = leg["optimization"]["certificate"]["clearance_m"]
        assert set(clearance) == set(MOVING_BODIES)
        assert all(c is not None and c >= 0.0 for c in clearance.values()), clearance
        _, (q, *_) = sampled(lm.optimized.motion)
        dist = body_distances(ROBOT, q, [prism])
        for name in MOVING_BODIES:
            assert float(dist[name].min()) >= margin - 1e-9, (lm.leg.label, name)
            # The certificate's bound is below the truth it bounds.
            assert clearance[name] <= float(dist[name].min()) - margin + 1e-9
        by_hand = quill_to_box(tip(q), center, size, height)
        np.testing.assert_allclose(dist["quill"][:, 0], by_hand, atol=1e-12)
        assert by_hand.min() >= margin - 1e-9
        # It passes over the block: some sample lies above its footprint.
        above = (np.abs(tip(q)[:, 1] - center[1]) <= size[1] / 2) & (
            np.abs(tip(q)[:, 0] - center[0]) <= size[0] / 2
        )
        assert above.any()


BLOCK_HEIGHTS_M = (0.04, 0.09, 0.14)


def close_stations(height):
    """Two stations 0.12 m apart in plan view, a wide block of ``height`` between them."""
    a, b = (0.30, 0.34, 0.03), (0.30, 0.46, 0.03)
    cycle = Cycle(
        stations=(Station("a", a), Station("b", b)), depart_m=0.01, approach_m=0.01, closed=False
    )
    block = Rectangle((0.30, 0.40), (0.30, 0.03), 0.0, height_m=height, id="block")
    scenario = CycleScenario(
        map=MapSpec(size=(0.7, 0.7), resolution_m=0.01),
        safety_margin_m=0.02,
        start=a,
        goal=b,
        obstacles=(block,),
        cycle=cycle,
        name=f"block {height} m",
    )
    return parse_scenario(scenario.to_json(), robot=ROBOT)  # the file format accepts it


@pytest.fixture(scope="module")
def block_legs():
    """The certified leg from a to b for each block height."""
    out = {}
    for height in BLOCK_HEIGHTS_M:
        scenario = close_stations(height)
        (leg,) = scenario.cycle.legs()
        lm = plan_leg(scenario, leg, start_elbow=None, goal_elbow=None, robot=ROBOT)
        assert lm is not None and lm.optimized.certificate.ok
        out[height] = lm
    return out


def test_the_tallest_block_makes_the_slowest_leg(block_legs):
    for height, lm in block_legs.items():
        assert lm.plan.tip_z_m >= height + 0.02  # over the block, not around it
    times = [block_legs[h].duration_s for h in BLOCK_HEIGHTS_M]
    assert times[-1] > max(times[:-1]) * 1.01, times


def test_leg_time_never_decreases_when_the_block_grows(block_legs):
    times = [block_legs[h].duration_s for h in BLOCK_HEIGHTS_M]
    # A taller block only removes motions (the lower block lies inside it): within the
    # planner's own tolerance for preferring a lower traverse, time cannot drop.
    for low, high in itertools.pairwise(times):
        assert low <= high * (1 + HIGHER_GAIN), times


# The arch against the sequential motion ----------------------------------------------------------
def time_to_rise(phases, distance):
    """When the S-curve ``phases`` ``(duration, jerk)`` from rest has covered ``distance`` [s]:
    its jerk integrated phase by phase, the crossing found by bisection in its phase."""
    t0, s, v, a = 0.0, 0.0, 0.0, 0.0
    for duration, jerk in phases:

        def at(h, s=s, v=v, a=a, jerk=jerk):
            return s + v * h + a * h * h / 2 + jerk * h**3 / 6

        if at(duration) >= distance:
            lo, hi = 0.0, duration
            for _ in range(100):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if at(mid) < distance else (lo, mid)
            return t0 + hi
        s, v, a = at(duration), v + a * duration + jerk * duration**2 / 2, a + jerk * duration
        t0 += duration
    return t0


def travel_m(phases):
    """The distance the S-curve ``phases`` cover from rest [m]."""
    s = v = a = 0.0
    for h, jerk in phases:
        s, v, a = (
            s + v * h + a * h * h / 2 + jerk * h**3 / 6,
            v + a * h + jerk * h * h / 2,
            a + jerk * h,
        )
    return s


@pytest.fixture(scope="module")
def standard():
    scenario = load_scenario(SCENES / "cycle_standard.json", robot=ROBOT)
    return scenario, plan_cycle(scenario, robot=ROBOT)


def test_the_arch_beats_the_sequential_motion_and_keeps_its_vertical_parts(standard):
    scenario, result = standard
    cycle = scenario.cycle
    for lm in result.legs:
        m = lm.optimized.motion
        assert isinstance(m, ArchMotion), lm.leg.label
        assert lm.blend == 1.0  # nothing to hit: the whole overlap certifies
        rise, descent, traverse = m.rise, m.descent, m.traverse
        lift = lm.plan.tip_z_m - lm.leg.start.point[2]
        # At least the lift (a higher traverse may be faster: a longer rise departs sooner).
        assert lift >= max(cycle.depart_m, cycle.lift_m) - 1e-12
        np.testing.assert_allclose(travel_m(rise.phases), lift, rtol=1e-9)
        sequential = rise.duration_s + traverse.duration_s + descent.duration_s
        t_depart = time_to_rise(rise.phases, cycle.depart_m)
        # The descent is the rise mirrored: its last approach_m take as long as a rise's first.
        total = travel_m(descent.phases)
        t_approach = descent.duration_s - time_to_rise(descent.phases, total - cycle.approach_m)
        assert t_depart > 0 and t_approach > 0
        floor = traverse.duration_s + t_depart + t_approach
        assert m.duration_s < sequential - 0.1, lm.leg.label
        assert m.duration_s >= floor - 1e-9, lm.leg.label
        # The full blend hides everything else (the rise ends while joints 1-2 move).
        assert m.duration_s == pytest.approx(floor, abs=1e-9)
        assert m.theta_start_s == pytest.approx(t_depart, abs=1e-9)
        kw = dict(depart_m=lm.leg.depart_m, approach_m=lm.leg.approach_m)
        none = arch_motion(traverse, rise, descent, blend=0.0, **kw)
        assert none.duration_s == pytest.approx(sequential, rel=1e-12)
        half = arch_motion(traverse, rise, descent, blend=0.5, **kw)
        assert m.duration_s < half.duration_s < none.duration_s
    assert result.cycle_time_s == pytest.approx(
        sum(lm.duration_s for lm in result.legs) + 0.1 + 0.1, rel=1e-12
    )


# A station the tool cannot leave -----------------------------------------------------------------
def walled_doc():
    """The standard cycle with "place" inside four walls 0.25 m tall: the quill (always up to
    0.32 m) cannot pass them, link 2 (from 0.32 m) passes over, so the arm rests there freely."""
    doc = scene_doc("cycle_standard")
    x, y = doc["cycle"]["stations"][1]["point"][:2]
    walls = []
    for cx, cy, w, h in (
        (x, y + 0.06, 0.14, 0.02),
        (x, y - 0.06, 0.14, 0.02),
        (x + 0.06, y, 0.02, 0.14),
        (x - 0.06, y, 0.02, 0.14),
    ):
        walls.append(
            {"type": "rectangle", "center": [cx, cy], "size": [w, h], "angle": 0.0, "height": 0.25}
        )
    doc["obstacles"] = walls
    return doc


#: The chain search's reasons when the wall stops every leg on every pair of branches.
_EVERY_PAIR = "; ".join(
    f"elbow {a:+d} to {b:+d}: no path" for a, b in ((1, 1), (1, -1), (-1, 1), (-1, -1))
)


def test_a_leg_with_no_path_is_named():
    scenario = parse_scenario(walled_doc(), robot=ROBOT)  # every station is free
    with pytest.raises(NoPathError) as info:
        plan_cycle(scenario, robot=ROBOT)
    assert str(info.value) == "from pick to place on any elbow branch (" + _EVERY_PAIR + ")"


def test_the_cli_exits_3_naming_the_leg_with_no_path(tmp_path, capsys):
    from optimization.app.cli import main

    scen = tmp_path / "walled.json"
    scen.write_text(json.dumps(walled_doc()))
    out = tmp_path / "r.json"
    assert main(["plan", str(scen), "--out", str(out)]) == 3
    captured = capsys.readouterr()
    assert captured.err == (
        "error: no path from pick to place on any elbow branch (" + _EVERY_PAIR + ")\n"
    )
    assert not out.exists()
