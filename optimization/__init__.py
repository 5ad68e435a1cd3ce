"""Drake refinement inside the TPP corridor, toppra timing, certification, result files, reports.

The stage's public API::

    from optimization import optimize, result_document, write_result
    result = optimize(scenario, path_points)            # -> Outcome (raises CertificationError)
    write_result("result.json", result_document(planned, robot=robot, optimized=result))

Importing the package loads numpy, scipy and shapely but neither Drake nor toppra: those are
imported by the functions that need them, on first use.

Modules, in the order data flows: :mod:`~optimization.plane.corridor` (free disks around the path),
:mod:`~optimization.plane.joint_paths` (joint paths through the corridor and along the polyline),
:mod:`~optimization.core.motion` (continuous motions), :mod:`~optimization.core.timing` (toppra,
rescaling), :mod:`~optimization.plane.refine` (Drake KTO) with :mod:`~optimization.core.effort` (vectorised
torque bounds), :mod:`~optimization.plane.certify`, :mod:`~optimization.core.samples` (the sampled
trajectory and its metrics), :mod:`~optimization.plane.pipeline` (``optimize``),
:mod:`~optimization.plane.outcome` (what it returns), :mod:`~optimization.result.plane` (the result file),
:mod:`~optimization.app.report` (HTML), :mod:`~optimization.app.bench` and :mod:`~optimization.app.cli`.
"""

from optimization.arm.checks import arm_certificate
from optimization.core.certificate import Certificate, certify
from optimization.core.corridor import CorridorStatus
from optimization.core.outcome import Outcome, Route, Status
from optimization.core.samples import SampledTrajectory, trajectory_metrics
from optimization.errors import CertificationError
from optimization.plane.checks import plane_certificate
from optimization.plane.corridor import DiskCorridor, build_corridor
from optimization.plane.pipeline import optimize
from optimization.plane.refine import Effort
from optimization.result import result_document, write_result

__all__ = [
    "Certificate",
    "CertificationError",
    "CorridorStatus",
    "DiskCorridor",
    "Effort",
    "Outcome",
    "Route",
    "SampledTrajectory",
    "Status",
    "arm_certificate",
    "build_corridor",
    "certify",
    "optimize",
    "plane_certificate",
    "result_document",
    "trajectory_metrics",
    "write_result",
]
