"""Drake refinement inside the TPP corridor, toppra timing, certification, result files, reports.

The stage's public API::

    from optimization import optimize, result_document, write_result
    result = optimize(scenario, path_points)            # -> Optimized (raises CertificationError)
    write_result("result.json", result_document(planned, robot=robot, optimized=result))

Importing the package loads numpy, scipy and shapely but neither Drake nor toppra: those are
imported by the functions that need them, on first use.

Modules, in the order data flows: :mod:`~optimization.corridor` (free disks around the path),
:mod:`~optimization.joint_paths` (joint paths through the corridor and along the polyline),
:mod:`~optimization.motion` (continuous motions), :mod:`~optimization.timing` (toppra,
rescaling), :mod:`~optimization.refine` (Drake KTO) with :mod:`~optimization.effort` (vectorised
torque bounds), :mod:`~optimization.certify`, :mod:`~optimization.samples` (the sampled
trajectory and its metrics), :mod:`~optimization.pipeline` (``optimize``),
:mod:`~optimization.outcome` (what it returns), :mod:`~optimization.result` (the result file),
:mod:`~optimization.report` (HTML), :mod:`~optimization.bench` and :mod:`~optimization.cli`.
"""

from optimization.certify import Certificate, certify
from optimization.corridor import Corridor, CorridorStatus, build_corridor
from optimization.errors import CertificationError
from optimization.outcome import Optimized, OptimizeStatus, Route
from optimization.pipeline import optimize
from optimization.refine import Effort
from optimization.result import result_document, write_result
from optimization.samples import SampledTrajectory, trajectory_metrics

__all__ = [
    "Certificate",
    "CertificationError",
    "Corridor",
    "CorridorStatus",
    "Effort",
    "OptimizeStatus",
    "Optimized",
    "Route",
    "SampledTrajectory",
    "build_corridor",
    "certify",
    "optimize",
    "result_document",
    "trajectory_metrics",
    "write_result",
]
