"""Drake refinement inside the TPP corridor, toppra timing, certification and reports.

The stage's public API (imported on first use, so ``import optimization`` stays light and never
loads Drake or toppra)::

    from optimization import optimize, certify, build_corridor, trajectory_metrics
    result = optimize(scenario, path_points)       # -> Optimized (raises CertificationError)
    result.trajectory_json(), result.limits_json()  # the result file's blocks

Modules: :mod:`~optimization.corridor` (free disks around the path), :mod:`~optimization.geometric`
(joint paths), :mod:`~optimization.timing` (toppra, rescaling), :mod:`~optimization.refine` (Drake
KTO), :mod:`~optimization.effort` (vectorised torque bounds), :mod:`~optimization.certify`,
:mod:`~optimization.pipeline`, :mod:`~optimization.metrics`, :mod:`~optimization.bench`.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "Certificate",
    "CertificationError",
    "Corridor",
    "CorridorStatus",
    "OptimizeStatus",
    "Optimized",
    "Trajectory",
    "build_corridor",
    "certify",
    "optimize",
    "trajectory_metrics",
]

_WHERE = {
    "CertificationError": "optimization.errors",
    "Certificate": "optimization.certify",
    "certify": "optimization.certify",
    "Corridor": "optimization.corridor",
    "CorridorStatus": "optimization.corridor",
    "build_corridor": "optimization.corridor",
    "OptimizeStatus": "optimization.pipeline",
    "Optimized": "optimization.pipeline",
    "optimize": "optimization.pipeline",
    "Trajectory": "optimization.trajectory",
    "trajectory_metrics": "optimization.metrics",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'optimization' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
