"""The cycle report (:func:`optimization.app.report.write_report` of a cycle's solution, as
``scara-tpp plan CYCLE.json --html`` writes it): complete, self-contained, its scene the whole
cycle, its tables the result's numbers, and in a real headless Chromium offline.

The scene's data is read back from the page itself: Meshcat's static page carries its commands
as msgpack (decoded with the ``msgpack`` package, which the test extras bring with
``distributed``). The browser test needs Debian's ``chromium`` (``/usr/bin/chromium``, or
``SCARA_TPP_CHROMIUM``) and ``playwright``, as the other report tests do; a missing one is a
failure, not a skip (:mod:`tests.optimization.report.pages`).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from optimization.app.cli import main
from optimization.app.report import ReportError, write_report
from optimization.app.report.cycle import cycle_dwells_s, cycle_motion
from optimization.app.report.cycle_figures import vertical_ends
from optimization.app.report.cycle_tables import cycle_tables
from optimization.core.motion import sample_times
from optimization.cycle.arch import ArchMotion
from optimization.cycle.plan import CycleResult
from optimization.cycle.thermal import FixKind, ThermalFix
from optimization.result import result_document
from optimization.solve import Solution, solve
from scara import Scara
from scara.kinematics import tip_points
from tests.optimization.report.pages import (
    BOUNDS_JS,
    RESOURCE_URL,
    SHOTS,
    assert_nothing_remote,
    chromium,
    fmt,
    open_page,
    outer,
    parse,
    scene_commands,
    scene_document,
    seek,
)
from tpp import load_scenario
from tpp.cspace.checker import prisms_of

ROOT = Path(__file__).resolve().parents[2]
STANDARD = ROOT / "examples" / "scenarios" / "cycle_standard.json"
#: The standard cycle has no obstacle; this one has a block between the stations.
LOW_BLOCK = ROOT / "examples" / "scenarios" / "cycle_low_block.json"
THERMAL = "Thermal check: RMS effort over the repeated cycle"


@dataclass(frozen=True)
class Report:
    """A cycle solved, its result document, and the report written from the solution."""

    solution: Solution
    result: CycleResult
    robot: Scara
    doc: dict[str, Any]
    path: Path
    written: Path
    page: str


def _report(scenario: Path, directory: Path) -> Report:
    robot = Scara()
    solution = solve(load_scenario(scenario), robot=robot)
    assert solution.cycle is not None
    doc = result_document(solution, robot=robot, dt_s=0.01)
    path = directory / "cycle.html"
    written = write_report(solution, path, robot=robot)
    page = path.read_text(encoding="utf-8")
    return Report(solution, solution.cycle, robot, doc, path, written, page)


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Report:
    return _report(STANDARD, tmp_path_factory.mktemp("cycle_report"))


def _line(page: str, path: str) -> np.ndarray:
    """The vertices ``(N, 3)`` of the line object that the scene sets at ``path``."""
    (command,) = [
        c for c in scene_commands(page) if c["type"] == "set_object" and c["path"] == path
    ]
    (geometry,) = command["object"]["geometries"]
    position = geometry["data"]["attributes"]["position"]
    return np.asarray(position["array"], dtype=float).reshape(-1, position["itemSize"])


def _segment_distances(points: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Each point's distance to the polyline ``curve`` ``(M, 3)`` [m]."""
    a, b = curve[:-1], curve[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-30)
    out = np.empty(points.shape[0])
    for i, p in enumerate(points):
        s = np.clip(np.sum((p - a) * ab, axis=1) / length2, 0.0, 1.0)
        out[i] = np.min(np.linalg.norm(a + s[:, None] * ab - p, axis=1))
    return out


# -- the file ------------------------------------------------------------------------------


def test_the_report_is_one_whole_html_file(report):
    assert report.written == report.path.resolve()
    assert sorted(p.name for p in report.path.parent.iterdir()) == ["cycle.html"]
    assert report.page.startswith("<!DOCTYPE html>")
    assert report.page.rstrip().endswith("</html>")
    assert "MeshCat" in scene_document(report.page)  # three.js and Meshcat's viewer are inlined


def test_no_tag_or_style_references_a_remote_resource(report):
    assert_nothing_remote(report.page)


def test_no_address_to_fetch_anywhere_in_the_page(report):
    assert RESOURCE_URL.findall(html.unescape(report.page)) == []
    assert "cdn." not in html.unescape(report.page)
    assert re.findall(r"(?:https?|wss?)://", outer(report.page)) == []


def test_one_timeline_per_leg_and_the_cycle_figures_are_inline_pngs(report):
    imgs = [a for t, a in parse(outer(report.page)).tags if t == "img"]
    for a in imgs:
        src = a["src"] or ""
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    timelines = [a["alt"] for a in imgs if (a["alt"] or "").startswith("timeline of leg")]
    legs = report.result.legs
    assert timelines == [
        f"timeline of leg {k + 1}: {lm.leg.start.id} to {lm.leg.end.id}"
        for k, lm in enumerate(legs)
    ]
    assert len(imgs) == len(legs) + 2  # and the cycle's strip and joints
    for k in range(len(legs)):
        assert f'<section class="leg" id="leg-{k + 1}">' in report.page


def test_the_thermal_table_holds_the_rms_efforts_against_the_rated_ones(report):
    rows = parse(outer(report.page)).tables[THERMAL]
    assert rows[0] == ["joint", "RMS effort", "rated continuous", "RMS / rated", "verdict"]
    thermal = report.result.thermal
    assert [r[0] for r in rows[1:]] == ["joint 1 [N m]", "joint 2 [N m]", "joint 3 [N]"]
    for j, row in enumerate(rows[1:]):
        assert row[1:4] == [fmt(thermal.rms[j]), fmt(thermal.rated[j]), fmt(thermal.ratio[j])]
        assert row[4] == ("ok" if thermal.rms[j] <= thermal.rated[j] else "exceeded")
    # The standard cycle, uncorrected, overheats joint 1 (the example is there to show it).
    assert not thermal.ok
    assert rows[1][4] == "exceeded"


def test_the_cycle_table_holds_the_cycle_time_and_the_dwell(report):
    cycle = dict(parse(outer(report.page)).tables["Cycle"][1:])
    result = report.result
    assert cycle["cycle time [s]"] == fmt(result.cycle_time_s)
    assert cycle["dwell [s]"] == fmt(report.doc["dwell_s"])
    assert cycle["moving [s]"] == fmt(sum(lm.duration_s for lm in result.legs))
    assert cycle["legs"] == str(len(result.legs))
    assert cycle["RMS efforts within rated"] == ("ok" if result.thermal.ok else "exceeded")
    stations = parse(outer(report.page)).tables["Stations"]
    assert [r[0] for r in stations[1:]] == [s.id for s in result.scenario.cycle.stations]


def test_the_legs_table_holds_each_legs_shares_from_the_result_document(report):
    rows = parse(outer(report.page)).tables["Legs: where the time goes (% of each leg)"]
    header = rows[0]
    assert len(rows) - 1 == len(report.result.legs)
    for lm, leg_doc, row in zip(report.result.legs, report.doc["legs"], rows[1:], strict=True):
        cell = dict(zip(header, row, strict=True))
        act = leg_doc["activity"]
        assert cell["route"] == f"{lm.leg.start.id} to {lm.leg.end.id}"
        assert cell["duration [s]"] == fmt(lm.duration_s)
        assert cell["payload [kg]"] == fmt(lm.leg.payload_kg)
        assert cell["traverse height [m]"] == fmt(lm.plan.tip_z_m)
        assert cell["blend"] == fmt(lm.blend)
        for kind in ("velocity", "acceleration", "jerk", "torque", "clearance"):
            assert cell[f"{kind} [%]"] == fmt(100.0 * act[kind]["share"])
        assert cell["first to relax"] == (act["first_to_relax"] or "none")


def test_the_scene_draws_the_whole_cycles_tool_path_through_the_legs_tip_positions(report):
    result, robot = report.result, report.robot
    line = _line(report.page, "/report/tip_path")
    # Independently: each leg's tool tip, densely, from its own motion.
    legs = [
        tip_points(robot, lm.optimized.motion.evaluate(sample_times(lm.duration_s, 1e-3))[0])
        for lm in result.legs
    ]
    curve = np.vstack(legs)
    assert line.shape[0] > 100
    # Every vertex of the drawn line lies on the legs' tip curve (float32 in the page) ...
    assert np.max(_segment_distances(line, curve)) < 1e-5
    # ... from the first station, through every leg's end in order, back to where it ends ...
    np.testing.assert_allclose(line[0], legs[0][0], atol=1e-6)
    np.testing.assert_allclose(line[-1], legs[-1][-1], atol=1e-6)
    at = 0
    for leg in legs:
        # The first vertex after the previous leg's end at this leg's start, then at its end.
        for point in (leg[0], leg[-1]):
            at += int(np.argmin(np.linalg.norm(line[at:] - point, axis=1)))
            np.testing.assert_allclose(line[at], point, atol=1e-6)
    np.testing.assert_allclose(line[at:], np.tile(legs[-1][-1], (line.shape[0] - at, 1)), atol=1e-6)
    # ... and as long as the legs together.
    length = sum(float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) for p in legs)
    drawn = float(np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1)))
    assert drawn == pytest.approx(length, rel=2e-3)


def test_the_scene_marks_every_station_where_the_legs_meet(report):
    commands = scene_commands(report.page)
    placed = {
        c["path"]: list(c["matrix"][12:15])
        for c in commands
        if c["type"] == "set_transform" and c["path"].startswith("/report/stations/")
    }
    marked = [
        c["path"]
        for c in commands
        if c["type"] == "set_object" and c["path"].startswith("/report/stations/")
    ]
    stations = report.result.scenario.cycle.stations
    assert sorted(placed) == sorted(marked) == sorted(f"/report/stations/{s.id}" for s in stations)
    # The stations take the place of the single motion's start and goal.
    drawn = {c["path"] for c in commands if c["type"] == "set_object"}
    assert "/report/start" not in drawn and "/report/goal" not in drawn
    for s in stations:
        np.testing.assert_allclose(placed[f"/report/stations/{s.id}"], s.point, atol=1e-12)
    ends = {lm.leg.end.id: tip_points(report.robot, lm.plan.q[-1:])[0] for lm in report.result.legs}
    for s in stations:
        np.testing.assert_allclose(ends[s.id], s.point, atol=1e-6)


def test_the_cycle_motion_runs_the_legs_and_rests_for_each_dwell(report):
    result = report.result
    dwells = cycle_dwells_s(result, report.robot)
    assert dwells == [lm.leg.end.dwell_s for lm in result.legs]  # no thermal remedy here
    motion = cycle_motion(result, dwells)
    assert motion.duration_s == pytest.approx(result.cycle_time_s, abs=1e-12)
    t0 = 0.0
    for lm, dwell in zip(result.legs, dwells, strict=True):
        inside = np.linspace(0.0, lm.duration_s, 7)
        np.testing.assert_allclose(
            motion.evaluate(t0 + inside)[0], lm.optimized.motion.evaluate(inside)[0], atol=1e-9
        )
        t0 += lm.duration_s
        q, qd, qdd, _ = motion.evaluate(t0 + np.linspace(0.0, dwell, 5))
        np.testing.assert_allclose(q, np.tile(lm.plan.q[-1], (5, 1)), atol=1e-9)
        assert not qd.any() and not qdd.any()
        t0 += dwell


def test_a_thermal_dwell_rests_where_the_least_weight_is_held_and_is_tabled(report):
    result = report.result
    extra = 0.5
    fix = ThermalFix(FixKind.DWELL, 1.0, extra, result.cycle_time_s + extra, result.thermal)
    fixed = dataclasses.replace(result, fix=fix)
    dwells = cycle_dwells_s(fixed, report.robot)
    # After the first leg (at place) the quill holds nothing: the next leg carries no payload.
    assert [lm.leg.payload_kg for lm in result.legs] == [1.0, 0.0]
    assert dwells == pytest.approx([0.1 + extra, 0.1], abs=1e-12)
    assert cycle_motion(fixed, dwells).duration_s == pytest.approx(fixed.cycle_time_s, abs=1e-12)
    cycle = dict(parse(cycle_tables(fixed, dwells)[0]).tables["Cycle"][1:])
    assert cycle["thermal remedy"] == "dwell"
    assert cycle["extra dwell [s]"] == fmt(extra)
    assert cycle["dwell [s]"] == fmt(0.2 + extra)
    assert cycle["cycle time [s]"] == fmt(result.cycle_time_s + extra)


def test_the_vertical_ends_are_the_arch_motions_own(report):
    for lm in report.result.legs:
        motion = lm.optimized.motion
        assert isinstance(motion, ArchMotion)
        ends = vertical_ends(motion)
        assert ends.depart_s == pytest.approx(motion.theta_start_s, abs=1e-6)
        assert ends.approach_s == pytest.approx(motion.theta_end_s, abs=1e-6)
        assert ends.duration_s == motion.duration_s


def test_a_cycle_solution_without_its_legs_is_refused(report, tmp_path):
    target = tmp_path / "refused.html"
    for cycle in (None, dataclasses.replace(report.result, legs=())):
        refused = dataclasses.replace(report.solution, cycle=cycle)
        with pytest.raises(ReportError, match="cycle: a cycle report needs the planned legs"):
            write_report(refused, target, robot=report.robot)
    assert not target.exists()


def test_the_cli_writes_the_result_and_the_report(tmp_path, capsys):
    out, page = tmp_path / "cycle.json", tmp_path / "cycle.html"
    status = main(["plan", str(STANDARD), "--html", str(page), "--out", str(out)])
    assert status == 0
    printed = capsys.readouterr().out
    assert f"report: {page}" in printed and f"result: {out}" in printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cycle.html", "cycle.json"]
    doc = json.loads(out.read_text(encoding="utf-8"))
    text = page.read_text(encoding="utf-8")
    cycle = dict(parse(outer(text)).tables["Cycle"][1:])
    assert cycle["cycle time [s]"] == fmt(doc["cycle_time_s"])
    rows = parse(outer(text)).tables[THERMAL]
    assert [r[1] for r in rows[1:]] == [fmt(x) for x in doc["thermal"]["rms"]]


# -- in the browser ------------------------------------------------------------------------

_TREE_JS = """() => {
  const node = (p) => viewer.scene_tree.find(p);
  const keys = (p) => Object.keys(node(p).children).sort();
  const tip = node(['report', 'tip_path', '<object>']).object;
  return {
    report: keys(['report']),
    obstacles: keys(['report', 'obstacles']),
    stations: keys(['report', 'stations']),
    arm: keys(['drake', 'visualizer', 'scara3d']),
    tip: tip && tip.geometry ? Array.from(tip.geometry.attributes.position.array) : [],
    duration: viewer.animator.duration,
  };
}"""


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


@pytest.mark.browser
def test_the_report_of_a_cycle_with_an_obstacle_loads_offline_with_its_scene(browser, tmp_path):
    low = _report(LOW_BLOCK, tmp_path)
    ready = (
        "() => window.viewer && viewer.animator && viewer.animator.duration > 0"
        " && viewer.scene_tree.find(['report', 'tip_path']).children['<object>']"
    )
    v = open_page(browser, low.path, ready, shots=SHOTS / "cycle")
    page, frame = v.page, v.frame
    requests, blocked, websockets, errors = v.requests, v.blocked, v.websockets, v.errors
    try:
        page.wait_for_timeout(500)
        assert {u.split(":", 1)[0] for u in requests} <= {"file", "data", "about", "blob"}
        assert blocked == [] and websockets == [] and errors == []

        tree = frame.evaluate(_TREE_JS)
        assert {"obstacles", "margins", "plan", "tip_path", "stations"} <= set(tree["report"])
        assert {"base_link", "link1", "link2", "quill"} <= set(tree["arm"])
        # The block stands on the table to its height.
        (prism,) = prisms_of(low.result.scenario)
        assert tree["obstacles"] == ["obstacle0"]
        lo, hi = frame.evaluate(BOUNDS_JS, ["report", "obstacles", "obstacle0"])
        corners = prism.vertices()
        np.testing.assert_allclose(lo, [*corners.min(axis=0), 0.0], atol=1e-6)
        np.testing.assert_allclose(hi, [*corners.max(axis=0), prism.height_m], atol=1e-6)
        # The stations replace the single motion's start and goal.
        assert tree["stations"] == sorted(s.id for s in low.result.scenario.cycle.stations)
        assert "start" not in tree["report"] and "goal" not in tree["report"]
        # The tool path in the browser is the one in the page's data, the whole cycle's.
        tip = np.asarray(tree["tip"]).reshape(-1, 3)
        np.testing.assert_allclose(tip, _line(low.page, "/report/tip_path"), atol=0.0)
        np.testing.assert_allclose(tip[0], low.result.legs[0].plan.points[0], atol=1e-6)
        assert tree["duration"] == pytest.approx(low.result.cycle_time_s, abs=1.0 / 30.0 + 1e-9)

        # Mid-dwell at the second station, the arm's tool stands on it.
        first = low.result.legs[0]
        t = first.duration_s + first.leg.end.dwell_s / 2
        seek(v, t)
        quill = frame.evaluate(
            "() => viewer.scene_tree.find(['drake', 'visualizer', 'scara3d', 'quill'])"
            ".object.position.toArray()"
        )
        np.testing.assert_allclose(quill, first.leg.end.point, atol=1e-4)
        v.shots.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(v.shots / "page.png"), full_page=True)
        scene_png = page.locator("#scene").screenshot(path=str(v.shots / "scene.png"))
        from PIL import Image

        pixels = np.asarray(Image.open(io.BytesIO(scene_png)).convert("RGB"), dtype=float)
        assert pixels.std() > 10.0, "the 3D view is blank"
        assert page.locator("img").count() == len(low.result.legs) + 2
        assert errors == [] and blocked == []
    finally:
        page.close()
