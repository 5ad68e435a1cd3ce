"""The one entry point of the reports: a solution in, one self-contained HTML page out.

:func:`render_html` picks the problem's part by the scenario's type (a cycle first: a
:class:`~tpp.problem.cycle.CycleScenario` is a :class:`~tpp.problem.scenario3d.Scenario3D`), lets
it make the page's content and lays it out with the one page builder
(:func:`.page.render_page`); :func:`write_report` writes the page atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

from optimization.solve import Solution
from scara import Scara
from tpp.problem.cycle import CycleScenario
from tpp.problem.files import write_atomic
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D

from .arm import arm_content
from .content import ReportContent, ReportError
from .cycle import cycle_content
from .page import render_page
from .plane import plane_content

__all__ = ["render_html", "report_content", "write_report"]


def report_content(solution: Solution, *, robot: Scara | None = None) -> ReportContent:
    """The content of ``solution``'s report, made by its problem's part.

    Raises
    ------
    ReportError
        If the scenario is of no known problem, or the solution lacks what its part shows.
    """
    robot = robot or Scara()
    scenario = solution.scenario
    if isinstance(scenario, CycleScenario):
        return cycle_content(solution, robot)
    if isinstance(scenario, Scenario3D):
        return arm_content(solution, robot)
    if isinstance(scenario, Scenario):
        return plane_content(solution, robot)
    raise ReportError(f"scenario: no report for a {type(scenario).__name__}")


def render_html(solution: Solution, *, robot: Scara | None = None) -> str:
    """Return the report page of ``solution`` as a string (what :func:`write_report` writes).

    Parameters
    ----------
    solution : Solution
        What :func:`optimization.solve` returned: a plan of the tool point (version 1), of the
        whole arm (version 2), or a pick-and-place cycle; with its certified motion, or a
        path-only result (``outcome`` None).
    robot : Scara or None, keyword-only
        The arm the solution was made for; default ``Scara()``.

    Raises
    ------
    ReportError
        As :func:`report_content`.
    """
    return render_page(report_content(solution, robot=robot))


def write_report(
    solution: Solution, path: str | os.PathLike[str], *, robot: Scara | None = None
) -> Path:
    """Write the report of ``solution`` as one self-contained HTML file at ``path``, atomically.

    The page needs no network when opened (from ``file://`` too). It is written with
    :func:`tpp.problem.files.write_atomic`: to a temporary file beside ``path``, then moved over
    it with :func:`os.replace`, so ``path`` either keeps its old content or holds the whole
    report.

    Parameters
    ----------
    solution : Solution
    path : path-like
        Target file; its directory must exist.
    robot : Scara or None, keyword-only
        Default ``Scara()``.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    ReportError
        As :func:`report_content` (nothing is written).
    OSError
        If the directory does not exist or is not writable (nothing is left behind).
    """
    return write_atomic(path, render_html(solution, robot=robot))
