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

**Accuracy.** Drake 1.51 computes every pairwise distance that involves a cylinder with FCL's
iterative GJK (libccd), which stops early on these shapes (vertical extrusions, parallel faces):
measured on random scenes, 5-10 % of the non-negative pairs come out more than 1e-6 m too large,
by up to 0.12 m (never too small; box-box pairs are exact). The point query
``ComputeSignedDistanceToPoint`` is exact on boxes, cylinders and convex hulls (errors ~1e-15 m),
so :meth:`DrakeScene.refined_distances` corrects the pairwise value with SceneGraph alone: from
the pairwise witness points it alternates projections, ``y = proj_B(x)``, ``x = proj_A(y)``, a
body ``A`` being the union of its geometries (a convex stadium slab or a cylinder: the nearest of
their nearest points) and ``B`` one convex piece of the prism. Both points stay in their sets, so
``|x - y|`` is an upper bound that decreases monotonically, and for disjoint convex sets it
converges to their distance (in one step between parallel faces, geometrically between curved
ones, slower the nearer they touch); it stops when an iteration gains at most ``tol``, the
prism's value being the smallest over its pieces. An iteration costs two point queries
(3-120 us, by how many geometries lie within the threshold, the current distance); on the test
scenes a piece takes 2-6 iterations, at most ~1800 (curved surfaces nearly touching), ~0.35 ms,
and the refined values match the closed form to 1e-10 m. Penetrating pairs are left as
reported. ``tests/scara/test_drake_scene.py`` checks the closed form against the refined values
to 1e-6 m, and independently with a convex program.

pydrake is imported lazily, so ``import scara`` stays light.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.bodies import Prism, PrismKind
from scara.robot import MOVING_BODIES, Scara
from scara.urdf import default_urdf3d_path, urdf_text_3d

__all__ = ["DrakeScene", "Refinement", "prism_shapes"]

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


@dataclass(frozen=True)
class Refinement:
    """Signed distances from :meth:`DrakeScene.refined_distances`, per moving body.

    Each dict is keyed like :meth:`DrakeScene.distances`, with arrays of shape ``(N, M)``.

    Attributes
    ----------
    pairwise : dict
        ``ComputeSignedDistancePairwiseClosestPoints`` (what ``distances`` returns) [m].
    refined : dict
        The same after alternating projections on the selected positive pairs [m].
    iterations : dict
        Iterations taken (the most over the prism's pieces), 0 where not refined.
    converged : dict
        False where some piece hit ``max_iter`` before an iteration gained ``tol`` or less.
    """

    pairwise: dict[str, NDArray[np.float64]]
    refined: dict[str, NDArray[np.float64]]
    iterations: dict[str, NDArray[np.int64]]
    converged: dict[str, NDArray[np.bool_]]


def _project(query: Any, p: NDArray[np.float64], ids: frozenset[Any], bound: float) -> Any:
    """Return the nearest point to ``p`` of the union of geometries ``ids`` (``p`` if inside).

    ``bound`` is an upper bound on the distance (the query's threshold, with a margin); if
    nothing of ``ids`` comes back within it, the query is repeated without a threshold.
    """
    for threshold in (bound * (1 + 1e-9) + 1e-12, np.inf):
        best = None
        for r in query.ComputeSignedDistanceToPoint(p, threshold):
            if r.id_G in ids and (best is None or r.distance < best.distance):
                best = r
        if best is not None:
            if best.distance <= 0.0:
                return p
            return p - best.distance * np.asarray(best.grad_W, dtype=float)
    raise RuntimeError("a point query found none of the geometries")  # pragma: no cover


def _alternate(
    query: Any,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    body: frozenset[Any],
    piece: frozenset[Any],
    tol: float,
    max_iter: int,
) -> tuple[float, int, bool]:
    """Alternating projections between a body (``x`` in it) and a piece (``y`` in it).

    Returns
    -------
    distance : float
        ``|x - y|`` at the end: an upper bound on the distance, never above the start's [m].
    iterations : int
    converged : bool
        Whether an iteration gained ``tol`` or less within ``max_iter`` iterations.
    """
    dist = float(np.linalg.norm(x - y))
    for k in range(1, max_iter + 1):
        y1 = _project(query, x, piece, dist)
        x1 = _project(query, y1, body, float(np.linalg.norm(x - y1)))
        new = float(np.linalg.norm(x1 - y1))
        if new >= dist - tol:
            return min(new, dist), k, True
        x, y, dist = x1, y1, new
    return dist, max_iter, False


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
        #: Which prism each obstacle geometry (a convex piece) belongs to.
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

        #: Each moving body's collision geometries, and which body (its index) owns each.
        self._geometries: list[frozenset[Any]] = []
        self._body_index: dict[Any, int] = {}
        for j, name in enumerate(MOVING_BODIES):
            ids = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name))
            self._geometries.append(frozenset(ids))
            self._body_index.update(dict.fromkeys(ids, j))
        robot_ids = list(self._body_index)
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
        single = np.ndim(q) == 1
        out = self.refined_distances(q, pairs={}).pairwise
        return {name: d[0] if single else d for name, d in out.items()}

    def refined_distances(
        self,
        q: ArrayLike,
        pairs: Mapping[str, ArrayLike] | None = None,
        reference: Mapping[str, ArrayLike] | None = None,
        atol: float = 1e-6,
        tol: float = 1e-12,
        max_iter: int = 100_000,
    ) -> Refinement:
        """Return the pairwise distances and their refinement by alternating projections.

        Parameters
        ----------
        q : (N, 3) or (3,) array_like
            ``[theta1, theta2, d3]`` [rad, rad, m].
        pairs : mapping or None
            Boolean ``(N, M)`` masks by body name: the (configuration, prism) pairs to refine
            (a missing body: none). Default: every pair. Only positive pairs are refined.
        reference : mapping or None
            ``(N, M)`` distances by body name (say a closed form to cross-check): refine only
            the selected pairs whose pairwise value is more than ``atol`` above the reference's,
            which saves the work where they already agree (a missing body: none).
        atol : float
            See ``reference`` [m].
        tol : float
            Stop once an iteration lowers the distance by ``tol`` or less [m].
        max_iter : int
            Iterations allowed per prism piece.

        Returns
        -------
        Refinement
            Arrays of shape ``(N, M)`` (``(1, M)`` for a single ``q``); see the module's
            "Accuracy" paragraph for the method.
        """
        arr = np.asarray(q, dtype=float)
        q2 = np.atleast_2d(arr)
        if q2.ndim != 2 or q2.shape[1] != 3:
            raise ValueError(f"q must have shape (3,) or (N, 3), got {arr.shape}")
        n, m = q2.shape[0], len(self.prisms)
        shape = (len(MOVING_BODIES), n, m)
        # Refine where the pairwise distance exceeds limit (+inf: not selected).
        limit = np.zeros(shape)
        if pairs is not None:
            limit[:] = np.inf
            for j, name in enumerate(MOVING_BODIES):
                if name in pairs:
                    chosen = np.broadcast_to(np.asarray(pairs[name], dtype=bool), (n, m))
                    limit[j][chosen] = 0.0
        if reference is not None:
            for j, name in enumerate(MOVING_BODIES):
                ref = np.asarray(reference.get(name, np.inf), dtype=float)
                limit[j] = np.maximum(limit[j], np.broadcast_to(ref, (n, m)) + atol)
        out = np.full(shape, np.inf)
        refined = out.copy()
        iterations = np.zeros(shape, dtype=np.int64)
        converged = np.ones(shape, dtype=bool)
        port = self.scene_graph.get_query_output_port()
        body_index, prism_of = self._body_index, self._prism_of
        for k in range(n):
            self.plant.SetPositions(self._plant_context, q2[k])
            query = port.Eval(self._sg_context)
            # Per (body, piece), the pair of smallest distance and whether the piece is its A.
            best: dict[tuple[int, Any], tuple[float, Any, bool]] = {}
            for pair in query.ComputeSignedDistancePairwiseClosestPoints(np.inf):
                a, b, dist = pair.id_A, pair.id_B, pair.distance
                body = body_index.get(a)
                flip = body is None
                key = (body_index[b], a) if body is None else (body, b)
                old = best.get(key)
                if old is None or dist < old[0]:
                    best[key] = (dist, pair, flip)
            row = out[:, k]
            for (j, b), (dist, _, _) in best.items():
                i = prism_of[b]
                row[j, i] = min(row[j, i], dist)
            refined[:, k] = row
            for (j, b), (_, pair, flip) in best.items():
                i = prism_of[b]
                if row[j, i] <= limit[j, k, i]:
                    continue
                x = query.GetPoseInWorld(pair.id_A).multiply(pair.p_ACa)
                y = query.GetPoseInWorld(pair.id_B).multiply(pair.p_BCb)
                if flip:
                    x, y = y, x
                ids = self._geometries[j]
                d, it, ok = _alternate(query, x, y, ids, frozenset([b]), tol, max_iter)
                refined[j, k, i] = min(refined[j, k, i], d)  # each d is below its piece's pair
                iterations[j, k, i] = max(iterations[j, k, i], it)
                converged[j, k, i] &= ok
        index = {name: j for j, name in enumerate(MOVING_BODIES)}
        return Refinement(
            pairwise={name: out[j] for name, j in index.items()},
            refined={name: refined[j] for name, j in index.items()},
            iterations={name: iterations[j] for name, j in index.items()},
            converged={name: converged[j] for name, j in index.items()},
        )

    def clearance(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Return each moving body's signed distance to the nearest prism (``+inf``: none)."""
        return {name: np.min(d, axis=-1, initial=np.inf) for name, d in self.distances(q).items()}
