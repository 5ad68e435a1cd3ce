"""The HTML report of a plane solution: self-contained, complete, atomic, and its input checked."""

from __future__ import annotations

import base64
import contextlib
import dataclasses
import html
import os
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely

import optimization.app.report
from optimization.app.report import (
    ReportError,
    render_html,
    synthetic_scenario,
    synthetic_solution,
    workspace_region,
    write_report,
)
from optimization.app.report import plane_scene as plane_scene_module
from optimization.app.report import scene as scene_module
from optimization.app.report import shapes as shapes_module
from optimization.app.report import writer as writer_module
from optimization.app.report.plane_view import plane_view
from optimization.app.report.synthetic import synthetic_outcome
from optimization.core.limits import JointLimits
from optimization.core.outcome import Detour, Status
from optimization.plane.corridor import DiskCorridor
from optimization.result import result_document
from scara import Scara
from tests.optimization.report.pages import assert_nothing_remote, fmt, parse
from tpp import plan
from tpp.core.plan import Method
from tpp.problem import files as files_module

ROBOT = Scara()


@pytest.fixture(scope="module")
def solution():
    return synthetic_solution(duration_s=3.0)


@pytest.fixture(scope="module")
def page(solution):
    return render_html(solution)


def test_no_tag_references_a_remote_resource(page):
    assert_nothing_remote(page)
    # Ours and Meshcat's, inside the frame.
    assert sum(t == "script" for t, _ in parse(page).tags) >= 3


def test_meshcat_cdn_address_is_stripped(page):
    assert "cdn.jsdelivr" not in page
    assert "cdn." not in html.unescape(page).split("<body", 1)[0]


def test_three_js_is_inlined_not_loaded(page):
    tags = parse(page)
    srcs = [a.get("src") for t, a in tags.tags if t == "script" and a.get("src")]
    assert srcs == []
    assert "MeshCat" in html.unescape(page)


def test_both_figures_are_inline_pngs(page):
    imgs = [a for t, a in parse(page).tags if t == "img"]
    pngs = [a["src"] for a in imgs if (a.get("src") or "").startswith("data:image/png;base64,")]
    assert len(pngs) == 2
    for src in pngs:
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_metrics_certificate_solver_and_timing_are_tabled(page, solution):
    doc = result_document(solution, robot=ROBOT)
    opt = doc["optimization"]
    trajectory_metrics = [f"trajectory {k}" for k in doc["trajectory"]["metrics"]]
    run = ["status", "route", "solver status", "name", "attempts", "control_points", "order"]
    for key in (
        *doc["metrics"],
        *trajectory_metrics,
        "certified",
        *opt["certificate"]["margins"],
        *run,
        *doc["parameters"],
        *doc["timing"],
    ):
        assert f"<td>{key}</td>" in page
    for key, value in doc["metrics"].items():
        assert f"<td>{key}</td><td>{fmt(value)}</td>" in page
    for key, value in doc["timing"].items():
        assert f"<td>{key}</td><td>{fmt(value)}</td>" in page
    assert "<td>SNOPT</td>" in page
    assert "% of limit" in page
    assert page.count("<table>") >= 6


def test_path_only_report_has_the_map_and_no_joint_figure(tmp_path):
    out = write_report(synthetic_solution(with_trajectory=False), tmp_path / "r.html")
    page = out.read_text(encoding="utf-8")
    assert sum(t == "img" for t, _ in parse(page).tags) == 1
    assert "path-only" in page.lower()
    assert 'id="time"' not in page


def test_write_returns_the_absolute_path_and_leaves_no_temp_file(tmp_path, solution, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = write_report(solution, "report.html")
    assert out == tmp_path / "report.html"
    assert out.is_absolute()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_missing_directory_raises_and_writes_nothing(tmp_path, solution):
    with pytest.raises(FileNotFoundError):
        write_report(solution, tmp_path / "no" / "such" / "dir" / "r.html")
    assert list(tmp_path.iterdir()) == []


def test_parent_that_is_a_file_raises(tmp_path, solution):
    (tmp_path / "file").write_text("x")
    with pytest.raises(NotADirectoryError):
        write_report(solution, tmp_path / "file" / "r.html")


def test_failure_while_writing_keeps_the_old_file_and_no_partial(tmp_path, solution, monkeypatch):
    target = tmp_path / "r.html"
    target.write_text("old report")
    real_fdopen = os.fdopen

    class Full:
        """A file that takes some bytes and then fails, as a full disk does."""

        def __init__(self, fd, *args, **kwargs):
            self._f = real_fdopen(fd, *args, **kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._f.close()

        def write(self, text):
            self._f.write(text[:1000])
            self._f.flush()
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(files_module.os, "fdopen", Full)
    with pytest.raises(OSError, match="No space"):
        write_report(solution, target)
    assert target.read_text() == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]


def test_failure_of_the_final_rename_removes_the_temp_file(tmp_path, solution, monkeypatch):
    def refuse(src, dst):
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(files_module.os, "replace", refuse)
    with pytest.raises(PermissionError):
        write_report(solution, tmp_path / "r.html")
    assert list(tmp_path.iterdir()) == []


def _listening_ports() -> set[int]:
    """TCP ports this process listens on (its own sockets only, not the machine's)."""
    inodes = set()
    for fd in Path("/proc/self/fd").iterdir():
        with contextlib.suppress(OSError):
            target = os.readlink(fd)
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # LISTEN, ours
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports


def _threads() -> int:
    return len(os.listdir("/proc/self/task"))


def _settled(condition, *, timeout_s: float = 10.0) -> bool:
    """Whether ``condition()`` holds within ``timeout_s`` (a server thread exits just after
    the server object is destroyed)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_repeated_scenes_do_not_leak_meshcat_servers(solution):
    view = plane_view(solution, ROBOT)
    plane_scene_module.plane_scene_html(view)  # warm up: imports, Drake's own threads
    assert _listening_ports() == set()
    threads = _threads()
    pages = [plane_scene_module.plane_scene_html(view) for _ in range(3)]
    assert _listening_ports() == set()
    assert _settled(lambda: _threads() <= threads), f"{_threads()} threads, {threads} before"
    assert len({len(p) for p in pages}) == 1  # each page is the same scene, nothing piles up


def test_input_arrays_are_not_modified(solution):
    planned, outcome = solution.planned, solution.outcome
    points, roadmap = planned.points.copy(), planned.roadmap.copy()
    q = outcome.trajectory.q.copy()
    centers = outcome.corridor.centers.copy()
    render_html(solution)
    np.testing.assert_array_equal(planned.points, points)
    np.testing.assert_array_equal(planned.roadmap, roadmap)
    np.testing.assert_array_equal(outcome.trajectory.q, q)
    np.testing.assert_array_equal(outcome.corridor.centers, centers)


def _with_plan(solution, **changes):
    return dataclasses.replace(solution, planned=dataclasses.replace(solution.planned, **changes))


def test_primary_path_is_listed_first_and_a_plan_is_needed(solution):
    view = plane_view(_with_plan(solution, method=Method.PRM, seed=0), ROBOT)
    assert list(view.paths) == ["prm", "tpp", "tpp-star"]
    assert view.primary == "prm"
    np.testing.assert_array_equal(view.paths["prm"], solution.planned.points)
    with pytest.raises(ReportError, match="planned"):
        render_html(dataclasses.replace(solution, planned=None))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"points": np.zeros((3, 3))}, r"planned.points must have shape \(N, 2\)"),
        ({"points": np.array([[0.15, 0.15], [0.1, np.nan]])}, "non-finite"),
        ({"points": np.zeros((0, 2))}, "planned.points is empty"),
        ({"roadmap": np.zeros((60, 61), dtype=bool)}, "roadmap must be a bool array"),
        ({"roadmap": np.zeros((60, 60))}, "roadmap must be a bool array"),
    ],
)
def test_a_bad_plan_is_rejected_with_the_field_named(solution, change, message):
    with pytest.raises(ReportError, match=message):
        render_html(_with_plan(solution, **change))


def test_a_bad_outcome_is_rejected_with_the_field_named(solution):
    thin = DiskCorridor(np.array([[0.15, 0.15]]), np.zeros(1))
    with pytest.raises(ReportError, match="corridor radii must be > 0"):
        render_html(
            dataclasses.replace(
                solution, outcome=dataclasses.replace(solution.outcome, corridor=thin)
            )
        )
    failed = dataclasses.replace(solution.outcome, status=Status.FAILED, route=None, motion=None)
    with pytest.raises(ReportError, match="no certified motion"):
        render_html(dataclasses.replace(solution, outcome=failed))


def test_the_synthetic_outcome_is_sampled_every_millisecond():
    outcome = synthetic_outcome(synthetic_scenario(), duration_s=1.0)
    traj = outcome.trajectory
    assert traj.t.shape == (1001,) and traj.q.shape == traj.tau.shape == traj.ee.shape == (1001, 2)
    assert np.all(np.diff(traj.t) > 0)
    assert traj.duration_s == pytest.approx(1.0)
    np.testing.assert_allclose(traj.qd[[0, -1]], 0.0, atol=1e-12)
    assert outcome.certificate.ok


def test_the_limits_tabled_are_the_robot_limits(page, solution):
    limits = JointLimits.plane(ROBOT)
    np.testing.assert_array_equal(solution.outcome.limits.velocity, limits.velocity)
    for key, bound, unit in (
        ("velocity", limits.velocity, "rad/s"),
        ("acceleration", limits.acceleration, "rad/s²"),
        ("jerk", limits.jerk, "rad/s³"),
        ("torque", limits.effort, "N m"),
    ):
        for j in range(2):
            row = f"<tr><td>{key} joint {j + 1} [{unit}]</td><td>"
            at = page.index(row)
            cells = page[at : page.index("</tr>", at)].split("</td><td>")
            assert cells[2] == fmt(bound[j]), (key, j)


def test_roadmap_row_zero_is_the_bottom_of_the_map():
    scenario = synthetic_scenario()
    grid = np.zeros(scenario.map.shape, dtype=bool)
    grid[0, 2] = True  # bottom row, third column
    grid[59, 0] = True  # top row
    pts = shapes_module.roadmap_points(scenario, grid)
    np.testing.assert_allclose(
        sorted(map(tuple, pts)), [(0.005, 0.595), (0.025, 0.005)], atol=1e-12
    )


def test_workspace_is_the_annulus_clipped_to_the_map_for_the_default_arm():
    scenario = synthetic_scenario()
    region = workspace_region(ROBOT, scenario)
    annulus = (
        shapely.Point(0, 0)
        .buffer(ROBOT.r_max_m, 256)
        .difference(shapely.Point(0, 0).buffer(ROBOT.r_min_m, 256))
    )
    expected = annulus.intersection(shapely.box(0, 0, 0.6, 0.6))
    assert region.symmetric_difference(expected).area < 2e-4 * expected.area
    assert region.contains(shapely.Point(scenario.start))
    assert region.contains(shapely.Point(scenario.goal))


def test_workspace_leaves_out_the_wedge_behind_the_base():
    # A map around the base: theta1 in [-150, 150] deg leaves a wedge on the -x axis at full
    # reach (only the elbow bend reaches past it).
    scenario = dataclasses.replace(
        synthetic_scenario(),
        map=dataclasses.replace(synthetic_scenario().map, size=(1.4, 1.4), origin=(-0.7, -0.7)),
    )
    region = workspace_region(ROBOT, scenario)
    assert not region.contains(shapely.Point(-0.64, 0.0))
    assert region.contains(shapely.Point(0.64, 0.0))
    assert region.contains(shapely.Point(-0.3, 0.0))  # elbow bent past the joint-1 limit


def test_animation_frames_end_at_the_final_pose():
    motion = synthetic_outcome(synthetic_scenario(), duration_s=1.01).motion
    times, q = scene_module.motion_frames(motion, 30.0)
    np.testing.assert_allclose(np.diff(times), 1.0 / 30.0)
    assert times[-1] >= motion.duration_s
    np.testing.assert_allclose(q[-1], motion.evaluate([motion.duration_s])[0][0])
    np.testing.assert_allclose(q[0], motion.evaluate([0.0])[0][0])


def test_the_other_classes_and_a_detour_are_drawn_and_tabled(solution):
    scenario = solution.scenario
    planned = plan(scenario, "tpp", robot=ROBOT, alternatives=3)
    assert len(planned.alternatives) >= 2
    view = plane_view(dataclasses.replace(solution, planned=planned, outcome=None), ROBOT)
    others = [f"class {a.signature}" for a in planned.alternatives[1:]]
    assert [k for k in view.paths if k.startswith("class ")] == others
    page = render_html(dataclasses.replace(solution, planned=planned, outcome=None))
    assert "Homotopy classes and elbow branches" in page
    for a in planned.alternatives:
        assert f"<td>{a.signature}</td>" in page
    assert sum(t == "img" for t, _ in parse(page).tags) == 1

    detour = Detour(0.01, np.array([[0.15, 0.15], [0.20, 0.10], [0.42, 0.33]]))
    detoured = dataclasses.replace(
        solution, outcome=dataclasses.replace(solution.outcome, detour=detour)
    )
    view = plane_view(detoured, ROBOT)
    np.testing.assert_array_equal(view.paths["detour"], detour.points)
    assert "<td>detour extra margin m</td><td>0.01</td>" in render_html(detoured)


def test_the_package_exports_its_public_names():
    assert set(optimization.app.report.__all__) == {
        "ANIMATION_FPS",
        "ARM_OPACITY",
        "OBSTACLE_HEIGHT_M",
        "PATH_COLORS",
        "ReportContent",
        "ReportError",
        "render_html",
        "report_content",
        "synthetic_scenario",
        "synthetic_solution",
        "workspace_region",
        "write_report",
    }
    for name in optimization.app.report.__all__:
        assert getattr(optimization.app.report, name) is not None


def test_the_page_embeds_the_static_css_and_script_verbatim(page):
    static = resources.files("optimization.app.report") / "static"
    css = (static / "report.css").read_text(encoding="utf-8")
    script = (static / "controls.js").read_text(encoding="utf-8")
    assert css.startswith("body {") and "viewer.animator" in script
    assert page.count(f"<style>\n{css}</style>") == 1
    assert page.count(f"<script>\n{script}</script>") == 1


def test_write_report_goes_through_the_atomic_writer(tmp_path, solution, monkeypatch):
    calls = []

    def record(path, text):
        calls.append((path, text))
        return files_module.write_atomic(path, text)

    monkeypatch.setattr(
        writer_module, "render_html", lambda s, robot=None: "<!DOCTYPE html><p>page</p>"
    )
    monkeypatch.setattr(writer_module, "write_atomic", record)
    out = write_report(solution, tmp_path / "r.html")
    assert calls == [(tmp_path / "r.html", "<!DOCTYPE html><p>page</p>")]
    assert out == tmp_path / "r.html"
    assert out.read_text(encoding="utf-8") == "<!DOCTYPE html><p>page</p>"


def test_synthetic_solution_defaults_to_a_five_second_move():
    s = synthetic_solution()
    assert s.outcome is not None
    assert s.outcome.duration_s == pytest.approx(5.0)
    assert s.outcome.trajectory.t.size == 5001
    assert list(plane_view(s, ROBOT).paths) == ["tpp", "tpp-star", "prm"]
    path_only = synthetic_solution(with_trajectory=False)
    assert path_only.outcome is None
    assert path_only.planned is not None
