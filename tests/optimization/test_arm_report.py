"""The version-2 report (:func:`optimization.app.report.write_report` of a whole-arm solution, as
``scara-tpp plan ARM.json --html`` writes it): complete, self-contained, repeatable, and in a real
headless Chromium offline, with the arm, the obstacle prisms and the figures.

The browser tests need Debian's ``chromium`` (``/usr/bin/chromium``, or ``SCARA_TPP_CHROMIUM``)
and the Python ``playwright`` package, as the version-1 report's browser tests do; a missing one
is a failure, not a skip (:mod:`tests.optimization.report.pages`).
"""

from __future__ import annotations

import base64
import html
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from optimization.app.cli import main
from optimization.app.report import write_report
from optimization.result import result_document, write_result
from optimization.solve import solve
from scara import Scara
from tests.optimization.report.pages import (
    ANIMATED_JS,
    BOUNDS_JS,
    RESOURCE_URL,
    SHOTS,
    assert_nothing_remote,
    assert_offline,
    children,
    chromium,
    drawn_pixels,
    fmt,
    node_position,
    open_page,
    outer,
    parse,
    scene_pixels,
    seek,
)
from tpp import load_scenario
from tpp.cspace.checker import prisms_of

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "scenarios" / "arm_low_block.json"
BODIES = ("link1", "link2", "quill")

TIMING_TABLE = re.compile(r"<table><caption>Timing \[s\]</caption>.*?</table>", re.S)
QUILL = ["drake", "visualizer", "scara3d", "quill"]


@dataclass(frozen=True)
class Run:
    """One solution written as its result file and its report."""

    out: Path
    report: Path
    result: dict[str, Any]
    page: str


def _plan(directory: Path, *, optimize_motion: bool = True) -> Run:
    """Solve the scenario and write both files, as ``scara-tpp plan --out --html`` does."""
    robot = Scara()
    solution = solve(load_scenario(SCENARIO), robot=robot, optimize_motion=optimize_motion)
    out = write_result(directory / "result.json", result_document(solution, robot=robot))
    report = write_report(solution, directory / "report.html", robot=robot)
    assert report == (directory / "report.html").resolve()
    return Run(
        out,
        report,
        json.loads(out.read_text(encoding="utf-8")),
        report.read_text(encoding="utf-8"),
    )


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Run:
    return _plan(tmp_path_factory.mktemp("arm_report"))


# -- the file ------------------------------------------------------------------------------


def test_the_result_and_one_report_and_nothing_else_are_written(run):
    assert run.result["version"] == 2
    assert run.result["optimization"]["certificate"]["ok"] is True
    assert sorted(p.name for p in run.report.parent.iterdir()) == ["report.html", "result.json"]
    assert run.page.startswith("<!DOCTYPE html>")
    assert run.page.rstrip().endswith("</html>")


def test_the_cli_writes_the_result_and_one_report_and_nothing_else(tmp_path, run):
    out, report = tmp_path / "result.json", tmp_path / "report.html"
    status = main(["plan", str(SCENARIO), "--out", str(out), "--html", str(report), "--quiet"])
    assert status == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "result.json"]
    page = report.read_text(encoding="utf-8")
    assert json.loads(out.read_text(encoding="utf-8"))["version"] == 2
    assert page.startswith("<!DOCTYPE html>")
    assert page.rstrip().endswith("</html>")
    # The command line writes the page this module's runs write (the timings apart).
    assert TIMING_TABLE.sub("", page) == TIMING_TABLE.sub("", run.page)


def test_no_tag_or_style_references_a_remote_resource(run):
    assert_nothing_remote(run.page)


def test_no_address_to_fetch_anywhere_in_the_page(run):
    inner = html.unescape(run.page)
    assert RESOURCE_URL.findall(inner) == []
    assert "cdn." not in inner
    # Around Meshcat's document the page holds no address at all.
    assert re.findall(r"(?:https?|wss?)://", outer(run.page)) == []
    assert "MeshCat" in inner  # three.js and Meshcat's viewer are inlined


def test_the_three_figures_are_inline_pngs(run):
    imgs = [a for t, a in parse(outer(run.page)).tags if t == "img"]
    assert len(imgs) == 3
    for a in imgs:
        src = a["src"] or ""
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    alts = " ".join(a["alt"] or "" for a in imgs)
    for word in ("configuration space", "clearance", "joints"):
        assert word in alts


def test_the_clearance_table_holds_the_certificate_of_each_body(run):
    tables = parse(outer(run.page)).tables
    rows = tables["Clearance per body (beyond the safety margin)"]
    assert rows[0][:2] == ["body", "certified bound [mm]"]
    certificate = run.result["optimization"]["certificate"]
    assert [r[0] for r in rows[1:]] == list(BODIES)
    for row in rows[1:]:
        assert row[1] == fmt(1000.0 * certificate["clearance_m"][row[0]])
        assert row[2] == fmt(1000.0 * certificate["sampled_clearance_m"][row[0]])
        # The report's own finer look never finds less than the certified bound.
        assert float(row[3]) >= float(row[1]) - 1e-3


def test_the_plan_and_limit_tables_match_the_result_file(run):
    tables = parse(outer(run.page)).tables
    plan = dict(tables["Plan"][1:])
    path = run.result["path"]
    assert plan["traverse height of the tool tip [m]"] == fmt(path["tip_z"])
    assert plan["elbows (start / goal)"] == f"{path['elbows'][0]:+d} / {path['elbows'][1]:+d}"
    assert plan["waypoints"] == str(len(path["q"]))
    considered = tables["Traverse heights and elbows considered"]
    assert len(considered) - 1 == len(path["candidates"])
    assert sum(r[-1] == "yes" for r in considered[1:]) == 1
    limits = {r[0].split(" [")[0]: r[1:] for r in tables["Limits"][1:]}
    assert limits["velocity"] == [fmt(v) for v in run.result["limits"]["velocity"]]
    assert limits["effort"] == [fmt(v) for v in run.result["limits"]["torque"]]
    ratios = {r[0]: r[1:] for r in tables["Largest bound over the motion, % of the limit"][1:]}
    assert set(ratios) == {"velocity", "acceleration", "jerk", "effort"}
    assert all(float(v) <= 100.0 + 1e-6 for values in ratios.values() for v in values)


def test_two_runs_give_the_same_page_apart_from_the_timing_table(run, tmp_path):
    again = _plan(tmp_path)
    assert len(TIMING_TABLE.findall(run.page)) == 1
    assert TIMING_TABLE.sub("", again.page) == TIMING_TABLE.sub("", run.page)


def test_a_path_only_report_has_the_configuration_space_and_no_controls(tmp_path):
    page = _plan(tmp_path, optimize_motion=False).page
    imgs = [a for t, a in parse(outer(page)).tags if t == "img"]
    assert [a["alt"] for a in imgs] == [
        "configuration space with the planned joint path and the trajectory"
    ]
    assert 'id="time"' not in page
    assert "path only" in page
    assert "Plan" in parse(outer(page)).tables
    assert "Clearance per body (beyond the safety margin)" not in parse(outer(page)).tables


# -- in the browser ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


@pytest.fixture(scope="module")
def visit(browser, run):
    v = open_page(browser, run.report, ANIMATED_JS, shots=SHOTS / "arm")
    try:
        yield v
    finally:
        v.page.close()


@pytest.mark.browser
def test_the_report_loads_offline_without_errors(visit):
    visit.page.wait_for_timeout(500)
    assert_offline(visit)


@pytest.mark.browser
def test_the_scene_holds_the_arms_bodies_and_the_obstacle_prisms(visit, run):
    assert visit.frame.locator("canvas").count() >= 1
    assert children(visit, ["drake", "visualizer"]) == ["scara3d"]
    arm = children(visit, ["drake", "visualizer", "scara3d"])
    assert {"base_link", "link1", "link2", "quill"} <= set(arm)
    assert {"obstacles", "margins", "plan", "tip_path", "start", "goal"} <= set(
        children(visit, ["report"])
    )
    prisms = prisms_of(load_scenario(SCENARIO))
    assert children(visit, ["report", "obstacles"]) == [f"obstacle{i}" for i in range(len(prisms))]
    for i, prism in enumerate(prisms):
        lo, hi = visit.frame.evaluate(BOUNDS_JS, ["report", "obstacles", f"obstacle{i}"])
        corners = prism.vertices()
        # The prism stands on the table up to its own height over its plan-view shape.
        np.testing.assert_allclose(lo, [*corners.min(axis=0), 0.0], atol=1e-6)
        np.testing.assert_allclose(hi, [*corners.max(axis=0), prism.height_m], atol=1e-6)
    lo, hi = visit.frame.evaluate(BOUNDS_JS, ["drake", "visualizer", "scara3d", "base_link"])
    np.testing.assert_allclose([lo[2], hi[2]], [0.0, 0.44], atol=1e-6)  # the base column


@pytest.mark.browser
def test_the_arm_moves_from_the_start_to_the_goal_and_is_drawn(visit, run):
    traj = run.result["trajectory"]
    duration = visit.frame.evaluate("() => viewer.animator.duration")
    assert duration == pytest.approx(traj["duration"], abs=1.0 / 30.0 + 1e-9)
    seek(visit, 0.0)
    np.testing.assert_allclose(node_position(visit, QUILL), traj["ee"][0], atol=1e-4)
    first = scene_pixels(visit, "scene_t0")
    seek(visit, duration)
    np.testing.assert_allclose(node_position(visit, QUILL), traj["ee"][-1], atol=1e-4)
    last = scene_pixels(visit, "scene_tend")
    assert np.abs(first - last).mean() > 1.0, "the arm did not move on screen"
    for node, at_least in (
        (["drake", "visualizer", "scara3d"], 20_000),
        (["report", "obstacles"], 1_000),
        (["report", "margins"], 2_000),
        (["report", "tip_path"], 80),
        (["report", "plan"], 80),
    ):
        assert drawn_pixels(visit, node) > at_least, f"{'/'.join(node)} is not visible"
    # At either end the arm stands over start or goal: see both half way.
    seek(visit, duration / 2)
    for node in (["report", "start"], ["report", "goal"]):
        assert drawn_pixels(visit, node) > 100, f"{'/'.join(node)} is not visible"
    visit.page.screenshot(path=str(visit.shots / "page.png"), full_page=True)


@pytest.mark.browser
def test_the_page_shows_the_figures_the_tables_and_working_controls(visit, run):
    page = visit.page
    images = page.locator("img")
    assert images.count() == 3
    for k in range(3):
        assert images.nth(k).get_attribute("src").startswith("data:image/png;base64,")
        assert images.nth(k).evaluate("(img) => img.complete && img.naturalWidth > 300")
    table = page.locator("table", has=page.locator("caption", has_text="Clearance per body"))
    assert table.locator("tbody tr td:first-child").all_inner_texts() == list(BODIES)
    page.wait_for_function("() => document.getElementById('time').max > 1", timeout=10_000)
    visit.frame.evaluate("() => viewer.animator.pause()")
    half = run.result["trajectory"]["duration"] / 2
    page.locator("#time").fill(str(half))
    page.wait_for_timeout(200)
    t = np.asarray(run.result["trajectory"]["t"])
    ee = np.asarray(run.result["trajectory"]["ee"])
    expected = [np.interp(half, t, ee[:, j]) for j in range(3)]
    np.testing.assert_allclose(node_position(visit, QUILL), expected, atol=2e-3)
    assert visit.errors == []
    assert visit.blocked == []


@pytest.mark.browser
def test_a_path_only_report_loads_offline(browser, tmp_path):
    report = _plan(tmp_path, optimize_motion=False).report
    ready = (
        "() => window.viewer && viewer.scene_tree.find(['report', 'obstacles'])"
        ".children['obstacle0'] !== undefined"
        " && viewer.scene_tree.find(['drake', 'visualizer', 'scara3d'])"
        ".children['quill'] !== undefined"
    )
    v = open_page(browser, report, ready, shots=SHOTS / "arm")
    try:
        v.page.wait_for_timeout(500)
        # The arm stands at the start.
        start = load_scenario(SCENARIO).start
        np.testing.assert_allclose(node_position(v, QUILL), start, atol=1e-6)
        assert v.errors == []
        assert v.blocked == []
        assert v.page.locator("img").count() == 1
    finally:
        v.page.close()


def test_the_class_table_matches_the_alternatives_of_the_result(tmp_path):
    from tests.arm_scenes import post_between
    from tpp.load import parse_scenario

    robot = Scara()
    solution = solve(parse_scenario(post_between()), robot=robot, objective="time")
    doc = result_document(solution, robot=robot)
    page = write_report(solution, tmp_path / "r.html", robot=robot).read_text(encoding="utf-8")
    table = parse(outer(page)).tables[
        "Arm classes (signature around the solids taller than the traverse)"
    ]
    rows = table[1:]
    assert [r[0] for r in rows] == [a["signature"] for a in doc["alternatives"]]
    assert [r[-1] == "yes" for r in rows] == [a["chosen"] for a in doc["alternatives"]]
    assert [r[5] for r in rows] == [
        fmt(a["certified_duration"]) if a["certified_duration"] is not None else "-"
        for a in doc["alternatives"]
    ]
