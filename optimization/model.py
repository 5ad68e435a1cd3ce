"""The Drake model of a robot, built once per robot and reused.

The plant is only read; the inverse-dynamics object owns one mutable context, so a cached model
must not be used from two threads at once.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from scara import Scara

__all__ = ["DrakeModel", "drake_model"]


@dataclass(frozen=True)
class DrakeModel:
    """The SCARA plant, a plant context, the tool frame and Drake inverse dynamics."""

    robot: Scara
    plant: Any  # MultibodyPlant_[float]
    context: Any  # Context_[float] of the plant (default positions; read-only use)
    tool_frame: Any  # Frame_[float]
    inverse_dynamics: Any  # scara.drake_model.DrakeInverseDynamics
    tool_height_m: float  # world z of the tool point with d3 = 0 [m]


@functools.lru_cache(maxsize=8)
def drake_model(robot: Scara) -> DrakeModel:
    """Return the cached :class:`DrakeModel` of ``robot`` (built on first use)."""
    from scara.drake_model import TOOL_FRAME, DrakeInverseDynamics, load_plant

    owner = load_plant(robot)
    plant = owner.plant
    return DrakeModel(
        robot=robot,
        plant=plant,
        context=plant.CreateDefaultContext(),
        tool_frame=plant.GetFrameByName(TOOL_FRAME),
        inverse_dynamics=DrakeInverseDynamics(owner),
        tool_height_m=float(owner.tool_position([0.0, 0.0])[2]),
    )
