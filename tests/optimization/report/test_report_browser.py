"""The report in a real headless Chromium: offline, no errors, a rendered scene, a full animation.

Needs the Debian ``chromium`` package (``/usr/bin/chromium``) and the Python ``playwright``
package (no ``playwright install``: the system browser is used). Missing either is a failure,
not a skip: CI installs both.
"""

from __future__ import annotations

import io
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from optimization.app.report import synthetic_report_data, write_report
from scara import Scara, fk

pytestmark = pytest.mark.browser

ROBOT = Scara()

CHROMIUM = os.environ.get("SCARA_TPP_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SHOTS = Path(os.environ.get("SCARA_TPP_SCREENSHOTS", "/tmp/scara-tpp-report-shots"))
VIEWPORT = {"width": 1300, "height": 900}


@dataclass
class Visit:
    """A page opened with every request recorded and everything but the file itself blocked."""

    page: Any
    frame: Any
    requests: list[str] = field(default_factory=list)
    blocked: list[str] = field(default_factory=list)
    websockets: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("the Python package 'playwright' is missing: pip install 'playwright>=1.40'")
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)) and not shutil.which(
        CHROMIUM
    ):
        pytest.fail(
            f"Chromium not found at {CHROMIUM}: apt-get update && apt-get install -y chromium "
            "(or set SCARA_TPP_CHROMIUM)"
        )
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    data = synthetic_report_data(duration_s=3.0)
    return data, write_report(data, tmp_path_factory.mktemp("report") / "report.html")


@pytest.fixture(scope="module")
def visit(browser, report):
    """The 3 s report opened once; tests seek explicitly, so their order does not matter."""
    _, path = report
    v = _open(browser, path.as_uri())
    try:
        yield v
    finally:
        v.page.close()


def _open(browser, url: str) -> Visit:
    page = browser.new_page(viewport=VIEWPORT)
    visit = Visit(page=page, frame=None)

    def route(r):
        url = r.request.url
        if url.startswith(("file://", "data:", "about:", "blob:")):
            r.continue_()
        else:
            visit.blocked.append(url)
            r.abort()

    page.route("**/*", route)
    page.on("request", lambda r: visit.requests.append(r.url))
    page.on("websocket", lambda ws: visit.websockets.append(ws.url))
    page.on("pageerror", lambda e: visit.errors.append(f"pageerror: {e}"))
    page.on(
        "console",
        lambda m: visit.errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None,
    )
    page.goto(url, wait_until="load")
    scene = page.frame_locator("#scene").owner.element_handle()
    visit.frame = scene.content_frame()
    visit.frame.wait_for_function(
        "() => window.viewer && viewer.animator && viewer.animator.duration > 0", timeout=30_000
    )
    return visit


def _seek(visit: Visit, t: float) -> None:
    visit.frame.evaluate(
        "(t) => { const a = viewer.animator; a.pause(); a.seek(t); a.display_progress(t); "
        "viewer.render(); }",
        t,
    )
    visit.page.wait_for_timeout(300)


def _tool_xy(visit: Visit) -> np.ndarray:
    """The quill's (x, y) in Drake's world frame, read from the three.js scene tree."""
    xyz = visit.frame.evaluate(
        "() => viewer.scene_tree.find(['drake', 'visualizer', 'scara', 'quill'])"
        ".object.position.toArray()"
    )
    return np.asarray(xyz[:2])


def _scene_pixels(visit: Visit, name: str) -> np.ndarray:
    from PIL import Image

    SHOTS.mkdir(parents=True, exist_ok=True)
    png = visit.page.locator("#scene").screenshot(path=str(SHOTS / f"{name}.png"))
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def _drawn_pixels(visit: Visit, path: list[str]) -> int:
    """Pixels of the 3D view that change when the scene node at ``path`` is hidden."""
    shown = _scene_pixels(visit, "_shown")
    visit.frame.evaluate(
        "(p) => { viewer.set_property(p, 'visible', false); viewer.render(); }", path
    )
    visit.page.wait_for_timeout(200)
    hidden = _scene_pixels(visit, "_hidden")
    visit.frame.evaluate(
        "(p) => { viewer.set_property(p, 'visible', true); viewer.render(); }", path
    )
    visit.page.wait_for_timeout(200)
    return int(np.sum(np.abs(shown - hidden).max(axis=-1) > 30))


def test_report_is_offline_and_error_free(visit):
    visit.page.wait_for_timeout(500)
    schemes = {u.split(":", 1)[0] for u in visit.requests}
    assert schemes <= {"file", "data", "about", "blob"}, visit.requests
    assert visit.blocked == []
    assert visit.websockets == []
    assert visit.errors == []
    assert visit.page.url.startswith("file://")


def test_scene_renders_robot_obstacles_and_paths(visit, report):
    data, _ = report
    _seek(visit, data.trajectory.duration_s)
    img = _scene_pixels(visit, "scene_end")
    assert img.std() > 20.0, "the 3D view looks blank"
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    assert np.sum((b > r + 80) & (b > g + 40)) > 5000, "link 1 (blue) not visible"
    assert np.sum((r > 180) & (g > 90) & (g < 200) & (b < 100)) > 5000, "link 2 (orange) not seen"
    for node, at_least in (
        (["drake", "visualizer"], 20_000),  # the robot
        (["report", "obstacles"], 5_000),
        (["report", "margins"], 8_000),
        (["report", "paths", "tpp"], 150),
        (["report", "paths", "tpp-star"], 150),
        (["report", "paths", "prm"], 100),
        (["report", "corridor"], 300),
        (["report", "roadmap"], 10),
        (["report", "start"], 60),
        (["report", "workspace"], 800),
    ):
        assert _drawn_pixels(visit, node) > at_least, f"{'/'.join(node)} is not visible"
    visit.page.screenshot(path=str(SHOTS / "page.png"), full_page=True)


def test_animation_runs_from_start_pose_to_goal_pose(visit, report):
    traj = report[0].trajectory
    duration = visit.frame.evaluate("() => viewer.animator.duration")
    assert duration == pytest.approx(traj.duration_s, abs=1.0 / 30.0 + 1e-9)
    _seek(visit, 0.0)
    np.testing.assert_allclose(_tool_xy(visit), fk(ROBOT, traj.q[0]), atol=1e-3)
    first = _scene_pixels(visit, "scene_t0")
    _seek(visit, duration)
    np.testing.assert_allclose(_tool_xy(visit), fk(ROBOT, traj.q[-1]), atol=1e-3)
    last = _scene_pixels(visit, "scene_tend")
    assert np.abs(first - last).mean() > 1.0, "the robot did not move on screen"

    # Played in real time from the start, the clip reaches its last frame.
    visit.frame.evaluate("() => { viewer.animator.reset(); viewer.animator.play(); }")
    visit.frame.wait_for_function(
        "(d) => viewer.animator.time >= d - 1e-6",
        arg=duration,
        timeout=int(1000 * (duration + 20.0)),
    )
    np.testing.assert_allclose(_tool_xy(visit), fk(ROBOT, traj.q[-1]), atol=1e-3)


def test_page_slider_and_play_button_drive_the_animation(visit, report):
    traj = report[0].trajectory
    page = visit.page
    # The page's script found the animator and took its duration.
    page.wait_for_function("() => document.getElementById('time').max > 1", timeout=10_000)
    visit.frame.evaluate("() => viewer.animator.pause()")
    page.locator("#time").fill(str(traj.duration_s / 2))
    page.wait_for_timeout(200)
    q_mid = np.array([np.interp(traj.duration_s / 2, traj.t, traj.q[:, j]) for j in range(2)])
    np.testing.assert_allclose(_tool_xy(visit), fk(ROBOT, q_mid), atol=2e-3)
    page.locator("#play").click()
    visit.frame.wait_for_function("() => viewer.animator.playing", timeout=5_000)
    visit.frame.wait_for_function(
        f"() => viewer.animator.time > {traj.duration_s / 2 + 0.2}", timeout=10_000
    )


def test_no_errors_after_interaction(visit):
    assert visit.errors == []
    assert visit.blocked == []


def test_path_only_report_loads_offline(browser, tmp_path):
    path = write_report(synthetic_report_data(with_trajectory=False), tmp_path / "path_only.html")
    page = browser.new_page(viewport=VIEWPORT)
    errors: list[str] = []
    blocked: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.route(
        "**/*",
        lambda r: (
            r.continue_()
            if r.request.url.startswith(("file://", "data:", "about:"))
            else (blocked.append(r.request.url), r.abort())
        ),
    )
    try:
        page.goto(path.as_uri(), wait_until="load")
        frame = page.frame_locator("#scene").owner.element_handle().content_frame()
        frame.wait_for_function(
            "() => window.viewer && viewer.scene_tree.find(['report', 'obstacles'])"
            ".children['circle0'] !== undefined",
            timeout=30_000,
        )
        page.wait_for_timeout(500)
        assert errors == []
        assert blocked == []
        assert page.locator("img").count() == 1
    finally:
        page.close()
