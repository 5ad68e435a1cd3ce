"""One replanning call for every problem (:func:`replan`): a motion of the tool point or of the
whole arm (:func:`optimization.replan.search.replan_motion`), or a pick-and-place cycle
(:func:`optimization.replan.cycle.replan_cycle`)."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from optimization.export.source import Source
from optimization.replan.cycle import cycle_replanned, replan_cycle
from optimization.replan.search import (
    DEFAULT_COMMIT_S,
    Replanned,
    check_result,
    read_motion,
    replan_motion,
)
from scara import Scara
from tpp.problem.cycle import CycleScenario
from tpp.problem.scene import Scene

__all__ = ["replan"]


def replan(
    result: Mapping[str, Any] | Source,
    scenario: Scene,
    at_s: float,
    *,
    commit_s: float = DEFAULT_COMMIT_S,
    robot: Scara | None = None,
) -> Replanned:
    """Replan the motion of ``result`` (a decoded result file, or a read :class:`Source`; a
    cycle's must be the document) in the cell ``scenario`` from time ``at_s`` with ``commit_s``
    of the old motion kept (:mod:`optimization.replan.search`; a cycle:
    :mod:`optimization.replan.cycle`).

    Raises
    ------
    ScenarioError
        The result does not belong to ``scenario`` (version, start, goal, stations, robot),
        ``at_s`` is outside the motion, ``commit_s`` is negative, or the result file is not one.
    """
    if not isinstance(scenario, CycleScenario):
        return replan_motion(result, scenario, at_s, commit_s=commit_s, robot=robot)
    t0 = time.perf_counter()
    robot, doc, source = read_motion(result, robot, commit_s)
    check_result(source, doc, scenario, at_s)
    found, junction, _ = replan_cycle(source, doc, scenario, at_s, commit_s, robot)
    return cycle_replanned(found, source, scenario, at_s, junction, t0)
