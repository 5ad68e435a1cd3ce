"""The joint limits, bounded on every interval between samples: the same check for every problem.

On an interval ``[t_k, t_k + h]`` each joint moves at most ``V h`` (``V`` the interval's velocity
bound, :mod:`optimization.core.bounds`), so it stays within ``V h / 2`` of the larger (smaller)
of its end values. An interval whose bound leaves the box by more than ``JOINT_TOL`` while its
ends are inside is halved with the rates: a motion that rests on a limit (the quill fully up, a
tool point on the reach circle) needs short intervals there for the bound to clear it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from optimization.core.bounds import Intervals, Samples
from optimization.core.certificate import Finding
from scara import Scara
from tpp.tolerances import JOINT_TOL

__all__ = ["JointBox"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JointBox:
    """Each joint within its limits on every interval between samples (module docstring)."""

    lower: Array
    upper: Array

    @classmethod
    def of(cls, robot: Scara, dof: int) -> JointBox:
        """The robot's joint box: joints 1-2 (``dof = 2``), or with the quill's stroke (3)."""
        if dof == 2:
            return cls(robot.q_lower(), robot.q_upper())
        return cls(np.array([*robot.q_lower(), 0.0]), np.array([*robot.q_upper(), robot.d3_max_m]))

    def sample(self, q: Array) -> dict[str, Array]:
        return {}

    def bound(self, a: Samples, b: Samples, velocity: Array) -> dict[str, Array]:
        reach = 0.5 * velocity * (b.t - a.t)[:, None]
        return {"q_lo": np.minimum(a.q, b.q) - reach, "q_hi": np.maximum(a.q, b.q) + reach}

    def breaks(self, bound: dict[str, Array]) -> NDArray[np.bool_]:
        # A motion that comes to rest on a limit (the quill fully up) needs short intervals
        # there for the bound to clear it.
        low = np.any(bound["q_lo"] < self.lower - JOINT_TOL, axis=1)
        return np.asarray(low | np.any(bound["q_hi"] > self.upper + JOINT_TOL, axis=1))

    def holds(self, s: Samples) -> NDArray[np.bool_]:
        inside = (s.q >= self.lower - JOINT_TOL) & (s.q <= self.upper + JOINT_TOL)
        return np.asarray(np.all(inside, axis=1))

    def findings(self, intervals: Intervals) -> list[Finding]:
        lo, hi = intervals.bounds["q_lo"], intervals.bounds["q_hi"]
        out = []
        for i in range(self.lower.size):
            slack = min(
                float(lo[:, i].min(initial=math.inf)) - self.lower[i],
                self.upper[i] - float(hi[:, i].max(initial=-math.inf)),
            )
            failure = f"joint {i + 1} may leave its limits" if slack < -JOINT_TOL else None
            out.append(Finding("joint_position", f"joint{i + 1}", slack, failure, "joint_slack"))
        return out
