"""The version-2 URDF in Drake (and pinocchio), and the closed-form distances against Drake.

Drake's ``SceneGraph`` computes pairwise distances to cylinders with an iterative GJK (FCL/libccd)
that stops early on these shapes (vertical extrusions: parallel faces everywhere): on the seeded
scenes here 5-10 % of the non-negative pairs come out more than 1e-6 m too large, by up to
0.12 m; never too small; box-box pairs are exact. So the cross-check is in two independent
layers: wherever the pairwise value is more than 1e-6 m above the closed form,
:meth:`DrakeScene.refined_distances` refines it with SceneGraph's exact point queries
(alternating projections), and every non-negative closed-form distance must match SceneGraph's
refined value to 1e-6 m; and there, Drake's convex-programming route (``MathematicalProgram`` +
Clarabel on the same solids, written from the definition of the distance) agrees with the closed
form to 1e-6 m as well.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from scara import Scara, fk
from scara.bodies import MOVING_BODIES, Prism, PrismKind, body_distances, circle_prism
from scara.drake_scene import DrakeScene
from scara.dynamics import inverse_dynamics_v2
from scara.urdf import (
    default_urdf3d_path,
    default_urdf_path,
    urdf_text,
    urdf_text_3d,
    write_default_urdf,
    write_default_urdf3d,
)
from tests.scara.test_bodies import random_q, random_scene

ROBOT = Scara()
G = 9.81
#: The quill's collision rod in the URDF: from the tool tip up by (0.32 - 0.22) + 0.20 [m].
ROD_M = 0.30


def plant_and_context(robot: Scara) -> tuple[Any, Any]:
    """A finalized v2 plant of ``robot`` (from its generated URDF) and a default context."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModelsFromString(urdf_text_3d(robot), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    return plant, plant.CreateDefaultContext()


def drake_efforts(plant: Any, context: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> Any:
    """Joint efforts for ``(q, v, a)`` with gravity, by Drake's inverse dynamics."""
    from pydrake.multibody.tree import MultibodyForces

    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, forces)
    return plant.CalcInverseDynamics(context, a, forces)


# The URDF ------------------------------------------------------------------------------------
def test_urdf3d_file_is_the_generated_default_and_v1_is_untouched() -> None:
    assert default_urdf3d_path().read_text() == urdf_text_3d(ROBOT)
    assert default_urdf_path().read_text() == urdf_text(ROBOT)
    assert default_urdf3d_path().parent == default_urdf_path().parent


def test_writers_regenerate_both_files(tmp_path: Path) -> None:
    write_default_urdf(tmp_path / "a.urdf")
    write_default_urdf3d(tmp_path / "b.urdf")
    assert (tmp_path / "a.urdf").read_text() == default_urdf_path().read_text()
    assert (tmp_path / "b.urdf").read_text() == default_urdf3d_path().read_text()


def test_v2_plant_has_three_actuated_joints_with_v2_limits() -> None:
    plant, _ = plant_and_context(ROBOT)
    assert plant.num_positions() == 3
    assert plant.num_actuators() == 3
    np.testing.assert_allclose(plant.GetPositionLowerLimits(), [*ROBOT.q_min, 0.0])
    np.testing.assert_allclose(plant.GetPositionUpperLimits(), [*ROBOT.q_max, 0.20])
    np.testing.assert_allclose(plant.GetVelocityUpperLimits(), [*ROBOT.velocity, 0.30])
    np.testing.assert_allclose(plant.GetEffortUpperLimits(), [*ROBOT.torque, 60.0])


@pytest.mark.parametrize("payload", [0.0, 1.5])
def test_v2_plant_mass_is_m1_plus_m2_plus_payload(payload: float) -> None:
    plant, context = plant_and_context(dataclasses.replace(ROBOT, payload_kg=payload))
    model = plant.GetModelInstanceByName("scara3d")
    masses = {
        plant.get_body(i).name(): plant.get_body(i).get_mass(context)
        for i in plant.GetBodyIndices(model)
    }
    assert sum(masses.values()) == pytest.approx(7.872 + 4.277 + payload, abs=1e-12)
    assert masses["quill"] == 1.0


def test_tool_frame_is_at_the_tip_and_d3_moves_it_down() -> None:
    scene = DrakeScene([])
    rng = np.random.default_rng(21)
    for q in random_q(rng, 200):
        p = scene.tool_position(q)
        np.testing.assert_allclose(p[:2], fk(ROBOT, q[:2]), rtol=0, atol=1e-12)
        assert p[2] == pytest.approx(0.22 - q[2], abs=1e-12)
    assert scene.tool_position([0.0, 0.0, 0.2])[2] == pytest.approx(0.02, abs=1e-15)
    longer = dataclasses.replace(ROBOT, l1_m=0.4)  # built from the generated text, not the file
    q = np.array([0.5, -0.4, 0.05])
    p = DrakeScene([], longer).tool_position(q)
    np.testing.assert_allclose(p, [*fk(longer, q[:2]), 0.17], rtol=0, atol=1e-12)


# Dynamics -------------------------------------------------------------------------------------
@pytest.mark.parametrize("payload", [0.0, 1.0, 2.0])
def test_holding_the_quill_still_takes_minus_m3_plus_payload_g(payload: float) -> None:
    q = np.array([0.4, -1.2, 0.13])
    zero = np.zeros(3)
    expected = -(1.0 + payload) * G
    # The payload in the URDF (a point mass on the tool link) ...
    plant, context = plant_and_context(dataclasses.replace(ROBOT, payload_kg=payload))
    np.testing.assert_allclose(
        drake_efforts(plant, context, q, zero, zero), [0, 0, expected], atol=1e-12
    )
    # ... or set on the default plant's context.
    plant, context = plant_and_context(ROBOT)
    plant.GetBodyByName("tool").SetMass(context, payload)
    np.testing.assert_allclose(
        drake_efforts(plant, context, q, zero, zero), [0, 0, expected], atol=1e-12
    )
    ours = inverse_dynamics_v2(ROBOT, q, zero, zero, payload_kg=payload)
    np.testing.assert_allclose(ours, [0.0, 0.0, expected], atol=1e-12)


@pytest.mark.parametrize("payload", [0.0, 2.0])
def test_drake_inverse_dynamics_equals_ours_for_all_three_joints(payload: float) -> None:
    robot = dataclasses.replace(ROBOT, payload_kg=payload)
    plant, context = plant_and_context(robot)
    rng = np.random.default_rng(31)
    q = random_q(rng, 300)
    qd = rng.uniform(-3, 3, size=(300, 3))
    qdd = rng.uniform(-10, 10, size=(300, 3))
    ours = inverse_dynamics_v2(robot, q, qd, qdd)
    drake = np.array(
        [drake_efforts(plant, context, *state) for state in zip(q, qd, qdd, strict=True)]
    )
    np.testing.assert_allclose(drake, ours, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("payload", [0.0, 1.0, 2.0])
def test_pinocchio_agrees_on_the_v2_urdf(payload: float) -> None:
    import pinocchio as pin  # a test dependency (pyproject: pin): no skip

    robot = dataclasses.replace(ROBOT, payload_kg=payload)
    model = pin.buildModelFromXML(urdf_text_3d(robot))
    data = model.createData()
    assert model.nq == 3
    assert pin.computeTotalMass(model) == pytest.approx(7.872 + 4.277 + payload, abs=1e-12)
    q = np.array([0.2, 0.9, 0.05])
    hold = pin.rnea(model, data, q, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(hold, [0.0, 0.0, -(1.0 + payload) * G], atol=1e-12)
    rng = np.random.default_rng(41)
    for qk, vk, ak in zip(random_q(rng, 50), *rng.uniform(-3, 3, size=(2, 50, 3)), strict=True):
        np.testing.assert_allclose(
            pin.rnea(model, data, qk, vk, ak),
            inverse_dynamics_v2(robot, qk, vk, ak),
            rtol=1e-9,
            atol=1e-12,
        )


# Distances -----------------------------------------------------------------------------------
def socp_distance(
    a: np.ndarray, b: np.ndarray, r: float, z: tuple[float, float], prism: Prism, piece: Any
) -> float:
    """Distance between a body and one convex piece of a prism as a second-order cone program.

    Body: ``{a + s (b - a) + w : s in [0, 1], |w| <= r} x [z0, z1]``; piece: a disk or a convex
    polygon ``x [0, height]``. Minimises ``|x - y|`` over both sets with Clarabel.
    """
    from pydrake.solvers import ClarabelSolver, MathematicalProgram

    prog: Any = MathematicalProgram()  # pydrake's stubs spell array types oddly
    s = prog.NewContinuousVariables(1, "s")[0]
    w = prog.NewContinuousVariables(2, "w")
    zx, zy, t = prog.NewContinuousVariables(3, "z")
    y = prog.NewContinuousVariables(2, "y")
    prog.AddBoundingBoxConstraint(0.0, 1.0, s)
    prog.AddBoundingBoxConstraint(z[0], z[1], zx)
    prog.AddBoundingBoxConstraint(0.0, prism.height_m, zy)
    prog.AddLorentzConeConstraint(np.array([r + 0 * s, w[0], w[1]]))
    if prism.kind is PrismKind.CIRCLE:
        c = np.asarray(prism.center_m)
        prog.AddLorentzConeConstraint(np.array([prism.radius_m + 0 * s, y[0] - c[0], y[1] - c[1]]))
    else:
        edge = np.roll(piece, -1, axis=0) - piece
        normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1)
        prog.AddLinearConstraint(
            normal, np.full(len(piece), -np.inf), np.sum(normal * piece, axis=1), y
        )
    x = [float(a[j]) + float(b[j] - a[j]) * s + w[j] for j in range(2)]
    prog.AddLorentzConeConstraint(np.array([t, x[0] - y[0], x[1] - y[1], zx - zy]))
    prog.AddLinearCost(t)
    result = ClarabelSolver().Solve(prog)
    assert result.is_success()
    return float(result.GetSolution(t))


def body_geometry(
    q: np.ndarray, name: str
) -> tuple[np.ndarray, np.ndarray, float, tuple[float, float]]:
    """Segment ends, radius and the physical z range of a moving body at ``q``."""
    joint2 = ROBOT.l1_m * np.array([math.cos(q[0]), math.sin(q[0])])
    tip = fk(ROBOT, q[:2])
    body = getattr(ROBOT.bodies, name)
    if name == "link1":
        return np.zeros(2), joint2, body.radius_m, body.z_range_m
    if name == "link2":
        return joint2, tip, body.radius_m, body.z_range_m
    return tip, tip, body.radius_m, (0.22 - q[2], body.z_range_m[1])


def compare_with_drake(
    scene_prisms: list[Prism], q: np.ndarray, programs: int | None = None
) -> dict[str, float]:
    """Run every check against Drake on one scene; return figures for the report.

    ``programs``: at most this many convex programs, on a seeded sample of the pairs where the
    pairwise query disagrees (default: all of them).
    """
    ours = body_distances(ROBOT, q, scene_prisms)
    result = DrakeScene(scene_prisms).refined_distances(q, reference=ours, atol=1e-6)
    keys = "max_gap_pairwise max_gap max_gap_refined refined max_iterations"
    figures = dict.fromkeys(f"{keys} max_gap_program programs disagreeing".split(), 0.0)
    disagreeing = []
    for name in MOVING_BODIES:
        d, g, r = ours[name], result.pairwise[name], result.refined[name]
        apart = d >= 0
        # The scene graph never finds the solids closer than the closed form says ...
        assert np.all(g[apart] >= d[apart] - 1e-9), name
        figures["max_gap_pairwise"] = max(
            figures["max_gap_pairwise"], float(np.max(g[apart] - d[apart], initial=0))
        )
        # ... and refined by point queries it is the closed form to 1e-6 m: every refinement
        # converged, never raised a distance, never went below the closed form (upper bounds).
        iterations = result.iterations[name]
        assert np.all(result.converged[name]), f"{name}: {np.argwhere(~result.converged[name])}"
        assert np.all(r <= g), name
        assert np.all(r[apart] >= d[apart] - 1e-9), name
        gap = np.where(apart, np.abs(r - d), 0.0)
        k, i = np.unravel_index(np.argmax(gap), gap.shape)
        assert gap[k, i] <= 1e-6, f"{name}, q = {q[k].tolist()}, prism {i}: {r[k, i]} vs {d[k, i]}"
        figures["max_gap"] = max(figures["max_gap"], float(gap[k, i]))
        figures["max_gap_refined"] = max(
            figures["max_gap_refined"], float(np.max(gap[iterations > 0], initial=0))
        )
        figures["refined"] += float(np.count_nonzero(iterations))
        figures["max_iterations"] = max(figures["max_iterations"], float(np.max(iterations)))
        disagreeing += [(name, k, i) for k, i in np.argwhere(apart & (np.abs(g - d) > 1e-6))]
        # Penetration: the signs agree.
        assert np.all(g[~apart] <= 1e-9), name
        assert np.all(d[g < -1e-9] < 0), name
        if name == "quill":
            # One cylinder: Drake's depth is ours, or the way down through the table if shorter.
            zb = 0.22 - q[:, 2:3]
            expected = np.maximum(d, -(zb + ROD_M))
            np.testing.assert_allclose(g[~apart], expected[~apart], rtol=0, atol=2e-6)
        else:
            # A box and two cylinders: Drake reports the deepest penetration of one of them,
            # never deeper than the stadium's.
            assert np.all(g[~apart] >= d[~apart] - 1e-9), name
    # Independently, where the pairwise query disagrees, Drake's convex program settles it.
    figures["disagreeing"] = len(disagreeing)
    if programs is not None and programs < len(disagreeing):
        pick = np.random.default_rng(0).choice(len(disagreeing), programs, replace=False)
        disagreeing = [disagreeing[j] for j in np.sort(pick)]
    for name, k, i in disagreeing:
        a, b, rad, z = body_geometry(q[k], name)
        p = scene_prisms[i]
        exact = min(socp_distance(a, b, rad, z, p, piece) for piece in p.convex_pieces or (None,))
        gap = abs(exact - ours[name][k, i])
        assert gap <= 1e-6, f"{name}, q = {q[k].tolist()}, prism {i}: {exact} vs {ours[name][k, i]}"
        figures["max_gap_program"] = max(figures["max_gap_program"], gap)
        figures["programs"] += 1
    return figures


def test_closed_form_agrees_with_drake_on_a_random_scene() -> None:
    rng = np.random.default_rng(2024)
    figures = compare_with_drake(random_scene(rng), random_q(rng, 400))
    assert figures["refined"] == figures["disagreeing"] == figures["programs"] > 100
    assert figures["max_gap_pairwise"] > 1e-4  # the pairwise query's error is there to fix
    assert figures["max_gap"] <= 1e-6 and figures["max_gap_refined"] <= 1e-9
    assert figures["max_gap_program"] <= 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_closed_form_agrees_with_drake_on_10000_configurations(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    figures = compare_with_drake(scene, random_q(rng, 10_000))
    print(f"seed {seed}, 10000 configurations:", {k: f"{v:.3g}" for k, v in figures.items()})
    assert figures["refined"] == figures["disagreeing"] > 1000
    assert figures["max_gap"] <= 1e-6
    assert figures["max_gap_program"] <= 1e-6


def test_refinement_corrects_a_pair_the_pairwise_query_gets_wrong() -> None:
    # Seed 13, configuration 864: the pairwise query puts link 2 2.4 mm too far from prism 3.
    rng = np.random.default_rng(13)
    prisms = random_scene(rng)
    q = random_q(rng, 1000)[864]
    scene = DrakeScene(prisms)
    result = scene.refined_distances(q)  # every positive pair of this configuration
    ours = body_distances(ROBOT, q[None], prisms)
    assert result.pairwise["link2"][0, 3] - ours["link2"][0, 3] > 2e-3
    assert result.refined["link2"][0, 3] == pytest.approx(ours["link2"][0, 3], abs=1e-9)
    assert result.iterations["link2"][0, 3] >= 2
    for name in MOVING_BODIES:
        d, g, r = ours[name], result.pairwise[name], result.refined[name]
        assert np.all(result.converged[name])
        assert np.all(r <= g)  # never raised ...
        assert np.all(r[d >= 0] >= d[d >= 0] - 1e-9)  # ... and an upper bound
        np.testing.assert_allclose(r[d >= 0], d[d >= 0], rtol=0, atol=1e-6)
        np.testing.assert_array_equal(r[g <= 0], g[g <= 0])  # penetration: left as reported
    # Cut short, the refinement says so (and is still an upper bound).
    short = scene.refined_distances(q, pairs={"link2": np.eye(1, 8, 3)}, max_iter=1)
    assert not short.converged["link2"][0, 3]
    assert short.converged["link2"].sum() == 7 and short.iterations["link2"].sum() == 1
    assert (
        ours["link2"][0, 3] - 1e-9 <= short.refined["link2"][0, 3] < result.pairwise["link2"][0, 3]
    )


def test_refining_every_pair_keeps_the_exact_ones_and_fixes_the_rest() -> None:
    rng = np.random.default_rng(7)
    prisms = random_scene(rng)
    q = random_q(rng, 40)
    result = DrakeScene(prisms).refined_distances(q)
    ours = body_distances(ROBOT, q, prisms)
    for name in MOVING_BODIES:
        d, g, r = ours[name], result.pairwise[name], result.refined[name]
        apart = g > 0
        assert np.all(result.converged[name]) and np.all(result.iterations[name][apart] >= 1)
        assert np.all(r <= g) and np.all(r[apart] >= d[apart] - 1e-9)
        np.testing.assert_allclose(r[apart], d[apart], rtol=0, atol=1e-6)
        exact = np.abs(g - d) <= 1e-12  # a pairwise witness pair that is exact stays put
        np.testing.assert_allclose(r[exact & apart], g[exact & apart], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(
        DrakeScene(prisms).distances(q)["quill"], result.pairwise["quill"]
    )


def test_scene_excludes_robot_pairs_and_the_base_column() -> None:
    # An obstacle 1 cm from the base column is reported only against the moving bodies.
    scene = DrakeScene([circle_prism((0.15, 0.0), 0.04, height_m=0.3)])
    scene.plant.SetPositions(scene._plant_context, [0.3, 0.3, 0.1])
    query = scene.scene_graph.get_query_output_port().Eval(scene._sg_context)
    pairs = query.ComputeSignedDistancePairwiseClosestPoints(np.inf)
    inspector = query.inspector()
    frames = {
        scene.plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
        for p in pairs
        for g in (p.id_A, p.id_B)
    }
    assert frames == {"world", *MOVING_BODIES}
    # 7 robot geometries (3 + 3 + 1) against one obstacle geometry, each pair once.
    assert len(pairs) == 7


@pytest.mark.parametrize("name", ["scara.urdf", "scara3d.urdf"])
def test_urdfdom_check_urdf_accepts_the_urdfs(name: str) -> None:
    """urdfdom's own parser (``make test`` installs it: Debian's liburdfdom-tools)."""
    import shutil
    import subprocess
    from pathlib import Path

    tool = shutil.which("check_urdf")
    assert tool is not None, "check_urdf is missing: sudo apt-get install liburdfdom-tools"
    path = Path(__file__).parents[2] / "urdf" / name
    done = subprocess.run([tool, str(path)], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Successfully Parsed XML" in done.stdout
    assert "child(1):  quill" in done.stdout
