"""The SCARA as a Drake ``MultibodyPlant``, and inverse dynamics on top of it.

:func:`load_plant` builds a diagram with the plant and its scene graph; :func:`cached_drake_model`
returns the one shared :class:`DrakeModel` of a robot (plant, context, tool frame, inverse
dynamics) that the optimisation stage reads. Imports pydrake lazily (it takes about a second), so
``import scara`` stays light.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.robot import Scara
from scara.urdf import default_urdf3d_path, default_urdf_path, urdf_text, urdf_text_3d

__all__ = [
    "DrakeInverseDynamics",
    "DrakeModel",
    "ScaraPlant",
    "add_scara",
    "cached_drake_model",
    "load_plant",
]

#: Name of the frame at the tool tip in the URDF.
TOOL_FRAME = "tool"


def add_scara(
    builder: Any, robot: Scara | None = None, *, whole_arm: bool = False
) -> tuple[Any, Any]:
    """Add the SCARA (plant and scene graph) to a ``DiagramBuilder`` and finalize the plant.

    The model comes from ``urdf/scara.urdf`` (``whole_arm``: ``urdf/scara3d.urdf``, the bodies
    with collision geometry and joint 3) for the default robot and from
    :func:`scara.urdf.urdf_text` (:func:`scara.urdf.urdf_text_3d`) otherwise; the base is welded
    to the world at the origin.

    Returns
    -------
    plant : pydrake.multibody.plant.MultibodyPlant
    scene_graph : pydrake.geometry.SceneGraph
    """
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph

    robot = robot or Scara()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    parser = Parser(plant)
    if robot == Scara():
        parser.AddModels(default_urdf3d_path() if whole_arm else default_urdf_path())
    else:
        text = urdf_text_3d(robot) if whole_arm else urdf_text(robot)
        parser.AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    return plant, scene_graph


@dataclass(frozen=True)
class ScaraPlant:
    """A built diagram holding the SCARA plant and its scene graph."""

    robot: Scara
    plant: Any  # MultibodyPlant_[float]
    scene_graph: Any  # SceneGraph_[float]
    diagram: Any  # Diagram_[float]

    @property
    def num_positions(self) -> int:
        """Number of plant positions (theta1, theta2, d3)."""
        return int(self.plant.num_positions())

    def tool_position(self, q: ArrayLike, d3_m: float = 0.0) -> NDArray[np.float64]:
        """Return the tool frame's world position for planar joints ``q`` (2,) [m], shape (3,)."""
        context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(context, _full(q, d3_m))
        pose = self.plant.GetFrameByName(TOOL_FRAME).CalcPoseInWorld(context)
        return np.asarray(pose.translation(), dtype=float)


def load_plant(robot: Scara | None = None) -> ScaraPlant:
    """Build a diagram with the SCARA's ``MultibodyPlant`` and ``SceneGraph``."""
    from pydrake.systems.framework import DiagramBuilder

    robot = robot or Scara()
    builder = DiagramBuilder()
    plant, scene_graph = add_scara(builder, robot)
    return ScaraPlant(robot=robot, plant=plant, scene_graph=scene_graph, diagram=builder.Build())


def _full(q: ArrayLike, d3_m: float = 0.0) -> NDArray[np.float64]:
    q = np.asarray(q, dtype=float)
    return np.array([q[0], q[1], d3_m])


class DrakeInverseDynamics:
    """Joint torques of the planar joints from Drake's ``CalcInverseDynamics``.

    Call with ``q, qd, qdd`` of shape ``(2,)`` or ``(N, 2)``; returns ``tau`` of the same shape
    [N m]. Joint 3 is held at ``d3 = 0`` at rest; its force is not returned. Force elements
    (gravity) are not added: about the vertical axes of joints 1 and 2 gravity has no moment
    (``plant.CalcGravityGeneralizedForces`` is zero there; a test checks it).
    """

    def __init__(self, plant: ScaraPlant | None = None) -> None:
        from pydrake.multibody.tree import MultibodyForces

        self._owner = plant or load_plant()
        self._plant = self._owner.plant
        self._context = self._plant.CreateDefaultContext()
        self._forces = MultibodyForces(self._plant)

    def __call__(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        qdd = np.asarray(qdd, dtype=float)
        single = q.ndim == 1
        q2, qd2, qdd2 = (np.atleast_2d(a) for a in (q, qd, qdd))
        n = q2.shape[0]
        if q2.shape != (n, 2) or qd2.shape != (n, 2) or qdd2.shape != (n, 2):
            raise ValueError(
                f"q, qd, qdd must all have shape (2,) or (N, 2), got {q.shape}, {qd.shape}, "
                f"{qdd.shape}"
            )
        tau = np.empty((n, 2))
        plant, context, forces = self._plant, self._context, self._forces
        zero = np.zeros(1)
        for k in range(n):
            plant.SetPositions(context, np.concatenate([q2[k], zero]))
            plant.SetVelocities(context, np.concatenate([qd2[k], zero]))
            tau[k] = plant.CalcInverseDynamics(context, np.concatenate([qdd2[k], zero]), forces)[:2]
        return tau[0] if single else tau


@dataclass(frozen=True)
class DrakeModel:
    """The SCARA plant, a plant context, the tool frame and Drake inverse dynamics.

    The plant is only read; the inverse-dynamics object owns one mutable context, so a shared
    model must not be used from two threads at once.
    """

    robot: Scara
    plant: Any  # MultibodyPlant_[float]
    context: Any  # Context_[float] of the plant (default positions; read-only use)
    tool_frame: Any  # Frame_[float]
    inverse_dynamics: DrakeInverseDynamics
    tool_height_m: float  # world z of the tool point with d3 = 0 [m]


@functools.lru_cache(maxsize=8)
def cached_drake_model(robot: Scara) -> DrakeModel:
    """Return the shared :class:`DrakeModel` of ``robot`` (built on first use, then cached)."""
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
