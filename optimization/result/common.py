"""What every result file shares: its text and its writer, and the blocks written the same way
in every version."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from optimization.core.motion import Motion
from optimization.core.outcome import SolverInfo
from tpp.problem.files import write_atomic

__all__ = ["dumps_result", "finite_or_none", "knots_json", "solver_json", "write_result"]


def finite_or_none(x: float) -> float | None:
    """``x`` as a float, or None when it is not finite (JSON has no NaN or Infinity)."""
    return float(x) if math.isfinite(x) else None


def solver_json(solver: SolverInfo, *, attempts: bool) -> dict[str, Any]:
    """The ``optimization.solver`` block: name, status, (attempts,) control points, order, and
    what the last attempt's corridor held."""
    out: dict[str, Any] = {"name": solver.name, "status": solver.status}
    if attempts:
        out["attempts"] = solver.attempts
    out.update(control_points=solver.num_control_points, order=solver.order)
    out.update(solver.extra)
    return out


def knots_json(motion: Motion) -> dict[str, Any]:
    """The ``trajectory.knots`` block: the motion's state (``t``, ``q``, ``qd``, ``qdd``) at its
    breakpoints inside ``(0, duration)``, the times where a derivative up to the jerk may jump.
    With the samples, they let a reader rebuild the motion between samples (the quintic through
    each neighbouring pair: ``scara-tpp export``) without smoothing a jump away."""
    duration = motion.duration_s
    t = np.unique(np.asarray(motion.breakpoints_s(), dtype=float))
    t = t[(t > 0.0) & (t < duration)]
    if t.size:
        t = t[np.concatenate([[True], np.diff(t) > 1e-12])]
    q, qd, qdd, _ = motion.evaluate(t) if t.size else (np.zeros((0, 0)),) * 4
    return {"t": t.tolist(), "q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist()}


def dumps_result(doc: Mapping[str, Any]) -> str:
    """Return the text of a result file: JSON, one space indent, no NaN or Infinity.

    Raises
    ------
    ValueError
        If the document holds a non-finite number (never written).
    """
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def write_result(path: str | os.PathLike[str], doc: Mapping[str, Any]) -> Path:
    """Write a result document of any version to ``path`` atomically
    (:func:`tpp.problem.files.write_atomic`).

    Returns
    -------
    Path
        The absolute path written.
    """
    return write_atomic(path, dumps_result(doc))
