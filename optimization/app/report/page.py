"""The HTML page of every report: head, title, the 3-D view with its controls and legend, and the
sections of figures and tables.

:func:`render_page` lays out a :class:`~.content.ReportContent`, whichever part made it. The
page's CSS and the script of the animation controls are package data files (``static/``),
inlined, so the page needs no network when opened (from ``file://`` too).
"""

from __future__ import annotations

import functools
import html
from importlib import resources

from .content import Figure, ReportContent, Scene, Section
from .tables import legend_html

__all__ = ["render_page", "static_text"]

_CONTROLS = (
    '<div id="controls"><button id="play" type="button">Play</button>'
    '<input id="time" type="range" min="0" max="1" step="0.001" value="0">'
    '<span id="time-label"></span></div>'
)


@functools.cache
def static_text(name: str) -> str:
    """The text of the package data file ``static/<name>``, read once per process."""
    return (resources.files("optimization.app.report") / "static" / name).read_text(
        encoding="utf-8"
    )


def _figure(fig: Figure) -> str:
    return (
        f'<figure><img alt="{html.escape(fig.alt)}" src="data:image/png;base64,{fig.png}"></figure>'
    )


def _scene(scene: Scene) -> str:
    """The iframe with Meshcat's page, the controls (or the still note) and the legend."""
    # In a double-quoted attribute only '&' and '"' must be escaped.
    srcdoc = scene.html.replace("&", "&amp;").replace('"', "&quot;")
    if scene.animated:
        # The script drives Meshcat's animator (``viewer.animator`` in the frame) from the slider.
        controls = f"{_CONTROLS}<script>\n{static_text('controls.js')}</script>"
    else:
        controls = f'<p class="sub">{html.escape(scene.still_note)}</p>'
    return (
        f"<h2>{html.escape(scene.heading)}</h2>\n"
        f'<iframe id="scene" title="3D view" srcdoc="{srcdoc}"></iframe>\n'
        f"{controls}\n{legend_html(scene.legend)}"
    )


def _section(section: Section) -> str:
    parts = [f"<h2>{html.escape(section.heading)}</h2>"]
    if section.figures or section.note:
        body = [_figure(f) for f in section.figures]
        if section.note:
            body.append(f"<p>{html.escape(section.note)}</p>")
        parts.append('<div class="figs">\n' + "\n".join(body) + "\n</div>")
    tables = [t for t in section.tables if t]
    if tables:
        parts.append('<div class="tables">\n' + "\n".join(tables) + "\n</div>")
    text = "\n".join(parts)
    if section.anchor:
        group = html.escape(section.group, quote=True)
        anchor = html.escape(section.anchor, quote=True)
        text = f'<section class="{group}" id="{anchor}">\n{text}\n</section>'
    return text


def render_page(content: ReportContent) -> str:
    """Return the whole page of ``content``, one self-contained HTML document.

    Parameters
    ----------
    content : ReportContent
        What a part made of a solution.

    Returns
    -------
    str
        ``<!DOCTYPE html>`` to ``</html>``: the static CSS inlined in ``<style>``, the scene in
        an ``<iframe srcdoc>`` followed by the animation controls (the static script inlined)
        and the legend, then each section.
    """
    esc = html.escape
    title = esc(content.title)
    sections = "\n".join(_section(s) for s in content.sections)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
{static_text("report.css")}</style>
</head>
<body>
<h1>{title}</h1>
<p class="sub">{esc(" · ".join(content.subtitle))}</p>
{_scene(content.scene)}
{sections}
</body>
</html>
"""
