"""What a part hands the page: the typed content of one report.

Each problem's part (:mod:`.plane`, :mod:`.arm`, :mod:`.cycle`) turns a
:class:`optimization.solve.Solution` into a :class:`ReportContent`: the title, the 3-D scene
(Meshcat's static HTML, recorded by :func:`.scene.record_scene`) with its legend, and the page's
sections of figures and tables. The page builder (:func:`.page.render_page`) lays any of them out
the same way, so the reports differ only in what they show.
"""

from __future__ import annotations

import base64
import io
from dataclasses import dataclass
from typing import Any

__all__ = ["Figure", "ReportContent", "ReportError", "Scene", "Section", "Swatch", "figure"]


class ReportError(ValueError):
    """A solution that cannot be reported: a field with the wrong shape, a missing part..."""


@dataclass(frozen=True)
class Swatch:
    """A legend entry: a colour ``(r, g, b)`` in ``[0, 1]``, its opacity and what it marks."""

    rgb: tuple[float, ...]
    text: str
    alpha: float = 1.0


@dataclass(frozen=True)
class Figure:
    """A figure on the page: its ``alt`` text and the PNG, base64-encoded (ASCII)."""

    alt: str
    png: str


def figure(alt: str, fig: Any) -> Figure:
    """Encode the matplotlib figure ``fig`` as a PNG at 96 dpi for a ``data:`` URL.

    Parameters
    ----------
    alt : str
        The image's ``alt`` text (what the figure shows).
    fig : matplotlib.figure.Figure
        Made with :class:`matplotlib.figure.Figure` directly (no pyplot, no global state).

    Returns
    -------
    Figure
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=96)
    return Figure(alt=alt, png=base64.b64encode(buf.getvalue()).decode("ascii"))


@dataclass(frozen=True)
class Scene:
    """The 3-D view.

    Attributes
    ----------
    html : str
        Meshcat's static page (three.js inlined), shown in an ``<iframe srcdoc>``.
    animated : bool
        Whether the scene holds a recording; the page then adds the play button and the slider.
    legend : tuple of Swatch
        What the view draws, in colour.
    still_note : str
        Shown instead of the controls when the scene is not animated.
    heading : str
        The section's heading.
    """

    html: str
    animated: bool
    legend: tuple[Swatch, ...]
    still_note: str = ""
    heading: str = "3D view"


@dataclass(frozen=True)
class Section:
    """A section of the page: a heading, figures, a note and tables (HTML fragments).

    Attributes
    ----------
    heading : str
    figures : tuple of Figure
    tables : tuple of str
        Tables from :func:`.tables.html_table`; empty strings are left out.
    note : str
        A paragraph after the figures (e.g. why one is missing).
    anchor : str
        When set, the section is a ``<section>`` element with this ``id``, of class ``group``.
    group : str
    """

    heading: str
    figures: tuple[Figure, ...] = ()
    tables: tuple[str, ...] = ()
    note: str = ""
    anchor: str = ""
    group: str = ""


@dataclass(frozen=True)
class ReportContent:
    """One report: its title, a subtitle of short facts, the 3-D scene and the sections after it
    (in page order)."""

    title: str
    subtitle: tuple[str, ...]
    scene: Scene
    sections: tuple[Section, ...]
