"""Plan a path for the SCARA's tool point with TPP, TPP* or PRM.

Pipeline: ``Scenario -> FreeSpace -> roadmap -> graph (start and goal joined by free segments)
-> Dijkstra (scipy.sparse.csgraph) -> waypoints``. ``PlanResult.points`` holds, by default, the
shortcut waypoints (``waypoints="shortcut"``: fewest free segments along the roadmap path, then
pulled taut); ``waypoints="paper"`` gives the paper's points (roadmap nodes joined within a
neighbour radius, ~13 points for ~43 cm); ``waypoints="raw"`` the roadmap path itself.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from scara import Scara
from tpp.alternatives import ClassPath, class_paths
from tpp.errors import NoPathError
from tpp.freespace import FreeSpace, free_space
from tpp.geometry import ObstacleField
from tpp.graph import RoadmapGraph, connected_in_free_space
from tpp.homotopy import Holes, Side, Signature, holes_of
from tpp.roadmap import skeleton_roadmap, tpp_roadmap
from tpp.scenario import Scenario
from tpp.waypoints import paper_waypoints, path_length, shortcut, tighten

__all__ = [
    "DEFAULT_ALPHA",
    "Method",
    "PlanResult",
    "PlanStatus",
    "PrmFailedError",
    "Waypoints",
    "plan",
    "plan_path",
]

#: Default TPP relaxation (cells; see :mod:`tpp.roadmap`).
DEFAULT_ALPHA = 4.0
#: PRM defaults: samples and neighbour radius [m] (the notes' baseline).
PRM_SAMPLES = 500
PRM_RADIUS_M = 0.10


class Method(enum.StrEnum):
    TPP = "tpp"
    TPP_STAR = "tpp-star"
    PRM = "prm"


class Waypoints(enum.StrEnum):
    """What ``PlanResult.points`` holds (module docstring)."""

    SHORTCUT = "shortcut"  # fewest free segments along the roadmap path, pulled taut
    PAPER = "paper"  # the paper's points: roadmap nodes joined within a neighbour radius
    RAW = "raw"  # the roadmap path itself


class PlanStatus(enum.StrEnum):
    OK = "ok"
    NO_PATH = "no_path"  # start and goal are not connected in the free space
    PRM_FAILED = "prm_failed"  # connected, but the samples did not connect them


class PrmFailedError(NoPathError):
    """PRM's samples did not connect start and goal (a path may exist)."""


@dataclass(frozen=True)
class PlanResult:
    """A planned path and what produced it.

    Attributes
    ----------
    points : (N, 2) ndarray
        Waypoints [m], first = start, last = goal; the polyline is free (exact geometry).
    length : float
        Polyline length [m].
    raw_points : (M, 2) ndarray
        The graph path before waypoint selection [m].
    roadmap : (rows, cols) ndarray of bool or None
        The grid roadmap (TPP, TPP*); None for PRM.
    prm_nodes : (K, 2) ndarray or None
        PRM samples (start and goal last) [m].
    prm_edges : (E, 2) ndarray of int or None
        PRM edges as node index pairs.
    alternatives : tuple of ClassPath
        With ``alternatives > 1`` or a class constraint: paths in pairwise distinct homotopy
        classes, ``points`` first; otherwise empty.
    holes : Holes or None
        The holes the signatures refer to (set with ``alternatives``).
    """

    status: PlanStatus
    method: Method
    alpha: float | None
    seed: int | None
    waypoints: Waypoints
    points: NDArray[np.float64]
    length: float
    raw_points: NDArray[np.float64]
    compute_time_s: float
    space: FreeSpace = field(repr=False)
    roadmap: NDArray[np.bool_] | None = field(default=None, repr=False)
    prm_nodes: NDArray[np.float64] | None = field(default=None, repr=False)
    prm_edges: NDArray[np.intp] | None = field(default=None, repr=False)
    message: str = ""
    alternatives: tuple[ClassPath, ...] = field(default=(), repr=False)
    prm: tuple[int, float] | None = None  # PRM's samples and neighbour radius [m]
    holes: Holes | None = field(default=None, repr=False)
    constraints: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def signature(self) -> Signature | None:
        """The homotopy class of ``points`` (when alternatives were asked for)."""
        return self.alternatives[0].signature if self.alternatives else None

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.OK

    def parameters(self) -> dict[str, Any]:
        """The ``parameters`` block of the result file."""
        out: dict[str, Any] = {"waypoints": self.waypoints.value}
        if self.method is Method.TPP:
            out["alpha"] = self.alpha
        if self.method is Method.PRM:
            samples, radius = self.prm if self.prm is not None else (PRM_SAMPLES, PRM_RADIUS_M)
            out.update(seed=self.seed, samples=samples, radius_m=radius)
        out.update(self.constraints)
        return out


def prm_path(
    space: FreeSpace,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    rng: np.random.Generator,
    count: int = PRM_SAMPLES,
    radius_m: float = PRM_RADIUS_M,
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.intp]]:
    """PRM on ``space``: ``count`` uniform samples over the grid's extent, the free ones joined
    within ``radius_m`` by free segments, then Dijkstra. Returns the path (None if start and goal
    are apart), the nodes (start and goal last) and the edges."""
    lo = np.asarray(space.grid.origin)
    hi = lo + np.asarray(space.grid.size)
    samples = rng.uniform(lo, hi, size=(count, 2))
    nodes = np.vstack([samples[space.checker.points_free(samples)], start, goal])
    pairs = cKDTree(nodes).query_pairs(radius_m, output_type="ndarray")
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    ok = space.checker.segments_free(nodes[pairs[:, 0]], nodes[pairs[:, 1]])
    edges = pairs[ok]
    n = nodes.shape[0]
    w = np.linalg.norm(nodes[edges[:, 0]] - nodes[edges[:, 1]], axis=1)
    graph = sparse.coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=n - 2, return_predecessors=True)
    if not np.isfinite(dist[n - 1]):
        return None, nodes, edges
    chain = [n - 1]
    while chain[-1] != n - 2:
        chain.append(int(pred[chain[-1]]))
    return nodes[chain[::-1]], nodes, edges


def plan_path(
    scenario: Scenario,
    method: Method | str = Method.TPP,
    *,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    robot: Scara | None = None,
    space: FreeSpace | None = None,
    field: ObstacleField | None = None,
    alternatives: int = 1,
    required: Signature | str | None = None,
    sides: Mapping[str, Side] | None = None,
    prm_samples: int = PRM_SAMPLES,
    prm_radius_m: float = PRM_RADIUS_M,
) -> PlanResult:
    """Plan and return a :class:`PlanResult` whose ``status`` says whether it worked.

    Parameters
    ----------
    scenario : Scenario
    method : {"tpp", "tpp-star", "prm"}
    alpha : float, keyword-only
        TPP relaxation (>= 0); ignored by the other methods.
    seed : int, keyword-only
        PRM's random seed; ignored by the other methods.
    waypoints : Waypoints or its value, keyword-only
        What ``points`` holds (module docstring).
    robot : Scara, optional
    space : FreeSpace, optional
        A precomputed ``free_space(scenario, robot)`` (its time is then not counted).
    alternatives : int, keyword-only
        Up to this many paths in pairwise distinct homotopy classes (:mod:`tpp.alternatives`):
        the default path first, then the others shortest first, each pulled taut in its class.
        1 (default) plans exactly as without it.
    required : Signature or str, keyword-only
        Only paths of this class (as printed, e.g. ``"#0:L,#1:R"``).
    sides : mapping of str to {"left", "right"}, keyword-only
        Only paths that pass each named obstacle (``id``, or ``#index``) on that side.
    prm_samples, prm_radius_m : keyword-only
        PRM's number of samples and neighbour radius [m]; ignored by the other methods.

    Raises
    ------
    ValueError
        Bad ``method``, ``alpha``, ``waypoints``, ``alternatives``, ``required`` or ``sides``.
    """
    method = Method(method)
    if isinstance(alternatives, bool) or not isinstance(alternatives, int) or alternatives < 1:
        raise ValueError(f"alternatives must be an integer >= 1, got {alternatives!r}")
    if waypoints not in tuple(Waypoints):
        choices = ", ".join(w.value for w in Waypoints)
        raise ValueError(f"waypoints must be one of {choices}, got {waypoints!r}")
    waypoints = Waypoints(waypoints)
    if method is Method.TPP and not (alpha >= 0 and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number >= 0, got {alpha!r}")
    t0 = time.perf_counter()
    robot = robot or Scara()
    space = space or free_space(scenario, robot, field=field)
    start = np.asarray(scenario.start, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    roadmap = skeleton = graph = None
    prm_nodes = prm_edges = None
    if method is Method.PRM:
        if prm_samples < 2 or not (prm_radius_m > 0 and math.isfinite(prm_radius_m)):
            raise ValueError(
                f"prm_samples >= 2 and prm_radius_m > 0, got {prm_samples}, {prm_radius_m}"
            )
        rng = np.random.default_rng(seed)
        raw, prm_nodes, prm_edges = prm_path(space, start, goal, rng, prm_samples, prm_radius_m)
    else:
        skeleton = skeleton_roadmap(space)
        roadmap = (
            skeleton if method is Method.TPP_STAR else tpp_roadmap(space, alpha, skeleton=skeleton)
        )
        graph = RoadmapGraph.build(space, roadmap, skeleton, start, goal)
        raw = graph.path()
    common: dict[str, Any] = dict(
        method=method,
        alpha=alpha if method is Method.TPP else None,
        seed=seed if method is Method.PRM else None,
        prm=(prm_samples, prm_radius_m) if method is Method.PRM else None,
        waypoints=waypoints,
        space=space,
        roadmap=roadmap,
        prm_nodes=prm_nodes,
        prm_edges=prm_edges,
    )
    if raw is None:
        if method is Method.PRM and connected_in_free_space(space, start, goal):
            status, msg = (
                PlanStatus.PRM_FAILED,
                (
                    f"prm did not connect start and goal with {prm_samples} samples "
                    f"(radius {prm_radius_m} m, seed {seed}); a path exists"
                ),
            )
        else:
            status, msg = PlanStatus.NO_PATH, "start and goal are not connected in the free space"
        empty = np.zeros((0, 2))
        return PlanResult(
            status=status,
            points=empty,
            length=math.inf,
            raw_points=empty,
            compute_time_s=time.perf_counter() - t0,
            message=msg,
            **common,
        )
    points = _finish(raw, space, waypoints)
    found: tuple[ClassPath, ...] = ()
    if alternatives > 1 or required is not None or sides:
        holes = holes_of(scenario, robot)
        if isinstance(required, str):
            required = holes.parse(required)
        accept = holes.matcher(scenario, required=required, sides=sides)
        found = _in_classes(
            space,
            holes,
            raw,
            points,
            waypoints,
            alternatives,
            accept,
            graph or _tpp_graph(space, alpha, start, goal),
            skeleton,
        )
        common["holes"] = holes
        common["constraints"] = _constraints(alternatives, required, sides)
        if not found:
            return PlanResult(
                status=PlanStatus.NO_PATH,
                points=np.zeros((0, 2)),
                length=math.inf,
                raw_points=np.zeros((0, 2)),
                compute_time_s=time.perf_counter() - t0,
                message="no collision-free path " + _describe(required, sides),
                **common,
            )
        points, raw = found[0].points, found[0].raw_points
    return PlanResult(
        status=PlanStatus.OK,
        points=points,
        length=path_length(points),
        raw_points=raw,
        compute_time_s=time.perf_counter() - t0,
        alternatives=found,
        **common,
    )


def _tpp_graph(
    space: FreeSpace, alpha: float, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> RoadmapGraph:
    """TPP's roadmap graph with ``alpha``: what alternatives of a PRM plan are searched on."""
    skeleton = skeleton_roadmap(space)
    roadmap = tpp_roadmap(space, alpha, skeleton=skeleton)
    return RoadmapGraph.build(space, roadmap, skeleton, start, goal)


def _finish(
    raw: NDArray[np.float64], space: FreeSpace, waypoints: Waypoints
) -> NDArray[np.float64]:
    """The waypoints of a roadmap path (module docstring)."""
    if waypoints is Waypoints.SHORTCUT:
        return tighten(shortcut(raw, space.checker), space.checker)
    if waypoints is Waypoints.PAPER:
        return paper_waypoints(raw, space.checker)
    return raw


def _in_classes(
    space: FreeSpace,
    holes: Holes,
    raw: NDArray[np.float64],
    points: NDArray[np.float64],
    waypoints: Waypoints,
    count: int,
    accept: Callable[[Signature], bool],
    graph: RoadmapGraph,
    skeleton: NDArray[np.bool_] | None,
) -> tuple[ClassPath, ...]:
    """The default path (if accepted), then paths of other accepted classes, shortest first."""
    first = ClassPath(points, path_length(points), holes.signature(points), raw)
    head = [first] if accept(first.signature) else []
    others = class_paths(
        space,
        holes,
        count=count - len(head),
        accept=lambda sig: sig != first.signature and accept(sig),
        taut=waypoints is Waypoints.SHORTCUT,
        graph=graph,
        skeleton=skeleton,
        spare=1,
    )
    if waypoints is Waypoints.PAPER:
        others = [
            ClassPath(p, path_length(p), o.signature, o.raw_points)
            for o in others
            for p in [paper_waypoints(o.raw_points, space.checker)]
        ]
    return tuple([*head, *others][:count])


def _describe(required: Signature | None, sides: Mapping[str, Side] | None) -> str:
    """The class constraints in words, for messages."""
    parts = [f"in class {required}"] if required is not None else []
    parts += [f"passing {k} on the {v}" for k, v in sorted((sides or {}).items())]
    return " and ".join(parts)


def _constraints(
    alternatives: int, required: Signature | None, sides: Mapping[str, Side] | None
) -> dict[str, Any]:
    """The ``parameters`` entries of the class options that were given."""
    out: dict[str, Any] = {}
    if alternatives > 1:
        out["alternatives"] = alternatives
    if required is not None:
        out["class"] = str(required)
    if sides:
        out["pass"] = {k: sides[k] for k in sorted(sides)}
    return out


def plan(
    scenario: Scenario,
    method: Method | str = Method.TPP,
    *,
    alpha: float = DEFAULT_ALPHA,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    robot: Scara | None = None,
    alternatives: int = 1,
    required: Signature | str | None = None,
    sides: Mapping[str, Side] | None = None,
    prm_samples: int = PRM_SAMPLES,
    prm_radius_m: float = PRM_RADIUS_M,
) -> PlanResult:
    """Plan a path (no trajectory optimisation); raise :class:`NoPathError` if there is none.

    The options are :func:`plan_path`'s.

    Raises
    ------
    NoPathError
        Start and goal are not connected (``PrmFailedError`` when only PRM failed).
    ValueError
        Bad ``method``, ``alpha``, ``waypoints`` or class options.
    """
    result = plan_path(
        scenario,
        method,
        alpha=alpha,
        seed=seed,
        waypoints=waypoints,
        robot=robot,
        alternatives=alternatives,
        required=required,
        sides=sides,
        prm_samples=prm_samples,
        prm_radius_m=prm_radius_m,
    )
    if result.status is PlanStatus.PRM_FAILED:
        raise PrmFailedError(result.message)
    if result.status is PlanStatus.NO_PATH:
        raise NoPathError(result.message)
    return result
