"""``index.html``: one self-contained page with the run's facts, tables and figures.

The figures are embedded as ``data:`` URIs and the style is inline: the page needs no network
and no other file, also when opened from ``file://``.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping, Sequence
from typing import Any

from optimization.app.bench.tables import Table

__all__ = ["index_html"]

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 12px; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: right; }
th:first-child, td:first-child { text-align: left; }
thead { background: #f3f3f3; }
figure { margin: 1.5em 0; } img { max-width: 100%; }
ul.notes { font-size: 12px; color: #555; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; }
"""


def index_html(
    *,
    facts: Mapping[str, Any],
    tables: Sequence[Table],
    figures: Mapping[str, bytes],
    captions: Mapping[str, str],
) -> str:
    """The page: a facts block (command, machine, wall time, skipped peers), tables, figures.

    Parameters
    ----------
    facts : mapping
        Shown as JSON at the top (``summary.json``'s run block).
    tables : sequence of Table
    figures : mapping of str to bytes
        PNG bytes by file name, in display order.
    captions : mapping of str to str
        Caption by file name.
    """
    esc = html.escape
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>scara-tpp benchmark</title>",
        f"<style>{_STYLE}</style></head><body>",
        "<h1>scara-tpp benchmark</h1>",
        f"<pre>{esc(json.dumps(facts, indent=2))}</pre>",
    ]
    parts += [t.html() for t in tables]
    for name, png in figures.items():
        data = base64.b64encode(png).decode("ascii")
        caption = esc(captions.get(name, name))
        parts.append(
            f"<figure><img alt='{caption}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{caption} ({esc(name)})</figcaption></figure>"
        )
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
