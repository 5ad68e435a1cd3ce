"""What the report tests share: a page read back (its tags, tables and Meshcat's scene), and a
page opened in a real headless Chromium with every request recorded and all but the file blocked.

The browser needs Debian's ``chromium`` (``/usr/bin/chromium``, or ``SCARA_TPP_CHROMIUM``) and the
Python ``playwright`` package (no ``playwright install``: the system browser is used). Missing
either is a failure, not a skip: CI installs both.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import os
import re
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

URL_ATTRIBUTES = {"src", "href", "srcset", "action", "poster", "data", "formaction", "background"}
REMOTE = ("http:", "https:", "ws:", "wss:", "ftp:", "//")
#: An address of something a page would load (Meshcat's script also holds a few plain links in
#: help texts and the XHTML namespace: those are never fetched).
RESOURCE_URL = re.compile(
    r"""(?:https?|wss?)://[^\s"'`<>()]*\.(?:js|mjs|css|json|glb|gltf|png|jpe?g|hdr|ktx2|wasm|bin|obj)\b"""
)
#: A Meshcat command in the static page, base64 msgpack.
COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')
#: msgpack extension code of a Float32Array in Meshcat's protocol.
FLOAT32 = 0x17
#: The URL schemes a report may load: itself and what it holds.
LOCAL = ("file://", "data:", "about:", "blob:")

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
#: Waits for a recorded animation in the scene's frame.
ANIMATED_JS = "() => window.viewer && viewer.animator && viewer.animator.duration > 0"
#: The world-frame (Drake's z up) bounding box of a scene node's geometry, [lo, hi].
BOUNDS_JS = """(path) => {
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


def fmt(x: float) -> str:
    """A number as the report's tables write it."""
    return f"{x:.4g}"


class Tags(HTMLParser):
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
            inner = Tags()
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


def parse(page: str) -> Tags:
    parser = Tags()
    parser.feed(page)
    return parser


def outer(page: str) -> str:
    """The page without the iframe's document (what this toolkit writes around Meshcat's)."""
    return re.sub(r'srcdoc="[^"]*"', 'srcdoc=""', page)


def scene_document(page: str) -> str:
    """The iframe's document, Meshcat's static page."""
    found = re.search(r'srcdoc="([^"]*)"', page)
    assert found is not None
    return html.unescape(found.group(1))


def assert_nothing_remote(page: str) -> None:
    """No tag loads from the network, no style imports anything, no script has a source."""
    tags = parse(page)
    assert sum(t == "iframe" for t, _ in tags.tags) == 1
    for tag, attrs in tags.tags:
        for name, value in attrs.items():
            if name in URL_ATTRIBUTES and value:
                assert not value.strip().lower().startswith(REMOTE), f"<{tag} {name}={value!r}>"
        assert tag != "link", f"external <link> {attrs}"
        if tag == "script":
            assert not attrs.get("src"), f"<script src={attrs['src']!r}>"
    for css in tags.styles:
        assert "@import" not in css
        assert "url(" not in css or "url(data:" in css


def scene_commands(page: str) -> list[dict[str, Any]]:
    """Meshcat's commands in the scene, decoded (Float32Arrays as ``(N,) float32`` arrays)."""
    import msgpack

    def ext(code: int, data: bytes) -> Any:
        if code == FLOAT32:
            return np.frombuffer(data, dtype="<f4")
        return msgpack.ExtType(code, data)

    return [
        msgpack.unpackb(base64.b64decode(b), ext_hook=ext, strict_map_key=False)
        for b in COMMAND.findall(scene_document(page))
    ]


# -- in the browser ------------------------------------------------------------------------


@contextlib.contextmanager
def chromium() -> Iterator[Any]:
    """The system Chromium, headless, through playwright; fails if either is missing."""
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


@dataclass
class Visit:
    """A page opened with every request recorded and everything but the file itself blocked."""

    page: Any
    frame: Any
    shots: Path
    requests: list[str] = field(default_factory=list)
    blocked: list[str] = field(default_factory=list)
    websockets: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


def open_page(browser: Any, path: Path, ready_js: str, *, shots: Path = SHOTS) -> Visit:
    """Open the report at ``path`` and wait until ``ready_js`` holds in the scene's frame.
    Screenshots go to ``shots``; close ``visit.page`` when done."""
    page = browser.new_page(viewport=VIEWPORT)
    visit = Visit(page=page, frame=None, shots=shots)

    def route(r):
        url = r.request.url
        if url.startswith(LOCAL):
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
    try:
        page.goto(path.as_uri(), wait_until="load")
        visit.frame = page.frame_locator("#scene").owner.element_handle().content_frame()
        visit.frame.wait_for_function(ready_js, timeout=30_000)
    except BaseException:
        page.close()
        raise
    return visit


def assert_offline(visit: Visit) -> None:
    """Only the file and what it holds were loaded; no socket, no error."""
    schemes = {u.split(":", 1)[0] for u in visit.requests}
    assert schemes <= {"file", "data", "about", "blob"}, visit.requests
    assert visit.blocked == []
    assert visit.websockets == []
    assert visit.errors == []


def seek(visit: Visit, t: float) -> None:
    """Pause the animation at ``t`` [s] and render."""
    visit.frame.evaluate(
        "(t) => { const a = viewer.animator; a.pause(); a.seek(t); a.display_progress(t); "
        "viewer.render(); }",
        t,
    )
    visit.page.wait_for_timeout(300)


def node_position(visit: Visit, path: list[str]) -> np.ndarray:
    """The position of the scene node at ``path`` in its parent, from the three.js scene tree."""
    return np.asarray(
        visit.frame.evaluate("(p) => viewer.scene_tree.find(p).object.position.toArray()", path)
    )


def children(visit: Visit, path: list[str]) -> list[str]:
    return sorted(
        visit.frame.evaluate("(p) => Object.keys(viewer.scene_tree.find(p).children)", path)
    )


def scene_pixels(visit: Visit, name: str) -> np.ndarray:
    """A screenshot of the 3D view ``(H, W, 3)``, also saved as ``<shots>/<name>.png``."""
    from PIL import Image

    visit.shots.mkdir(parents=True, exist_ok=True)
    png = visit.page.locator("#scene").screenshot(path=str(visit.shots / f"{name}.png"))
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def drawn_pixels(visit: Visit, path: list[str]) -> int:
    """Pixels of the 3D view that change when the scene node at ``path`` is hidden."""
    shown = scene_pixels(visit, "_shown")
    visit.frame.evaluate(
        "(p) => { viewer.set_property(p, 'visible', false); viewer.render(); }", path
    )
    visit.page.wait_for_timeout(200)
    hidden = scene_pixels(visit, "_hidden")
    visit.frame.evaluate(
        "(p) => { viewer.set_property(p, 'visible', true); viewer.render(); }", path
    )
    visit.page.wait_for_timeout(200)
    return int(np.sum(np.abs(shown - hidden).max(axis=-1) > 30))
