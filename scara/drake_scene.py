"""The version-2 arm among prism obstacles in Drake's SceneGraph: an independent distance oracle.

:class:`DrakeScene` loads ``urdf/scara3d.urdf`` (:func:`scara.urdf.urdf_text_3d`) into a
``MultibodyPlant`` with its ``SceneGraph``, registers each :class:`~scara.bodies.Prism` as
anchored collision geometry of the world, and answers signed-distance queries through the scene
graph's ``QueryObject`` (``ComputeSignedDistancePairwiseClosestPoints``), one configuration at a
time. It exists to cross-check the closed form of :mod:`scara.bodies`, and for whoever wants
Drake's own geometry (witness points, visualisation).

Obstacle shapes: a circle is a ``Cylinder``, a rectangle a ``Box`` turned about z, a polygon one
``Convex`` per convex piece (:attr:`Prism.convex_pieces`: the polygon itself when convex, else a
triangulation), built from its vertices at z = 0 and z = height (``Convex(points, label)``, whose
hull Drake computes). Collision filters leave only the pairs (moving body, obstacle): robot-robot,
obstacle-obstacle and base-column-obstacle pairs are excluded (the base column against the
obstacles is a static check, :func:`scara.bodies.check_base_clear`).

Drake counts every direction when it reports a penetration, the downward one through the table
included, and for a link (a box and two cylinders) it reports the deepest penetration of any one
of them, so its negative values can differ from :mod:`scara.bodies` (see there); non-negative
distances are the same quantity.

**Accuracy.** Drake 1.51 computes every distance that involves a cylinder with FCL's iterative
GJK (libccd), which stops early on these shapes (vertical extrusions, parallel faces): measured
on random scenes, 5-10 % of the non-negative pairs come out more than 1e-6 m too large, by up to
0.12 m (never too small; box-box pairs are exact). Plan and certify with :mod:`scara.bodies`;
``tests/scara/test_drake_scene.py`` settles each disagreement with a convex program.

pydrake is imported lazily, so ``import scara`` stays light.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.bodies import Prism, PrismKind
from scara.robot import MOVING_BODIES, Scara
from scara.urdf import default_urdf3d_path, urdf_text_3d

__all__ = ["DrakeScene", "prism_shapes"]

#: Colour of the obstacles' visual geometry (RGBA).
_OBSTACLE_RGBA = np.array([0.55, 0.35, 0.3, 1.0])


def _pose(angle_rad: float, x: float, y: float, z: float) -> Any:
    """``RigidTransform`` turned by ``angle_rad`` about z, at ``(x, y, z)``."""
    from pydrake.math import RigidTransform, RotationMatrix

    p: Any = np.array([x, y, z], dtype=float)  # pydrake's stubs spell the array type oddly
    return RigidTransform(RotationMatrix.MakeZRotation(angle_rad), p)


def prism_shapes(prism: Prism) -> list[tuple[Any, Any]]:
    """Return the Drake shapes of a prism with their poses in the world, ``[(X_WG, shape)]``.

    Returns
    -------
    list of (pydrake.math.RigidTransform, pydrake.geometry.Shape)
        One ``Cylinder`` or ``Box``, or one ``Convex`` per convex piece of a polygon.
    """
    from pydrake.geometry import Box, Convex, Cylinder

    h = prism.height_m
    cx, cy = prism.center_m
    if prism.kind is PrismKind.CIRCLE:
        return [(_pose(0.0, cx, cy, h / 2), Cylinder(prism.radius_m, h))]
    if prism.kind is PrismKind.RECTANGLE:
        w, d = prism.size_m
        pose = _pose(prism.angle_rad, cx, cy, h / 2)
        return [(pose, Box(w, d, h))]
    out = []
    for k, piece in enumerate(prism.convex_pieces):
        centre = piece.mean(axis=0)
        local = piece - centre  # hull about its own origin: better conditioned
        n = local.shape[0]
        points = np.zeros((3, 2 * n))
        points[:2, :n] = local.T
        points[:2, n:] = local.T
        points[2, n:] = h
        label = f"{prism.name or 'polygon'}_{k}"
        out.append((_pose(0.0, centre[0], centre[1], 0.0), Convex(points, label)))
    return out


class DrakeScene:
    """The version-2 SCARA and prism obstacles in a Drake diagram, for distance queries.

    Parameters
    ----------
    prisms : sequence of Prism
        The obstacles, registered in this order (``distances`` has one column per prism).
    robot : Scara or None
        The arm (default ``Scara()``, read from the packaged ``scara3d.urdf``; otherwise from
        :func:`scara.urdf.urdf_text_3d`).

    Notes
    -----
    The object owns one mutable diagram context: do not share it between threads.
    """

    def __init__(self, prisms: Sequence[Prism], robot: Scara | None = None) -> None:
        from pydrake.geometry import (
            CollisionFilterDeclaration,
            GeometrySet,
            ProximityProperties,
        )
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        from pydrake.systems.framework import DiagramBuilder

        self.robot = robot or Scara()
        self.prisms = tuple(prisms)
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        parser = Parser(plant)
        if self.robot == Scara():
            parser.AddModels(default_urdf3d_path())
        else:
            parser.AddModelsFromString(urdf_text_3d(self.robot), "urdf")
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
        #: Which prism each obstacle geometry belongs to.
        self._prism_of: dict[Any, int] = {}
        world = plant.world_body()
        for i, prism in enumerate(self.prisms):
            for k, (pose, shape) in enumerate(prism_shapes(prism)):
                name = f"prism{i}_{k}"
                gid = plant.RegisterCollisionGeometry(
                    world, pose, shape, name, ProximityProperties()
                )
                plant.RegisterVisualGeometry(world, pose, shape, name, _OBSTACLE_RGBA)
                self._prism_of[gid] = i
        plant.Finalize()

        #: Which moving body each robot collision geometry belongs to.
        self._body_of: dict[Any, str] = {}
        for name in MOVING_BODIES:
            for gid in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name)):
                self._body_of[gid] = name
        robot_ids = list(self._body_of)
        base_ids = list(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("base_link")))
        robot_set = GeometrySet(robot_ids + base_ids)
        obstacle_set = GeometrySet(list(self._prism_of))
        declaration = (
            CollisionFilterDeclaration()
            .ExcludeWithin(robot_set)
            .ExcludeWithin(obstacle_set)
            .ExcludeBetween(GeometrySet(base_ids), obstacle_set)
        )
        scene_graph.collision_filter_manager().Apply(declaration)

        self.plant = plant
        self.scene_graph = scene_graph
        self.diagram = builder.Build()
        self._context = self.diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyContextFromRoot(self._context)

    def tool_position(self, q: ArrayLike) -> NDArray[np.float64]:
        """Return the ``tool`` frame's world position for ``q = [theta1, theta2, d3]``, (3,)."""
        self.plant.SetPositions(self._plant_context, np.asarray(q, dtype=float))
        frame = self.plant.GetFrameByName("tool")
        return np.asarray(frame.CalcPoseInWorld(self._plant_context).translation(), dtype=float)

    def distances(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Return Drake's signed distance between each moving body and each prism.

        Parameters
        ----------
        q : (N, 3) or (3,) array_like
            ``[theta1, theta2, d3]`` [rad, rad, m].

        Returns
        -------
        dict
            ``{"link1": D, "link2": D, "quill": D}``, ``D`` of shape ``(N, M)`` (``(M,)`` for a
            single ``q``) [m]: per body and prism, the smallest signed distance over the body's
            collision geometries and the prism's pieces.
        """
        arr = np.asarray(q, dtype=float)
        single = arr.ndim == 1
        q2 = np.atleast_2d(arr)
        if q2.ndim != 2 or q2.shape[1] != 3:
            raise ValueError(f"q must have shape (3,) or (N, 3), got {arr.shape}")
        n, m = q2.shape[0], len(self.prisms)
        index = {name: j for j, name in enumerate(MOVING_BODIES)}
        out = np.full((len(MOVING_BODIES), n, m), np.inf)
        port = self.scene_graph.get_query_output_port()
        body_of, prism_of = self._body_of, self._prism_of
        for k in range(n):
            self.plant.SetPositions(self._plant_context, q2[k])
            query = port.Eval(self._sg_context)
            for pair in query.ComputeSignedDistancePairwiseClosestPoints(np.inf):
                a, b = pair.id_A, pair.id_B
                if a in prism_of:
                    a, b = b, a
                j, i = index[body_of[a]], prism_of[b]
                out[j, k, i] = min(out[j, k, i], pair.distance)
        return {name: out[j, 0] if single else out[j] for name, j in index.items()}

    def clearance(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Return each moving body's signed distance to the nearest prism (``+inf``: none)."""
        return {name: np.min(d, axis=-1, initial=np.inf) for name, d in self.distances(q).items()}
