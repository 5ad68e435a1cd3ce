"""The HTML report: self-contained, complete, atomic, and its inputs validated."""

from __future__ import annotations

import base64
import contextlib
import dataclasses
import html
import os
import time
from html.parser import HTMLParser
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely

import optimization.app.report
from optimization.app.report import (
    ReportData,
    ReportError,
    ReportTrajectory,
    meshcat_scene_html,
    render_html,
    synthetic_report_data,
    workspace_region,
    write_report,
)
from optimization.app.report import page as page_module
from optimization.app.report import scene as scene_module
from optimization.app.report import shapes as shapes_module
from optimization.app.report.synthetic import synthetic_scenario, synthetic_trajectory
from scara import Scara
from tpp.problem import files as files_module

ROBOT = Scara()

URL_ATTRIBUTES = {"src", "href", "srcset", "action", "poster", "data", "formaction", "background"}
REMOTE = ("http:", "https:", "ws:", "wss:", "ftp:", "//")


class _Tags(HTMLParser):
    """Collects every tag with its attributes; iframe ``srcdoc`` documents are parsed too."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.styles: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        self.tags.append((tag, attributes))
        self._in_style = tag == "style"
        if tag == "iframe" and attributes.get("srcdoc"):
            inner = _Tags()
            inner.feed(attributes["srcdoc"])
            self.tags.extend(inner.tags)
            self.styles.extend(inner.styles)

    def handle_endtag(self, tag):
        self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            self.styles.append(data)


def _parse(page: str) -> _Tags:
    parser = _Tags()
    parser.feed(page)
    return parser


@pytest.fixture(scope="module")
def data():
    return synthetic_report_data(duration_s=3.0)


@pytest.fixture(scope="module")
def page(data):
    return render_html(data)


def test_no_tag_references_a_remote_resource(page):
    tags = _parse(page)
    assert any(t == "iframe" for t, _ in tags.tags)
    assert sum(t == "script" for t, _ in tags.tags) >= 3  # ours and Meshcat's, inside the frame
    for tag, attrs in tags.tags:
        for name, value in attrs.items():
            if name in URL_ATTRIBUTES and value:
                assert not value.strip().lower().startswith(REMOTE), f"<{tag} {name}={value!r}>"
        if tag == "link":
            pytest.fail(f"external <link> {attrs}")
    for css in tags.styles:
        assert "@import" not in css
        assert "url(" not in css or "url(data:" in css


def test_meshcat_cdn_address_is_stripped(page):
    assert "cdn.jsdelivr" not in page
    assert "cdn." not in html.unescape(page).split("<body", 1)[0]


def test_three_js_is_inlined_not_loaded(page):
    tags = _parse(page)
    srcs = [a.get("src") for t, a in tags.tags if t == "script" and a.get("src")]
    assert srcs == []
    assert "MeshCat" in html.unescape(page)


def test_both_figures_are_inline_pngs(page):
    imgs = [a for t, a in _parse(page).tags if t == "img"]
    pngs = [a["src"] for a in imgs if (a.get("src") or "").startswith("data:image/png;base64,")]
    assert len(pngs) == 2
    for src in pngs:
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_metrics_certificate_solver_and_timing_are_tabled(page, data):
    for key in (*data.metrics, *data.certificate, *data.solver, *data.timing):
        assert f"<td>{key}</td>" in page
    assert "<td>SNOPT</td>" in page
    assert "% of limit" in page
    assert page.count("<table>") >= 6


def test_path_only_report_has_the_map_and_no_joint_figure(tmp_path):
    d = synthetic_report_data(with_trajectory=False)
    out = write_report(d, tmp_path / "r.html")
    page = out.read_text(encoding="utf-8")
    assert sum(t == "img" for t, _ in _parse(page).tags) == 1
    assert "path-only" in page.lower()
    assert 'id="time"' not in page


def test_write_returns_the_absolute_path_and_leaves_no_temp_file(tmp_path, data, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = write_report(data, "report.html")
    assert out == tmp_path / "report.html"
    assert out.is_absolute()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_missing_directory_raises_and_writes_nothing(tmp_path, data):
    with pytest.raises(FileNotFoundError):
        write_report(data, tmp_path / "no" / "such" / "dir" / "r.html")
    assert list(tmp_path.iterdir()) == []


def test_parent_that_is_a_file_raises(tmp_path, data):
    (tmp_path / "file").write_text("x")
    with pytest.raises(NotADirectoryError):
        write_report(data, tmp_path / "file" / "r.html")


def test_failure_while_writing_keeps_the_old_file_and_no_partial(tmp_path, data, monkeypatch):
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
        write_report(data, target)
    assert target.read_text() == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]


def test_failure_of_the_final_rename_removes_the_temp_file(tmp_path, data, monkeypatch):
    def refuse(src, dst):
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(files_module.os, "replace", refuse)
    with pytest.raises(PermissionError):
        write_report(data, tmp_path / "r.html")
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


def test_repeated_scenes_do_not_leak_meshcat_servers(data):
    meshcat_scene_html(data)  # warm up: imports, Drake's own threads
    assert _listening_ports() == set()
    threads = _threads()
    pages = [meshcat_scene_html(data) for _ in range(3)]
    assert _listening_ports() == set()
    assert _settled(lambda: _threads() <= threads), f"{_threads()} threads, {threads} before"
    assert len({len(p) for p in pages}) == 1  # each page is the same scene, nothing piles up


def test_input_arrays_are_not_modified(data):
    before = {k: v.copy() for k, v in data.paths.items()}
    q = data.trajectory.q.copy()
    render_html(data)
    for k, v in data.paths.items():
        np.testing.assert_array_equal(v, before[k])
    np.testing.assert_array_equal(data.trajectory.q, q)


def test_primary_path_is_listed_first_and_must_exist(data):
    d = dataclasses.replace(data, primary="prm")
    assert next(iter(d.paths)) == "prm"
    with pytest.raises(ReportError, match="primary 'rrt'"):
        dataclasses.replace(data, primary="rrt")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"paths": {"tpp": np.zeros((3, 3))}}, r"paths\['tpp'\] must have shape \(N, 2\)"),
        ({"paths": {"tpp": [[0.1, np.nan]]}}, "non-finite"),
        ({"roadmap": np.zeros((60, 61), dtype=bool)}, "roadmap must be a bool array"),
        ({"roadmap": np.zeros((60, 60))}, "roadmap must be a bool array"),
        ({"corridor": (np.zeros((3, 2)), np.ones(2))}, r"corridor radii must have shape \(3\)"),
        ({"corridor": (np.zeros((1, 2)), np.zeros(1))}, "corridor radii must be > 0"),
        ({"limits": {"velocity": (1, 1), "acceleration": (1, 1), "jerk": (1, 1)}}, "'torque'"),
    ],
)
def test_bad_input_is_rejected_with_the_field_named(data, change, message):
    fields = {"paths": data.paths, "primary": "tpp", **change}
    with pytest.raises(ReportError, match=message):
        dataclasses.replace(data, **fields)


def test_trajectory_shapes_and_times_are_checked():
    traj = synthetic_trajectory(synthetic_scenario(), duration_s=1.0)
    with pytest.raises(ReportError, match=r"trajectory.tau must have shape \(1001, 2\)"):
        dataclasses.replace(traj, tau=traj.tau[:-1])
    with pytest.raises(ReportError, match="increasing"):
        dataclasses.replace(traj, t=traj.t[::-1].copy())
    assert isinstance(traj, ReportTrajectory)
    assert traj.duration_s == pytest.approx(1.0)


def test_default_limits_are_the_robot_limits(data):
    d = dataclasses.replace(data, limits=None)
    assert d.limits == {k: tuple(v) for k, v in ROBOT.limits_dict().items()}


def test_roadmap_row_zero_is_the_bottom_of_the_map():
    scenario = synthetic_scenario()
    grid = np.zeros(scenario.map.shape, dtype=bool)
    grid[0, 2] = True  # bottom row, third column
    grid[59, 0] = True  # top row
    d = ReportData(
        scenario=scenario, robot=ROBOT, paths={"tpp": [[0.15, 0.15]]}, primary="tpp", roadmap=grid
    )
    pts = shapes_module.roadmap_points(d)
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
    traj = synthetic_trajectory(synthetic_scenario(), duration_s=1.01)
    times, q = scene_module._sample_frames(traj, 30.0)
    np.testing.assert_allclose(np.diff(times), 1.0 / 30.0)
    assert times[-1] >= traj.duration_s
    np.testing.assert_allclose(q[-1], traj.q[-1])
    np.testing.assert_allclose(q[0], traj.q[0])


def _result_json(data: ReportData) -> dict:
    """``data`` written as a result file (interface.md, version 1) would hold it."""
    traj = data.trajectory
    return {
        "version": 1,
        "status": "ok",
        "method": "tpp",
        "parameters": {"alpha": 1.0},
        "path": {"points": data.paths["tpp"].tolist(), "length": 0.35},
        "trajectory": {
            "dt": 0.001,
            "duration": traj.duration_s,
            **{n: getattr(traj, n).tolist() for n in ("t", "q", "qd", "qdd", "qddd", "tau", "ee")},
        },
        "limits": {k: list(v) for k, v in data.limits.items()},
        "metrics": dict(data.metrics),
        "timing": dict(data.timing),
    }


def test_from_result_json_reads_the_interface_result_file(data):
    doc = _result_json(data)
    d = ReportData.from_result_json(
        data.scenario, doc, other_paths={"prm": data.paths["prm"]}, roadmap=data.roadmap
    )
    assert list(d.paths) == ["tpp", "prm"]
    assert d.primary == "tpp"
    np.testing.assert_array_equal(d.trajectory.q, data.trajectory.q)
    assert d.limits == data.limits
    assert d.solver == {"status": "ok", "alpha": 1.0}
    assert dict(d.metrics) == dict(data.metrics)
    path_only = {k: v for k, v in doc.items() if k not in ("trajectory", "limits")}
    assert ReportData.from_result_json(data.scenario, path_only).trajectory is None


def test_from_result_json_names_what_is_missing(data):
    doc = _result_json(data)
    with pytest.raises(ReportError, match="'path'"):
        ReportData.from_result_json(data.scenario, {k: v for k, v in doc.items() if k != "path"})
    del doc["trajectory"]["qddd"]
    with pytest.raises(ReportError, match="qddd"):
        ReportData.from_result_json(data.scenario, doc)


def test_an_empty_path_is_rejected(data):
    with pytest.raises(ReportError, match=r"paths\['tpp'\] is empty"):
        dataclasses.replace(data, paths={"tpp": np.zeros((0, 2))})


def test_the_package_exports_its_public_names():
    assert set(optimization.app.report.__all__) == {
        "ANIMATION_FPS",
        "ARM_OPACITY",
        "OBSTACLE_HEIGHT_M",
        "PATH_COLORS",
        "ReportData",
        "ReportError",
        "ReportTrajectory",
        "meshcat_scene_html",
        "render_html",
        "synthetic_report_data",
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


def test_write_report_goes_through_the_atomic_writer(tmp_path, data, monkeypatch):
    calls = []

    def record(path, text):
        calls.append((path, text))
        return files_module.write_atomic(path, text)

    monkeypatch.setattr(page_module, "render_html", lambda d: "<!DOCTYPE html><p>page</p>")
    monkeypatch.setattr(page_module, "write_atomic", record)
    out = write_report(data, tmp_path / "r.html")
    assert calls == [(tmp_path / "r.html", "<!DOCTYPE html><p>page</p>")]
    assert out == tmp_path / "r.html"
    assert out.read_text(encoding="utf-8") == "<!DOCTYPE html><p>page</p>"


def test_synthetic_data_defaults_to_a_five_second_move():
    d = synthetic_report_data()
    assert d.trajectory is not None
    assert d.trajectory.duration_s == pytest.approx(5.0)
    assert d.trajectory.t.size == 5001
    assert list(d.paths) == ["tpp", "tpp-star", "prm"]
    path_only = synthetic_report_data(with_trajectory=False)
    assert path_only.trajectory is None
    assert path_only.certificate is None
