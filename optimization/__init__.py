"""From a planned path to a certified, smooth, torque-feasible trajectory, for every problem: the
tool point in the plane (version 1), the whole arm in 3-D (version 2) and pick-and-place cycles.

The public API::

    from optimization import result_document, solve, write_result
    solution = solve(scenario)                    # plan and optimise any scenario, cycles too
    write_result("result.json", result_document(solution))

    outcome = optimize(scenario, planned)          # a tpp plan -> Outcome (CertificationError)

    from optimization.replan import replan          # a motion under way in a changed cell
    answer = replan(result_doc, new_scenario, at_s)

Importing the package loads numpy, scipy and shapely but neither Drake nor toppra: those are
imported by the functions that need them, on first use.

Subpackages, in the order data flows: :mod:`optimization.core` (the trajectory core for any
number of joints: limits, paths and motions, toppra timing and rescaling, the KTO program, the
bounds between samples, the certificate, the outcome), :mod:`optimization.plane` (the tool
point's corridor, refinement, checks and pipeline), :mod:`optimization.arm` (the whole arm's
blend, boxes, refinement, checks and pipeline), :mod:`optimization.cycle` (pick-and-place legs,
arches, thermal check, set-points), :mod:`optimization.solve` (one entry for every problem),
:mod:`optimization.result` (one result builder, a part per problem),
:mod:`optimization.export` (a result read back for a controller), :mod:`optimization.replan`
(a motion under way replanned in a changed cell); on top,
:mod:`optimization.app` (the command line, the benchmarks, the HTML reports), which no other
module imports.
"""

from optimization.arm.checks import arm_certificate
from optimization.arm.pipeline import optimize_arm
from optimization.core.certificate import Certificate, certify
from optimization.core.corridor import CorridorStatus
from optimization.core.limits import JointLimits
from optimization.core.outcome import Outcome, Route, Status
from optimization.core.samples import SampledTrajectory, trajectory_metrics
from optimization.cycle.plan import CycleResult, plan_cycle
from optimization.errors import CertificationError
from optimization.plane.checks import plane_certificate
from optimization.plane.corridor import DiskCorridor, build_corridor
from optimization.plane.refine import Effort
from optimization.result import dumps_result, result_document, write_result
from optimization.solve import Objective, Solution, optimize, solve

__all__ = [
    "Certificate",
    "CertificationError",
    "CorridorStatus",
    "CycleResult",
    "DiskCorridor",
    "Effort",
    "JointLimits",
    "Objective",
    "Outcome",
    "Route",
    "SampledTrajectory",
    "Solution",
    "Status",
    "arm_certificate",
    "build_corridor",
    "certify",
    "dumps_result",
    "optimize",
    "optimize_arm",
    "plan_cycle",
    "plane_certificate",
    "result_document",
    "solve",
    "trajectory_metrics",
    "write_result",
]
