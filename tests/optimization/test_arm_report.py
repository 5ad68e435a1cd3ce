"""The version-2 report (``scara-tpp plan ARM.json --html``): complete, self-contained, repeatable,
and in a real headless Chromium offline, with the arm, the obstacle prisms and the figures.

The browser tests need Debian's ``chromium`` (``/usr/bin/chromium``, or ``SCARA_TPP_CHROMIUM``)
and the Python ``playwright`` package, as the version-1 report's browser tests do; a missing one
is a failure, not a skip.
"""

from __future__ import annotations

import base64
import html
import io
import json
import os
import re
import shutil
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from optimization.app.cli import main
from tpp import load_scenario
from tpp.cspace.checker import prisms_of

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "scenarios" / "arm_low_block.json"
BODIES = ("link1", "link2", "quill")

URL_ATTRIBUTES = {"src", "href", "srcset", "action", "poster", "data", "formaction", "background"}
REMOTE = ("http:", "https:", "ws:", "wss:", "ftp:", "//")
#: An address of something a page would load (Meshcat's script also holds a few plain links in
#: help texts and the XHTML namespace: those are never fetched).
RESOURCE_URL = re.compile(
    r"""(?:https?|wss?)://[^\s"'`<>()]*\.(?:js|mjs|css|json|glb|gltf|png|jpe?g|hdr|ktx2|wasm|bin|obj)\b"""
)
TIMING_TABLE = re.compile(r"<table><caption>Timing \[s\]</caption>.*?</table>", re.S)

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
SHOTS = Path(os.environ.get("SCARA_TPP_SCREENSHOTS", "/tmp/scara-tpp-report-shots")) / "arm"
VIEWPORT = {"width": 1300, "height": 900}


@dataclass(frozen=True)
class Run:
    """One ``scara-tpp plan --out --html`` run."""

    status: int
    out: Path
    report: Path
    result: dict[str, Any]
    page: str


def _plan(directory: Path) -> Run:
    out, report = directory / "result.json", directory / "report.html"
    status = main(["plan", str(SCENARIO), "--out", str(out), "--html", str(report), "--quiet"])
    assert status == 0
    return Run(
        status,
        out,
        report,
        json.loads(out.read_text(encoding="utf-8")),
        report.read_text(encoding="utf-8"),
    )


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Run:
    return _plan(tmp_path_factory.mktemp("arm_report"))


class _Tags(HTMLParser):
    """Every tag with its attributes, the iframe ``srcdoc`` document's too, and table text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.styles: list[str] = []
        self.tables: dict[str, list[list[str]]] = {}
        self._in_style = False
        self._caption: str | None = None
        self._table: list[list[str]] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        self.tags.append((tag, attributes))
        self._in_style = tag == "style"
        if tag == "iframe" and attributes.get("srcdoc"):
            inner = _Tags()
            inner.feed(attributes["srcdoc"])
            self.tags.extend(inner.tags)
            self.styles.extend(inner.styles)
        if tag == "table":
            self._table = []
        elif tag == "caption":
            self._caption = ""
        elif tag == "tr" and self._table is not None:
            self._table.append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        self._in_style = False
        if tag in ("td", "th") and self._cell is not None and self._table:
            self._table[-1].append("".join(self._cell))
            self._cell = None
        elif tag == "table" and self._table is not None:
            self.tables[self._caption or ""] = self._table
            self._table, self._caption = None, None

    def handle_data(self, data):
        if self._in_style:
            self.styles.append(data)
        if self._cell is not None:
            self._cell.append(data)
        elif self._caption is not None and self._table is not None:
            self._caption += data


def _parse(page: str) -> _Tags:
    parser = _Tags()
    parser.feed(page)
    return parser


def _outer(page: str) -> str:
    """The page without the iframe's document (what this toolkit writes around Meshcat's)."""
    return re.sub(r'srcdoc="[^"]*"', 'srcdoc=""', page)


def _fmt(x: float) -> str:
    return f"{x:.4g}"


# -- the file ------------------------------------------------------------------------------


def test_the_cli_writes_the_result_and_one_report_and_nothing_else(run):
    assert run.result["version"] == 2
    assert run.result["optimization"]["certificate"]["ok"] is True
    assert sorted(p.name for p in run.report.parent.iterdir()) == ["report.html", "result.json"]
    assert run.page.startswith("<!DOCTYPE html>")
    assert run.page.rstrip().endswith("</html>")


def test_no_tag_or_style_references_a_remote_resource(run):
    tags = _parse(run.page)
    assert sum(t == "iframe" for t, _ in tags.tags) == 1
    for tag, attrs in tags.tags:
        for name, value in attrs.items():
            if name in URL_ATTRIBUTES and value:
                assert not value.strip().lower().startswith(REMOTE), f"<{tag} {name}={value!r}>"
        if tag == "link":
            pytest.fail(f"external <link> {attrs}")
        if tag == "script":
            assert not attrs.get("src"), f"<script src={attrs['src']!r}>"
    for css in tags.styles:
        assert "@import" not in css
        assert "url(" not in css or "url(data:" in css


def test_no_address_to_fetch_anywhere_in_the_page(run):
    inner = html.unescape(run.page)
    assert RESOURCE_URL.findall(inner) == []
    assert "cdn." not in inner
    # Around Meshcat's document the page holds no address at all.
    assert re.findall(r"(?:https?|wss?)://", _outer(run.page)) == []
    assert "MeshCat" in inner  # three.js and Meshcat's viewer are inlined


def test_the_three_figures_are_inline_pngs(run):
    imgs = [a for t, a in _parse(_outer(run.page)).tags if t == "img"]
    assert len(imgs) == 3
    for a in imgs:
        src = a["src"] or ""
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    alts = " ".join(a["alt"] or "" for a in imgs)
    for word in ("configuration space", "clearance", "joints"):
        assert word in alts


def test_the_clearance_table_holds_the_certificate_of_each_body(run):
    tables = _parse(_outer(run.page)).tables
    rows = tables["Clearance per body (beyond the safety margin)"]
    assert rows[0][:2] == ["body", "certified bound [mm]"]
    certificate = run.result["optimization"]["certificate"]
    assert [r[0] for r in rows[1:]] == list(BODIES)
    for row in rows[1:]:
        assert row[1] == _fmt(1000.0 * certificate["clearance_m"][row[0]])
        assert row[2] == _fmt(1000.0 * certificate["sampled_clearance_m"][row[0]])
        # The report's own finer look never finds less than the certified bound.
        assert float(row[3]) >= float(row[1]) - 1e-3


def test_the_plan_and_limit_tables_match_the_result_file(run):
    tables = _parse(_outer(run.page)).tables
    plan = dict(tables["Plan"][1:])
    path = run.result["path"]
    assert plan["traverse height of the tool tip [m]"] == _fmt(path["tip_z"])
    assert plan["elbows (start / goal)"] == f"{path['elbows'][0]:+d} / {path['elbows'][1]:+d}"
    assert plan["waypoints"] == str(len(path["q"]))
    considered = tables["Traverse heights and elbows considered"]
    assert len(considered) - 1 == len(path["candidates"])
    assert sum(r[-1] == "yes" for r in considered[1:]) == 1
    limits = {r[0].split(" [")[0]: r[1:] for r in tables["Limits"][1:]}
    assert limits["velocity"] == [_fmt(v) for v in run.result["limits"]["velocity"]]
    assert limits["effort"] == [_fmt(v) for v in run.result["limits"]["torque"]]
    ratios = {r[0]: r[1:] for r in tables["Largest bound over the motion, % of the limit"][1:]}
    assert set(ratios) == {"velocity", "acceleration", "jerk", "effort"}
    assert all(float(v) <= 100.0 + 1e-6 for values in ratios.values() for v in values)


def test_two_runs_give_the_same_page_apart_from_the_timing_table(run, tmp_path):
    again = _plan(tmp_path)
    assert len(TIMING_TABLE.findall(run.page)) == 1
    assert TIMING_TABLE.sub("", again.page) == TIMING_TABLE.sub("", run.page)


def test_a_path_only_report_has_the_configuration_space_and_no_controls(tmp_path):
    report = tmp_path / "path_only.html"
    assert main(["plan", str(SCENARIO), "--no-optimize", "--html", str(report), "--quiet"]) == 0
    page = report.read_text(encoding="utf-8")
    imgs = [a for t, a in _parse(_outer(page)).tags if t == "img"]
    assert [a["alt"] for a in imgs] == [
        "configuration space with the planned joint path and the trajectory"
    ]
    assert 'id="time"' not in page
    assert "path only" in page
    assert "Plan" in _parse(_outer(page)).tables
    assert "Clearance per body (beyond the safety margin)" not in _parse(_outer(page)).tables


# -- in the browser ------------------------------------------------------------------------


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
def visit(browser, run):
    page = browser.new_page(viewport=VIEWPORT)
    v = Visit(page=page, frame=None)

    def route(r):
        url = r.request.url
        if url.startswith(("file://", "data:", "about:", "blob:")):
            r.continue_()
        else:
            v.blocked.append(url)
            r.abort()

    page.route("**/*", route)
    page.on("request", lambda r: v.requests.append(r.url))
    page.on("websocket", lambda ws: v.websockets.append(ws.url))
    page.on("pageerror", lambda e: v.errors.append(f"pageerror: {e}"))
    page.on(
        "console",
        lambda m: v.errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None,
    )
    try:
        page.goto(run.report.as_uri(), wait_until="load")
        v.frame = page.frame_locator("#scene").owner.element_handle().content_frame()
        v.frame.wait_for_function(
            "() => window.viewer && viewer.animator && viewer.animator.duration > 0",
            timeout=30_000,
        )
        yield v
    finally:
        page.close()


#: The world-frame (Drake's z up) bounding box of a scene node's geometry, [lo, hi].
_BOUNDS_JS = """(path) => {
  const root = viewer.scene_tree.object;
  root.updateMatrixWorld(true);
  const inv = root.matrixWorld.clone().invert();
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  viewer.scene_tree.find(path).object.traverse((o) => {
    if (!o.geometry) return;
    o.geometry.computeBoundingBox();
    const box = o.geometry.boundingBox.clone().applyMatrix4(o.matrixWorld).applyMatrix4(inv);
    const a = box.min.toArray(), b = box.max.toArray();
    for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], a[i]); hi[i] = Math.max(hi[i], b[i]); }
  });
  return [lo, hi];
}"""


def _seek(visit: Visit, t: float) -> None:
    visit.frame.evaluate(
        "(t) => { const a = viewer.animator; a.pause(); a.seek(t); a.display_progress(t); "
        "viewer.render(); }",
        t,
    )
    visit.page.wait_for_timeout(300)


def _children(visit: Visit, path: list[str]) -> list[str]:
    return sorted(
        visit.frame.evaluate("(p) => Object.keys(viewer.scene_tree.find(p).children)", path)
    )


def _tool(visit: Visit) -> np.ndarray:
    """The quill frame's origin (the tool tip) in the world, from the three.js scene tree."""
    return np.asarray(
        visit.frame.evaluate(
            "() => viewer.scene_tree.find(['drake', 'visualizer', 'scara3d', 'quill'])"
            ".object.position.toArray()"
        )
    )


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


@pytest.mark.browser
def test_the_report_loads_offline_without_errors(visit):
    visit.page.wait_for_timeout(500)
    schemes = {u.split(":", 1)[0] for u in visit.requests}
    assert schemes <= {"file", "data", "about", "blob"}, visit.requests
    assert visit.blocked == []
    assert visit.websockets == []
    assert visit.errors == []


@pytest.mark.browser
def test_the_scene_holds_the_arms_bodies_and_the_obstacle_prisms(visit, run):
    assert visit.frame.locator("canvas").count() >= 1
    assert _children(visit, ["drake", "visualizer"]) == ["scara3d"]
    arm = _children(visit, ["drake", "visualizer", "scara3d"])
    assert {"base_link", "link1", "link2", "quill"} <= set(arm)
    assert {"obstacles", "margins", "plan", "tip_path", "start", "goal"} <= set(
        _children(visit, ["report"])
    )
    prisms = prisms_of(load_scenario(SCENARIO))
    assert _children(visit, ["report", "obstacles"]) == [f"obstacle{i}" for i in range(len(prisms))]
    for i, prism in enumerate(prisms):
        lo, hi = visit.frame.evaluate(_BOUNDS_JS, ["report", "obstacles", f"obstacle{i}"])
        corners = prism.vertices()
        # The prism stands on the table up to its own height over its plan-view shape.
        np.testing.assert_allclose(lo, [*corners.min(axis=0), 0.0], atol=1e-6)
        np.testing.assert_allclose(hi, [*corners.max(axis=0), prism.height_m], atol=1e-6)
    lo, hi = visit.frame.evaluate(_BOUNDS_JS, ["drake", "visualizer", "scara3d", "base_link"])
    np.testing.assert_allclose([lo[2], hi[2]], [0.0, 0.44], atol=1e-6)  # the base column


@pytest.mark.browser
def test_the_arm_moves_from_the_start_to_the_goal_and_is_drawn(visit, run):
    traj = run.result["trajectory"]
    duration = visit.frame.evaluate("() => viewer.animator.duration")
    assert duration == pytest.approx(traj["duration"], abs=1.0 / 30.0 + 1e-9)
    _seek(visit, 0.0)
    np.testing.assert_allclose(_tool(visit), traj["ee"][0], atol=1e-4)
    first = _scene_pixels(visit, "scene_t0")
    _seek(visit, duration)
    np.testing.assert_allclose(_tool(visit), traj["ee"][-1], atol=1e-4)
    last = _scene_pixels(visit, "scene_tend")
    assert np.abs(first - last).mean() > 1.0, "the arm did not move on screen"
    for node, at_least in (
        (["drake", "visualizer", "scara3d"], 20_000),
        (["report", "obstacles"], 1_000),
        (["report", "margins"], 2_000),
        (["report", "tip_path"], 80),
        (["report", "plan"], 80),
    ):
        assert _drawn_pixels(visit, node) > at_least, f"{'/'.join(node)} is not visible"
    # At either end the arm stands over start or goal: see both half way.
    _seek(visit, duration / 2)
    for node in (["report", "start"], ["report", "goal"]):
        assert _drawn_pixels(visit, node) > 100, f"{'/'.join(node)} is not visible"
    visit.page.screenshot(path=str(SHOTS / "page.png"), full_page=True)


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
    np.testing.assert_allclose(_tool(visit), expected, atol=2e-3)
    assert visit.errors == []
    assert visit.blocked == []


@pytest.mark.browser
def test_a_path_only_report_loads_offline(browser, tmp_path):
    report = tmp_path / "path_only.html"
    assert main(["plan", str(SCENARIO), "--no-optimize", "--html", str(report), "--quiet"]) == 0
    page = browser.new_page(viewport=VIEWPORT)
    errors: list[str] = []
    blocked: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.route(
        "**/*",
        lambda r: (
            r.continue_()
            if r.request.url.startswith(("file://", "data:", "about:", "blob:"))
            else (blocked.append(r.request.url), r.abort())
        ),
    )
    try:
        page.goto(report.as_uri(), wait_until="load")
        frame = page.frame_locator("#scene").owner.element_handle().content_frame()
        frame.wait_for_function(
            "() => window.viewer && viewer.scene_tree.find(['report', 'obstacles'])"
            ".children['obstacle0'] !== undefined"
            " && viewer.scene_tree.find(['drake', 'visualizer', 'scara3d'])"
            ".children['quill'] !== undefined",
            timeout=30_000,
        )
        page.wait_for_timeout(500)
        # The arm stands at the start.
        start = load_scenario(SCENARIO).start
        xyz = frame.evaluate(
            "() => viewer.scene_tree.find(['drake', 'visualizer', 'scara3d', 'quill'])"
            ".object.position.toArray()"
        )
        np.testing.assert_allclose(xyz, start, atol=1e-6)
        assert errors == []
        assert blocked == []
        assert page.locator("img").count() == 1
    finally:
        page.close()
