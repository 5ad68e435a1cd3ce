"""The planning server's worker process (:mod:`optimization.app.serve`): Drake, the robot and
the planners loaded once, then one scenario planned per call, every error a status."""

from __future__ import annotations

import json
import logging
import math
import time
from typing import Any

__all__ = ["plan_text", "ready", "replan_text", "timed_plan_text", "timed_replan_text", "warm"]

_ROBOT: Any = None


def warm() -> None:
    """The worker's start: Drake, the robot and the planners loaded once."""
    global _ROBOT
    import optimization.arm.pipeline
    import optimization.plane.pipeline  # noqa: F401
    from scara import Scara
    from scara.drake_model import cached_drake_model

    _ROBOT = Scara()
    cached_drake_model(_ROBOT)


def ready() -> bool:
    return _ROBOT is not None


def plan_text(text: str, optimize: bool = True) -> tuple[int, str, float, dict[str, Any] | None]:
    """Status, message, duration (without ``optimize``: the path's length) and result document
    of one scenario given as JSON text."""
    from optimization import solve
    from optimization.errors import CertificationError
    from optimization.result import result_document
    from scara import Scara
    from tpp.errors import NoPathError, ScenarioError
    from tpp.load import parse_scenario

    robot = _ROBOT or Scara()
    try:
        obj = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        return 2, f"ScenarioJson: not JSON ({getattr(exc, 'msg', exc)})", math.nan, None
    try:
        scenario = parse_scenario(obj, robot=robot)
        if scenario.map_image is not None:
            return 2, "map_image: not available to the server (give the obstacles)", math.nan, None
        if not optimize and getattr(scenario, "cycle", None) is not None:
            return 2, "PlanPath: a cycle is planned and timed leg by leg (use Plan)", math.nan, None
        solution = solve(scenario, "tpp", robot=robot, optimize_motion=optimize)
        doc = result_document(solution, robot=robot)
    except ScenarioError as exc:
        return 2, " ".join(str(exc).split()), math.nan, None
    except NoPathError as exc:
        why = str(exc)
        return 3, f"no path {why}" if why.startswith("from ") else f"no path: {why}", math.nan, None
    except CertificationError as exc:
        return 1, f"no certified trajectory: {' '.join(str(exc).split())}", math.nan, None
    except Exception as exc:  # nothing a client sends stops the server
        logging.getLogger(__name__).exception("plan failed")
        return 1, f"internal error: {type(exc).__name__}: {exc}", math.nan, None
    if not optimize:
        return 0, "path", float(doc["path"]["length"]), doc
    duration = doc["cycle_time_s"] if "legs" in doc else doc["trajectory"]["duration"]
    return 0, "certified", float(duration), doc


def timed_plan_text(
    text: str, optimize: bool = True
) -> tuple[tuple[int, str, float, dict[str, Any] | None], float]:
    """:func:`plan_text` and its wall time in the worker [s] (the server's ``LastPlanS``)."""
    t0 = time.perf_counter()
    out = plan_text(text, optimize)
    return out, time.perf_counter() - t0


def replan_text(
    doc: dict[str, Any], text: str, at_s: float
) -> tuple[int, str, str, dict[str, Any] | None]:
    """Status, message, outcome and result document of replanning the motion of result ``doc``
    in the cell given as JSON text from ``at_s`` (:func:`optimization.replan.replan`, the
    default commit): status 0 with a motion, 1 unavoidable (the message says when, the body
    and the obstacle) or not certified, 2 bad input."""
    from optimization.errors import CertificationError
    from optimization.replan import Outcome, replan
    from optimization.replan.document import replan_document
    from scara import Scara
    from tpp.errors import ScenarioError
    from tpp.load import parse_scenario

    robot = _ROBOT or Scara()
    if not (isinstance(at_s, float) and math.isfinite(at_s)):
        return 2, f"AtS: must be a finite number, got {at_s!r}", "", None
    try:
        obj = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        return 2, f"ScenarioJson: not JSON ({getattr(exc, 'msg', exc)})", "", None
    try:
        scenario = parse_scenario(obj, robot=robot)
        if scenario.map_image is not None:
            return 2, "map_image: not available to the server (give the obstacles)", "", None
        answer = replan(doc, scenario, at_s, robot=robot)
        if answer.outcome is Outcome.UNAVOIDABLE:
            return 1, f"unavoidable: {answer.collision}", answer.outcome.value, None
        new = replan_document(answer, doc)
    except ScenarioError as exc:
        return 2, " ".join(str(exc).split()), "", None
    except CertificationError as exc:
        return 1, f"no certified trajectory: {' '.join(str(exc).split())}", "", None
    except Exception as exc:  # nothing a client sends stops the server
        logging.getLogger(__name__).exception("replan failed")
        return 1, f"internal error: {type(exc).__name__}: {exc}", "", None
    return 0, answer.reason, answer.outcome.value, new


def timed_replan_text(
    doc: dict[str, Any], text: str, at_s: float
) -> tuple[tuple[int, str, str, dict[str, Any] | None], float]:
    """:func:`replan_text` and its wall time in the worker [s]."""
    t0 = time.perf_counter()
    out = replan_text(doc, text, at_s)
    return out, time.perf_counter() - t0
