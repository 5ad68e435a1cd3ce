"""The SCARA robot: parameters, kinematics, dynamics, energy and its Drake model.

``scara`` knows nothing of planning. The Drake model lives in :mod:`scara.drake_model` and is
imported on demand.
"""

from scara.dynamics import (
    J_PER_KWH,
    coriolis_matrix,
    inverse_dynamics,
    mass_matrix,
    mechanical_energy_j,
    mechanical_power_w,
    paper_torques,
)
from scara.kinematics import fk, ik, ik_path, jacobian, jacobian_dot, reachable, tip_points
from scara.robot import Scara, ScaraError, UnreachableError

__all__ = [
    "J_PER_KWH",
    "Scara",
    "ScaraError",
    "UnreachableError",
    "coriolis_matrix",
    "fk",
    "ik",
    "ik_path",
    "inverse_dynamics",
    "jacobian",
    "jacobian_dot",
    "mass_matrix",
    "mechanical_energy_j",
    "mechanical_power_w",
    "paper_torques",
    "reachable",
    "tip_points",
]
