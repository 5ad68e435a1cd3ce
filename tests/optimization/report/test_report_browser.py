"""The plane report in a real headless Chromium: offline, no errors, a rendered scene, a full
animation.

Needs the Debian ``chromium`` package (``/usr/bin/chromium``) and the Python ``playwright``
package (no ``playwright install``: the system browser is used). Missing either is a failure,
not a skip: CI installs both (:mod:`tests.optimization.report.pages`).
"""

from __future__ import annotations

import numpy as np
import pytest

from optimization.app.report import synthetic_solution, write_report
from scara import Scara, fk
from tests.optimization.report.pages import (
    ANIMATED_JS,
    SHOTS,
    assert_offline,
    chromium,
    drawn_pixels,
    node_position,
    open_page,
    scene_pixels,
    seek,
)

pytestmark = pytest.mark.browser

ROBOT = Scara()
QUILL = ["drake", "visualizer", "scara", "quill"]


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The 3 s synthetic solution's trajectory and its report."""
    solution = synthetic_solution(duration_s=3.0)
    path = write_report(solution, tmp_path_factory.mktemp("report") / "report.html")
    return solution.outcome.trajectory, path


@pytest.fixture(scope="module")
def visit(browser, report):
    """The 3 s report opened once; tests seek explicitly, so their order does not matter."""
    _, path = report
    v = open_page(browser, path, ANIMATED_JS)
    try:
        yield v
    finally:
        v.page.close()


def _tool_xy(visit) -> np.ndarray:
    """The quill's (x, y) in Drake's world frame, read from the three.js scene tree."""
    return node_position(visit, QUILL)[:2]


def test_report_is_offline_and_error_free(visit):
    visit.page.wait_for_timeout(500)
    assert_offline(visit)
    assert visit.page.url.startswith("file://")


def test_scene_renders_robot_obstacles_and_paths(visit, report):
    traj, _ = report
    seek(visit, traj.duration_s)
    img = scene_pixels(visit, "scene_end")
    assert img.std() > 20.0, "the 3D view looks blank"
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    assert np.sum((b > r + 80) & (b > g + 40)) > 5000, "link 1 (blue) not visible"
    assert np.sum((r > 180) & (g > 90) & (g < 200) & (b < 100)) > 5000, "link 2 (orange) not seen"
    # Half way the arm stands over neither end: the start ball and the paths near the goal (the
    # planners' own, which run under link 2 at the goal pose) are in view.
    seek(visit, traj.duration_s / 2)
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
        assert drawn_pixels(visit, node) > at_least, f"{'/'.join(node)} is not visible"
    visit.page.screenshot(path=str(SHOTS / "page.png"), full_page=True)


def test_animation_runs_from_start_pose_to_goal_pose(visit, report):
    traj = report[0]
    duration = visit.frame.evaluate("() => viewer.animator.duration")
    assert duration == pytest.approx(traj.duration_s, abs=1.0 / 30.0 + 1e-9)
    seek(visit, 0.0)
    np.testing.assert_allclose(_tool_xy(visit), fk(ROBOT, traj.q[0]), atol=1e-3)
    first = scene_pixels(visit, "scene_t0")
    seek(visit, duration)
    np.testing.assert_allclose(_tool_xy(visit), fk(ROBOT, traj.q[-1]), atol=1e-3)
    last = scene_pixels(visit, "scene_tend")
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
    traj = report[0]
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
    path = write_report(synthetic_solution(with_trajectory=False), tmp_path / "path_only.html")
    ready = (
        "() => window.viewer && viewer.scene_tree.find(['report', 'obstacles'])"
        ".children['circle0'] !== undefined"
    )
    v = open_page(browser, path, ready)
    try:
        v.page.wait_for_timeout(500)
        assert v.errors == []
        assert v.blocked == []
        assert v.page.locator("img").count() == 1
    finally:
        v.page.close()
