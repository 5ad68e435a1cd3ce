"""HTML fragments shared by every part: table cells, tables and legend swatches."""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

import numpy as np

from .content import Swatch

__all__ = ["ITEM_VALUE", "html_table", "legend_html", "table_cell"]

#: The header of a two-column table of named values.
ITEM_VALUE = ("item", "value")


def table_cell(value: Any) -> str:
    """A table cell: booleans as yes/no, integers as they are, floats to 4 digits, None as -."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.4g}"
    return str(value)


def html_table(title: str, rows: Sequence[Sequence[Any]], header: Sequence[str] = ()) -> str:
    """An HTML table with a caption and an optional header row; ``""`` without rows.

    Parameters
    ----------
    title : str
        The caption.
    rows : sequence of sequence
        The cells, formatted by :func:`table_cell` and escaped.
    header : sequence of str
        Column names; none: no header row.
    """
    if not rows:
        return ""
    esc = html.escape
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{esc(table_cell(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    thead = f"<thead><tr>{head}</tr></thead>" if header else ""
    return f"<table><caption>{esc(title)}</caption>{thead}<tbody>{body}</tbody></table>"


def legend_html(swatches: Sequence[Swatch]) -> str:
    """A paragraph of colour swatches, each with its text."""
    items = []
    for s in swatches:
        r, g, b = (round(255 * c) for c in s.rgb[:3])
        items.append(
            f'<span><i style="background: rgba({r},{g},{b},{s.alpha})"></i>'
            f"{html.escape(s.text)}</span>"
        )
    return '<p class="legend">' + "".join(items) + "</p>"
