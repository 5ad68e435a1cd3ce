"""One self-contained HTML report of a planning result: a 3D Meshcat view and paper-style figures.

:func:`write_report` turns a :class:`ReportData` into a single HTML file that needs no network
when opened (from ``file://`` too): Drake's Meshcat scene with the robot animated along the
trajectory (three.js inlined by ``Meshcat.StaticHtml``, shown in an ``<iframe srcdoc>``), the
map with obstacles, margins, roadmap and paths, the joint profiles against their limits, and a
metrics table. Figures are matplotlib PNGs embedded as base64; no pyplot, no global state.

The input is this module's own :class:`ReportData`, so the report does not depend on the
planner's or the optimiser's types; callers copy their results into it.
"""

from __future__ import annotations

import base64
import contextlib
import gc
import html
import io
import logging
import math
import os
import re
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from scara import Scara, fk, ik_path, mechanical_energy_j
from tpp.geometry import ObstacleField
from tpp.grid import Grid
from tpp.scenario import Scenario

__all__ = [
    "ANIMATION_FPS",
    "ARM_OPACITY",
    "OBSTACLE_HEIGHT_M",
    "PATH_COLORS",
    "ReportData",
    "ReportError",
    "ReportTrajectory",
    "meshcat_scene_html",
    "render_html",
    "workspace_region",
    "write_report",
]

logger = logging.getLogger(__name__)

#: Height of the obstacle solids on the table [m]; paths are drawn just above them.
OBSTACLE_HEIGHT_M = 0.20
#: Opacity of links 1 and 2 in the 3D view (see-through, so the paths under them show).
ARM_OPACITY = 0.6
#: Frame rate of the recorded animation [1/s].
ANIMATION_FPS = 30.0
#: Colours (r, g, b) of the planners' paths, as in the paper's figures.
PATH_COLORS: Mapping[str, tuple[float, float, float]] = {
    "tpp": (0.85, 0.0, 0.85),
    "tpp-star": (0.0, 0.62, 0.0),
    "prm": (0.0, 0.35, 1.0),
}
_OTHER_COLORS = ((0.95, 0.5, 0.0), (0.55, 0.3, 0.1), (0.0, 0.65, 0.7), (0.5, 0.5, 0.0))
_OBSTACLE_RGB = (0.22, 0.24, 0.28)
_MARGIN_RGBA = (0.9, 0.25, 0.2, 0.28)
_CORRIDOR_RGBA = (1.0, 0.8, 0.1, 0.35)
_ROADMAP_RGB = (0.3, 0.3, 0.3)
_WORKSPACE_RGB = (0.15, 0.3, 0.55)
_TRACE_RGB = (0.05, 0.05, 0.05)
_START_RGB = (0.1, 0.85, 0.1)
_GOAL_RGB = (0.9, 0.1, 0.1)
_TABLE_RGB = (0.93, 0.93, 0.9)
_JOINT_RGB = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05))
_LIMIT_KEYS = ("velocity", "acceleration", "jerk", "torque")
# Meshcat's WebXR controller models load from a CDN; only used in a VR session, stripped here.
_CDN_RE = re.compile(r"""https?://cdn\.[^"'`\s]*""")


class ReportError(ValueError):
    """Input that cannot be reported: a field with the wrong shape, a missing key..."""


def _array(name: str, value: ArrayLike, shape: tuple[int | None, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a finite float array of ``shape`` (None: any length), or raise."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ReportError(f"{name} must be a numeric array, got {type(value).__name__}") from exc
    if a.ndim != len(shape) or any(
        s is not None and s != n for s, n in zip(shape, a.shape, strict=True)
    ):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise ReportError(f"{name} must have shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ReportError(
            f"{name} has non-finite values at index {np.argwhere(~np.isfinite(a))[0]}"
        )
    return a


@dataclass(frozen=True)
class ReportTrajectory:
    """A timed joint trajectory sampled at times ``t``.

    Attributes
    ----------
    t : (T,) ndarray
        Sample times, increasing, ``T >= 2`` [s].
    q, qd, qdd, qddd : (T, 2) ndarray
        Joint angles [rad] and their first three derivatives [rad/s, rad/s^2, rad/s^3].
    tau : (T, 2) ndarray
        Joint torques [N m].
    ee : (T, 2) ndarray
        Tool point ``(x, y)`` [m].
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    qddd: NDArray[np.float64]
    tau: NDArray[np.float64]
    ee: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = _array("trajectory.t", self.t, (None,))
        if t.size < 2 or np.any(np.diff(t) <= 0):
            raise ReportError(f"trajectory.t must hold >= 2 increasing times, got {t.size} samples")
        object.__setattr__(self, "t", t)
        for name in ("q", "qd", "qdd", "qddd", "tau", "ee"):
            object.__setattr__(
                self, name, _array(f"trajectory.{name}", getattr(self, name), (t.size, 2))
            )

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.t[-1] - self.t[0])


def _frozen_map(value: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(value))


@dataclass(frozen=True)
class ReportData:
    """Everything a report shows, in SI units.

    Attributes
    ----------
    scenario : Scenario
        The map, the obstacles (true shapes), the safety margin, start and goal.
    robot : Scara
        The arm (geometry, joint and motion limits).
    paths : mapping of str to (N, 2) ndarray
        Planner paths ``(x, y)`` [m] by method name (``"tpp"``, ``"tpp-star"``, ``"prm"``...).
    primary : str
        Key of ``paths`` the trajectory follows; listed and drawn first.
    roadmap : (rows, cols) ndarray of bool or None
        Roadmap cells on ``scenario.map``'s grid. Row 0 is at the *bottom* (smallest y): cell
        ``(r, c)`` has its centre at ``x = origin_x + (c + 0.5) res``,
        ``y = origin_y + (r + 0.5) res`` (map images have row 0 at the top; flip them first).
    corridor : ((K, 2) ndarray, (K,) ndarray) or None
        Corridor disk centres [m] and radii [m].
    trajectory : ReportTrajectory or None
        The timed trajectory, or None for a path-only result.
    limits : mapping or None
        ``{"velocity", "acceleration", "jerk", "torque"}`` -> 2 per-joint bounds (SI), as in the
        result file; None takes the robot's.
    metrics : mapping of str to float, int or str
        The paper's table 2 metrics, energy..., keys with units (``"distance_m"``).
    certificate : mapping of str to float or bool, or None
        Certification margins and verdicts.
    solver : mapping of str to Any
        Solver status and details (``{"status": "ok", "iterations": 42}``).
    timing : mapping of str to float
        Stage times [s].
    title : str or None
        Page title; default from the scenario name and the primary method.
    """

    scenario: Scenario
    robot: Scara
    paths: Mapping[str, NDArray[np.float64]]
    primary: str
    roadmap: NDArray[np.bool_] | None = None
    corridor: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    trajectory: ReportTrajectory | None = None
    limits: Mapping[str, Sequence[float]] | None = None
    metrics: Mapping[str, float | int | str] = field(default_factory=dict)
    certificate: Mapping[str, float | bool] | None = None
    solver: Mapping[str, Any] = field(default_factory=dict)
    timing: Mapping[str, float] = field(default_factory=dict)
    title: str | None = None

    def __post_init__(self) -> None:
        if not self.paths:
            raise ReportError("paths must hold at least one path")
        if self.primary not in self.paths:
            raise ReportError(f"primary {self.primary!r} is not a key of paths {list(self.paths)}")
        paths = {self.primary: self.paths[self.primary]}
        paths.update((k, v) for k, v in self.paths.items() if k != self.primary)
        checked_paths = {k: _array(f"paths[{k!r}]", v, (None, 2)) for k, v in paths.items()}
        for k, v in checked_paths.items():
            if v.shape[0] == 0:
                raise ReportError(f"paths[{k!r}] is empty")
        object.__setattr__(self, "paths", checked_paths)
        if self.roadmap is not None:
            roadmap = np.asarray(self.roadmap)
            if roadmap.dtype != np.bool_ or roadmap.shape != self.scenario.map.shape:
                raise ReportError(
                    f"roadmap must be a bool array of the map's shape {self.scenario.map.shape}, "
                    f"got {roadmap.dtype} {roadmap.shape}"
                )
            object.__setattr__(self, "roadmap", roadmap)
        if self.corridor is not None:
            centers = _array("corridor centers", self.corridor[0], (None, 2))
            radii = _array("corridor radii", self.corridor[1], (centers.shape[0],))
            if np.any(radii <= 0):
                raise ReportError(f"corridor radii must be > 0, got {radii.min()!r}")
            object.__setattr__(self, "corridor", (centers, radii))
        limits = self.limits if self.limits is not None else self.robot.limits_dict()
        checked = {}
        for key in _LIMIT_KEYS:
            if key not in limits:
                raise ReportError(f"limits is missing {key!r}")
            checked[key] = tuple(_array(f"limits[{key!r}]", limits[key], (2,)))
        object.__setattr__(self, "limits", checked)
        for name in ("metrics", "solver", "timing"):
            object.__setattr__(self, name, _frozen_map(getattr(self, name)))
        if self.certificate is not None:
            object.__setattr__(self, "certificate", _frozen_map(self.certificate))

    @classmethod
    def from_result_json(
        cls,
        scenario: Scenario,
        doc: Mapping[str, Any],
        *,
        robot: Scara | None = None,
        other_paths: Mapping[str, ArrayLike] | None = None,
        roadmap: NDArray[np.bool_] | None = None,
        corridor: tuple[ArrayLike, ArrayLike] | None = None,
        certificate: Mapping[str, float | bool] | None = None,
        solver: Mapping[str, Any] | None = None,
        title: str | None = None,
    ) -> ReportData:
        """Build report data from a result file's JSON object (``interface.md``, version 1).

        Parameters
        ----------
        scenario : Scenario
        doc : mapping
            The decoded result file: ``method``, ``path.points``, and when present
            ``trajectory``, ``limits``, ``metrics``, ``timing``, ``status``, ``parameters``.
        robot : Scara or None
            Default ``Scara()``.
        other_paths : mapping of str to (N, 2) array_like, optional
            Further paths to compare with (drawn after the result's own).
        roadmap, corridor, certificate, solver, title
            As the attributes; ``solver`` defaults to the result's status and parameters.

        Raises
        ------
        ReportError
            If a required key is missing or a value has the wrong shape.
        """
        try:
            method = str(doc["method"])
            points = doc["path"]["points"]
        except (KeyError, TypeError) as exc:
            raise ReportError(f"result JSON is missing {exc}") from None
        paths: dict[str, Any] = {method: points}
        paths.update((k, v) for k, v in (other_paths or {}).items() if k != method)
        trajectory = None
        metrics = dict(doc.get("metrics", {}))
        if "trajectory" in doc:
            tj = doc["trajectory"]
            names = ("t", "q", "qd", "qdd", "qddd", "tau", "ee")
            missing = [n for n in names if n not in tj]
            if missing:
                raise ReportError(f"result JSON trajectory is missing {missing}")
            trajectory = ReportTrajectory(**{n: tj[n] for n in names})
            metrics.update((f"trajectory {k}", v) for k, v in tj.get("metrics", {}).items())
        if solver is None:
            solver = {"status": doc.get("status", "?"), **doc.get("parameters", {})}
        return cls(
            scenario=scenario,
            robot=robot or Scara(),
            paths=paths,
            primary=method,
            roadmap=roadmap,
            corridor=None
            if corridor is None
            else (np.asarray(corridor[0]), np.asarray(corridor[1])),
            trajectory=trajectory,
            limits=doc.get("limits"),
            metrics=metrics,
            certificate=certificate,
            solver=solver,
            timing=dict(doc.get("timing", {})),
            title=title,
        )


# --------------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------------


def write_report(data: ReportData, path: str | os.PathLike[str]) -> Path:
    """Write ``data`` as one self-contained HTML file at ``path``, atomically.

    The page is written to a temporary file beside ``path`` and moved over it with
    :func:`os.replace`, so ``path`` either keeps its old content or holds the whole report.

    Parameters
    ----------
    data : ReportData
    path : path-like
        Target file; its directory must exist.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    OSError
        If the directory does not exist or is not writable (nothing is left behind).
    """
    target = Path(path).absolute()
    page = render_html(data)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            out.write(page)
            out.flush()
            os.fsync(out.fileno())  # the data is on disk before the name points at it
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return target


def render_html(data: ReportData) -> str:
    """Return the report page as a string (what :func:`write_report` writes)."""
    scene = meshcat_scene_html(data)
    map_png = _png(_map_figure(data))
    joints_png = _png(_joint_figure(data)) if data.trajectory is not None else None
    return _page(data, scene, map_png, joints_png)


# --------------------------------------------------------------------------------------------
# Geometry shared by the 3D view and the map figure
# --------------------------------------------------------------------------------------------


def _map_box(scenario: Scenario) -> Any:
    ox, oy = scenario.map.origin
    return shapely.box(ox, oy, ox + scenario.map.size[0], oy + scenario.map.size[1])


def workspace_region(robot: Scara, scenario: Scenario) -> Any:
    """Return the reachable workspace clipped to the map rectangle, a shapely geometry.

    The workspace is the forward-kinematics image of the joint box on either elbow branch: for
    each branch the image of the box's boundary encloses the image of the box (the map is
    one-to-one on a branch), so the region is the union of two polygons.
    """
    lo, hi = robot.q_lower(), robot.q_upper()
    parts = []
    for a2, b2 in ((max(lo[1], 0.0), hi[1]), (lo[1], min(hi[1], 0.0))):
        if b2 - a2 <= 1e-9:
            continue
        n1 = max(int(math.degrees(hi[0] - lo[0])), 2)
        n2 = max(int(math.degrees(b2 - a2)), 2)
        t1 = np.linspace(lo[0], hi[0], n1)
        t2 = np.linspace(a2, b2, n2)
        loop = np.concatenate(
            [
                np.stack([t1, np.full(n1, a2)], axis=1),
                np.stack([np.full(n2, hi[0]), t2], axis=1),
                np.stack([t1[::-1], np.full(n1, b2)], axis=1),
                np.stack([np.full(n2, lo[0]), t2[::-1]], axis=1),
            ]
        )
        parts.append(shapely.make_valid(shapely.Polygon(fk(robot, loop))))
    region = shapely.union_all(parts) if parts else shapely.Polygon()
    return shapely.intersection(region, _map_box(scenario))


def _rings(geom: Any) -> list[NDArray[np.float64]]:
    """Closed rings (exteriors and holes) of every polygon in ``geom``, each ``(M, 2)``."""
    rings = []
    for poly in shapely.get_parts(geom):
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            continue
        rings.append(np.asarray(poly.exterior.coords))
        rings.extend(np.asarray(r.coords) for r in poly.interiors)
    return rings


def _polygon_obstacles(field_: ObstacleField) -> list[Any]:
    """Rectangles, polygons and map-image pixel blocks as shapely polygons."""
    polys = [shapely.Polygon(v) for v in field_.shape_vertices]
    if field_.image_polygons is not None:
        polys.extend(shapely.get_parts(field_.image_polygons))
    return polys


def _triangles(geom: Any) -> NDArray[np.float64]:
    """Triangulate a (multi)polygon, holes kept: ``(M, 3, 2)`` corner coordinates."""
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(geom))
    if tris.size == 0:
        return np.zeros((0, 3, 2))
    coords = shapely.get_coordinates(tris).reshape(-1, 4, 2)
    return coords[:, :3, :]


def _flat_mesh(geom: Any, z: float) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """A flat triangle mesh of ``geom`` at height ``z``: vertices ``(3, V)``, faces ``(3, F)``."""
    tri = _triangles(geom)
    v = np.concatenate([tri.reshape(-1, 2), np.full((tri.shape[0] * 3, 1), z)], axis=1)
    faces = np.arange(v.shape[0], dtype=np.int32).reshape(-1, 3)
    return np.asfortranarray(v.T), np.asfortranarray(faces.T)


def _extruded_mesh(
    geom: Any, z0: float, z1: float
) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """A closed prism over ``geom`` from ``z0`` to ``z1``: vertices ``(3, V)``, faces ``(3, F)``.

    Every triangle has its own vertices so that three.js shades the faces flat.
    """
    tri = _triangles(geom)
    caps = [np.concatenate([tri, np.full((*tri.shape[:2], 1), z)], axis=2) for z in (z0, z1)]
    walls = []
    for ring in _rings(geom):
        a, b = ring[:-1], ring[1:]
        za, zb = np.full((a.shape[0], 1), z0), np.full((a.shape[0], 1), z1)
        a0, b0 = np.hstack([a, za]), np.hstack([b, za])
        a1, b1 = np.hstack([a, zb]), np.hstack([b, zb])
        walls.append(np.stack([a0, b0, b1], axis=1))
        walls.append(np.stack([a0, b1, a1], axis=1))
    corners = np.concatenate([*caps, *walls], axis=0) if walls else np.concatenate(caps)
    v = corners.reshape(-1, 3)
    faces = np.arange(v.shape[0], dtype=np.int32).reshape(-1, 3)
    return np.asfortranarray(v.T), np.asfortranarray(faces.T)


def _ribbon(points: NDArray[np.float64], width_m: float) -> Any:
    """A polyline ``(N, 2)`` thickened to ``width_m``; a dot for a single point.

    The line is first simplified to 0.05 mm: a 1 ms trajectory has thousands of collinear-ish
    samples that would make a mesh a hundred times larger for no visible difference.
    """
    geom = shapely.LineString(points) if points.shape[0] > 1 else shapely.Point(points[0])
    return shapely.simplify(geom, 5e-5).buffer(width_m / 2, quad_segs=4)


def _roadmap_points(data: ReportData) -> NDArray[np.float64]:
    """Centres ``(M, 2)`` [m] of the roadmap cells (row 0 at the bottom)."""
    if data.roadmap is None:
        return np.zeros((0, 2))
    return Grid.from_map(data.scenario.map).cell_to_world(np.argwhere(data.roadmap))


def _path_color(name: str, index: int) -> tuple[float, float, float]:
    return PATH_COLORS.get(name.lower(), _OTHER_COLORS[index % len(_OTHER_COLORS)])


def _path_label(name: str) -> str:
    return {"tpp": "TPP", "tpp-star": "TPP*", "prm": "PRM"}.get(name.lower(), name)


def _sample_frames(
    traj: ReportTrajectory, fps: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Animation frame times ``(F,)`` and joint angles ``(F, 2)``, the last at the final pose."""
    t0 = traj.t[0]
    n = math.ceil(traj.duration_s * fps - 1e-9)
    times = np.arange(n + 1) / fps
    ts = np.minimum(t0 + times, traj.t[-1])
    q = np.stack([np.interp(ts, traj.t, traj.q[:, j]) for j in range(2)], axis=1)
    return times, q


# --------------------------------------------------------------------------------------------
# The 3D view
# --------------------------------------------------------------------------------------------


@contextlib.contextmanager
def _quiet_drake() -> Iterator[None]:
    """Silence Drake's INFO line "Meshcat listening for connections at ..."."""
    drake_logger = logging.getLogger("drake")
    level = drake_logger.level
    drake_logger.setLevel(max(level, logging.WARNING))
    try:
        yield
    finally:
        drake_logger.setLevel(level)


def meshcat_scene_html(data: ReportData) -> str:
    """Return Meshcat's static HTML of the scene, the robot animated along the trajectory.

    A fresh ``Meshcat`` server (localhost, a free port) is made for each call and released
    before returning, so repeated reports in one process do not accumulate servers. The page
    references nothing on the network: three.js is inlined by ``StaticHtml`` and the WebXR
    controller CDN address is stripped.
    """
    from pydrake.geometry import Meshcat, MeshcatParams

    with _quiet_drake():
        meshcat = Meshcat(MeshcatParams(host="localhost", port=None))
    try:
        page = _record_scene(meshcat, data)
    finally:
        # The diagram's visualizer shares the server; pydrake's keep-alive links put the two
        # in a reference cycle, which only the cycle collector frees. Collect now, so that the
        # server thread stops and its port is free when this returns.
        del meshcat
        gc.collect()
    return _CDN_RE.sub("", page)


def _record_scene(meshcat: Any, data: ReportData) -> str:
    """Draw the scene, record the robot along the trajectory, return the static HTML."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
    from pydrake.systems.framework import DiagramBuilder

    from scara.drake_model import TOOL_FRAME, add_scara

    builder = DiagramBuilder()
    plant, scene_graph = add_scara(builder, data.robot)
    params = MeshcatVisualizerParams()
    params.publish_period = 1.0 / ANIMATION_FPS
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    # Lower the quill so that the tool tip runs just above the obstacles' tops.
    tool_z0 = plant.GetFrameByName(TOOL_FRAME).CalcPoseInWorld(plant_context).translation()[2]
    d3 = float(np.clip(tool_z0 - OBSTACLE_HEIGHT_M - 0.01, 0.0, data.robot.d3_max_m))
    path_z = max(tool_z0 - d3 - 0.006, OBSTACLE_HEIGHT_M + 0.002)

    _draw_static_scene(meshcat, data, path_z)
    traj = data.trajectory
    if traj is None:
        plant.SetPositions(plant_context, [*_start_pose(data), d3])
        visualizer.ForcedPublish(vis_context)
    else:
        times, q = _sample_frames(traj, ANIMATION_FPS)
        visualizer.StartRecording(False)
        for tk, qk in zip(times, q, strict=True):
            context.SetTime(float(tk))
            plant.SetPositions(plant_context, [qk[0], qk[1], d3])
            visualizer.ForcedPublish(vis_context)
        visualizer.StopRecording()
        visualizer.PublishRecording()
    # See-through arms so that the paths and the tool under them stay visible from above. The
    # property goes on each geometry's own path: on a parent it would be replayed by StaticHtml
    # before the children exist and have no effect.
    inspector = scene_graph.model_inspector()
    for link in ("link1", "link2"):
        body = plant.GetBodyByName(link)
        frame_id = plant.GetBodyFrameIdOrThrow(body.index())
        for geometry_id in inspector.GetGeometries(frame_id, Role.kIllustration):
            name = inspector.GetName(geometry_id).replace("::", "/")
            model = plant.GetModelInstanceName(body.model_instance())
            path = f"/drake/{params.prefix}/{model}/{link}/{name}"
            meshcat.SetProperty(path, "modulated_opacity", ARM_OPACITY)
    return str(meshcat.StaticHtml())


def _start_pose(data: ReportData) -> NDArray[np.float64]:
    """Joint angles at the start of the primary path (elbow branch of the whole path)."""
    try:
        return ik_path(data.robot, data.paths[data.primary])[0]
    except ValueError:
        logger.warning("the primary path is not reachable on one elbow branch; robot drawn at q=0")
        return np.zeros(2)


def _draw_static_scene(meshcat: Any, data: ReportData, path_z: float) -> None:
    """Table, obstacles, margins, workspace, roadmap, corridor, paths, start, goal, camera."""
    from pydrake.geometry import Box, Cylinder, Rgba, Sphere
    from pydrake.perception import PointCloud

    scenario = data.scenario
    margin = scenario.safety_margin_m
    h = OBSTACLE_HEIGHT_M
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)

    def rgba(rgb: Sequence[float], a: float = 1.0) -> Any:
        return Rgba(rgb[0], rgb[1], rgb[2], a)

    # Table under the map and the robot's base.
    map_box = _map_box(scenario)
    x0, y0, x1, y1 = shapely.union(map_box, shapely.Point(0, 0).buffer(0.1)).bounds
    pad = 0.05
    meshcat.SetObject(
        "/report/table", Box(x1 - x0 + 2 * pad, y1 - y0 + 2 * pad, 0.01), rgba(_TABLE_RGB)
    )
    meshcat.SetTransform("/report/table", _at((x0 + x1) / 2, (y0 + y1) / 2, -0.005))

    field_ = ObstacleField.from_scenario(scenario)
    for k, (center, radius) in enumerate(zip(field_.centers, field_.radii, strict=True)):
        meshcat.SetObject(f"/report/obstacles/circle{k}", Cylinder(radius, h), rgba(_OBSTACLE_RGB))
        meshcat.SetTransform(f"/report/obstacles/circle{k}", _at(center[0], center[1], h / 2))
        meshcat.SetObject(
            f"/report/margins/circle{k}",
            Cylinder(radius + margin, 0.9 * h),
            rgba(*_split(_MARGIN_RGBA)),
        )
        meshcat.SetTransform(f"/report/margins/circle{k}", _at(center[0], center[1], 0.45 * h))
    for k, poly in enumerate(_polygon_obstacles(field_)):
        v, f = _extruded_mesh(poly, 0.0, h)
        meshcat.SetTriangleMesh(f"/report/obstacles/polygon{k}", v, f, rgba(_OBSTACLE_RGB))
        v, f = _extruded_mesh(poly.buffer(margin), 0.0, 0.9 * h)
        meshcat.SetTriangleMesh(f"/report/margins/polygon{k}", v, f, rgba(*_split(_MARGIN_RGBA)))

    # Workspace outline on the table and the map rectangle.
    for k, ring in enumerate(_rings(workspace_region(data.robot, scenario))):
        pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.002)])
        meshcat.SetLine(
            f"/report/workspace/ring{k}", np.asfortranarray(pts.T), 2.0, rgba(_WORKSPACE_RGB)
        )
    ring = np.asarray(map_box.exterior.coords)
    pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.001)])
    meshcat.SetLine("/report/workspace/map", np.asfortranarray(pts.T), 1.0, rgba((0.4, 0.4, 0.4)))

    points = _roadmap_points(data)
    if points.shape[0]:
        cloud = PointCloud(points.shape[0])  # xyz only
        cloud.mutable_xyzs()[:] = np.vstack([points.T, np.full(points.shape[0], path_z - 0.002)])
        meshcat.SetObject("/report/roadmap", cloud, 0.008, rgba(_ROADMAP_RGB))

    if data.corridor is not None:
        centers, radii = data.corridor
        disks = shapely.union_all(shapely.buffer(shapely.points(centers), radii))
        v, f = _flat_mesh(disks, path_z - 0.001)
        meshcat.SetTriangleMesh("/report/corridor/area", v, f, rgba(*_split(_CORRIDOR_RGBA)))
        angles = np.linspace(0.0, 2.0 * np.pi, 33)
        circ = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        rims = centers[:, None, :] + radii[:, None, None] * circ[None, :, :]  # (K, 33, 2)
        start = rims[:, :-1].reshape(-1, 2)
        end = rims[:, 1:].reshape(-1, 2)
        zc = np.full((start.shape[0], 1), path_z - 0.0008)
        meshcat.SetLineSegments(
            "/report/corridor/rims",
            np.asfortranarray(np.hstack([start, zc]).T),
            np.asfortranarray(np.hstack([end, zc]).T),
            1.0,
            rgba((0.75, 0.55, 0.0)),
        )

    # Paths as flat ribbons (WebGL draws lines one pixel wide), stacked 0.5 mm apart.
    for k, (name, path) in enumerate(data.paths.items()):
        width = 0.005 if name == data.primary else 0.0035
        v, f = _flat_mesh(_ribbon(path, width), path_z + 0.0005 * (len(data.paths) - k))
        meshcat.SetTriangleMesh(f"/report/paths/{_safe(name)}", v, f, rgba(_path_color(name, k)))
    if data.trajectory is not None:
        v, f = _flat_mesh(
            _ribbon(data.trajectory.ee, 0.002), path_z + 0.0005 * (len(data.paths) + 1)
        )
        meshcat.SetTriangleMesh("/report/executed", v, f, rgba(_TRACE_RGB))

    for name, p, rgb in (("start", scenario.start, _START_RGB), ("goal", scenario.goal, _GOAL_RGB)):
        meshcat.SetObject(f"/report/{name}", Sphere(0.01), rgba(rgb))
        meshcat.SetTransform(f"/report/{name}", _at(p[0], p[1], path_z))

    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    # A narrow field of view from above the front edge: the whole table, little distortion.
    meshcat.SetCamera(type(meshcat).PerspectiveCamera(fov=40.0, aspect=2.0))
    meshcat.SetCameraPose(
        [cx + 0.15 * span, cy - 0.8 * span, 1.5 * span + 0.2], [cx, cy, OBSTACLE_HEIGHT_M / 2]
    )


def _at(x: float, y: float, z: float) -> Any:
    """A pure translation to ``(x, y, z)`` [m]."""
    from pydrake.math import RigidTransform

    p: Any = np.array([x, y, z], dtype=float)
    return RigidTransform(p)


def _split(rgba: tuple[float, float, float, float]) -> tuple[tuple[float, float, float], float]:
    return rgba[:3], rgba[3]


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "_", name)


# --------------------------------------------------------------------------------------------
# Figures (matplotlib, no pyplot)
# --------------------------------------------------------------------------------------------


def _png(fig: Any) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=96)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _map_figure(data: ReportData) -> Any:
    """The map in cm: obstacles, margins, workspace, roadmap, corridor, paths (paper Fig. 7-8)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    cm = 100.0
    scenario = data.scenario
    margin = scenario.safety_margin_m
    fig = Figure(figsize=(7.6, 5.8), layout="constrained")
    ax = fig.add_subplot()
    ox, oy = scenario.map.origin
    sx, sy = scenario.map.size
    ax.set_xlim(ox * cm, (ox + sx) * cm)
    ax.set_ylim(oy * cm, (oy + sy) * cm)
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title(f"Map, margin {margin * cm:.3g} cm")
    ax.grid(True, lw=0.3, alpha=0.5)

    field_ = ObstacleField.from_scenario(scenario)
    margin_style = {"fc": (*_MARGIN_RGBA[:3], 0.25), "ec": _MARGIN_RGBA[:3], "lw": 0.6, "ls": "--"}
    for center, radius in zip(field_.centers, field_.radii, strict=True):
        ax.add_patch(CirclePatch(tuple(center * cm), (radius + margin) * cm, **margin_style))
        ax.add_patch(CirclePatch(tuple(center * cm), radius * cm, fc=_OBSTACLE_RGB, ec="none"))
    for poly in _polygon_obstacles(field_):
        for ring in _rings(poly.buffer(margin)):
            ax.add_patch(PolygonPatch(ring * cm, closed=True, **margin_style))
        for ring in _rings(poly):
            ax.add_patch(PolygonPatch(ring * cm, closed=True, fc=_OBSTACLE_RGB, ec="none"))

    for k, ring in enumerate(_rings(workspace_region(data.robot, scenario))):
        ax.plot(*(ring * cm).T, color=_WORKSPACE_RGB, lw=1.0, label="workspace" if k == 0 else None)
    if data.corridor is not None:
        for k, (center, radius) in enumerate(zip(*data.corridor, strict=True)):
            ax.add_patch(
                CirclePatch(
                    tuple(center * cm),
                    radius * cm,
                    fc=(*_CORRIDOR_RGBA[:3], 0.15),
                    ec=(0.75, 0.55, 0.0),
                    lw=0.4,
                    label="corridor" if k == 0 else None,
                )
            )
    points = _roadmap_points(data)
    if points.shape[0]:
        ax.plot(
            *(points * cm).T, ls="none", marker="s", ms=1.5, color=_ROADMAP_RGB, label="roadmap"
        )
    for k, (name, path) in enumerate(data.paths.items()):
        ax.plot(
            *(path * cm).T,
            color=_path_color(name, k),
            lw=2.0 if name == data.primary else 1.4,
            marker="o",
            ms=2.5,
            label=f"{_path_label(name)} path",
        )
    if data.trajectory is not None:
        ax.plot(
            *(data.trajectory.ee * cm).T, color=_TRACE_RGB, lw=0.8, ls=":", label="executed (tool)"
        )
    ax.plot(
        scenario.start[0] * cm,
        scenario.start[1] * cm,
        "o",
        color=_START_RGB,
        ms=9,
        mec="k",
        label="start",
    )
    ax.plot(
        scenario.goal[0] * cm,
        scenario.goal[1] * cm,
        "o",
        color=_GOAL_RGB,
        ms=9,
        mec="k",
        label="goal",
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    return fig


def _joint_figure(data: ReportData) -> Any:
    """Joint angle, velocity, acceleration, jerk and torque against time (paper Fig. 13-14)."""
    from matplotlib.figure import Figure

    traj = data.trajectory
    assert traj is not None  # the caller checks
    limits = data.limits
    assert limits is not None  # filled in by ReportData
    deg = 180.0 / math.pi
    rows = (
        ("angle [deg]", traj.q * deg, None),
        ("velocity [deg/s]", traj.qd * deg, np.asarray(limits["velocity"]) * deg),
        ("acceleration [deg/s²]", traj.qdd * deg, np.asarray(limits["acceleration"]) * deg),
        ("jerk [deg/s³]", traj.qddd * deg, np.asarray(limits["jerk"]) * deg),
        ("torque [N m]", traj.tau, np.asarray(limits["torque"])),
    )
    fig = Figure(figsize=(7.2, 10.0), layout="constrained")
    axes = fig.subplots(len(rows), 1, sharex=True)
    t = traj.t - traj.t[0]
    for ax, (label, values, bound) in zip(axes, rows, strict=True):
        for j in range(2):
            ax.plot(t, values[:, j], color=_JOINT_RGB[j], lw=1.2, label=f"joint {j + 1}")
            if bound is not None:
                for sign in (1.0, -1.0):
                    ax.axhline(
                        sign * bound[j],
                        color=_JOINT_RGB[j],
                        lw=0.9,
                        ls="--",
                        label=f"limit {j + 1}" if sign > 0 else None,
                    )
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[0].legend(loc="best", fontsize=7, ncols=2)
    axes[1].legend(loc="best", fontsize=7, ncols=2)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(
        f"Joint profiles along the {_path_label(data.primary)} trajectory (dashed: limits)"
    )
    return fig


# --------------------------------------------------------------------------------------------
# The page
# --------------------------------------------------------------------------------------------


def _fmt(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.4g}"
    return str(value)


def _table(title: str, rows: Sequence[Sequence[Any]], header: Sequence[str] = ()) -> str:
    if not rows:
        return ""
    esc = html.escape
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{esc(_fmt(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    thead = f"<thead><tr>{head}</tr></thead>" if header else ""
    return f"<table><caption>{esc(title)}</caption>{thead}<tbody>{body}</tbody></table>"


def _tables(data: ReportData) -> str:
    parts = []
    path_rows = [
        (
            _path_label(name),
            int(p.shape[0]),
            float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) * 100.0,
        )
        for name, p in data.paths.items()
    ]
    parts.append(_table("Paths", path_rows, ("method", "points", "length [cm]")))
    parts.append(
        _table("Metrics (paper table 2, energy)", list(data.metrics.items()), ("metric", "value"))
    )
    traj = data.trajectory
    if traj is not None:
        limits = data.limits
        assert limits is not None
        rows: list[tuple[Any, ...]] = []
        for key, values, unit in (
            ("velocity", traj.qd, "rad/s"),
            ("acceleration", traj.qdd, "rad/s²"),
            ("jerk", traj.qddd, "rad/s³"),
            ("torque", traj.tau, "N m"),
        ):
            for j in range(2):
                peak = float(np.max(np.abs(values[:, j])))
                bound = float(limits[key][j])
                rows.append((f"{key} joint {j + 1} [{unit}]", peak, bound, 100.0 * peak / bound))
        parts.append(
            _table(
                "Trajectory peaks against limits",
                rows,
                ("quantity", "peak |value|", "limit", "% of limit"),
            )
        )
        summary = [
            ("duration [s]", traj.duration_s),
            ("samples", int(traj.t.size)),
            ("energy |tau qd| [J]", mechanical_energy_j(traj.t, traj.tau, traj.qd)),
        ]
        parts.append(_table("Trajectory", summary, ("quantity", "value")))
    if data.certificate is not None:
        parts.append(_table("Certificate", list(data.certificate.items()), ("check", "value")))
    parts.append(_table("Run and solver", list(data.solver.items()), ("item", "value")))
    parts.append(_table("Timing [s]", list(data.timing.items()), ("stage", "time [s]")))
    return "\n".join(p for p in parts if p)


_CSS = """
body { font-family: sans-serif; margin: 0 auto; max-width: 1400px; padding: 0 16px;
       color: #222; background: #fafafa; }
h1 { font-size: 1.4em; margin: 14px 0 4px; }
h2 { font-size: 1.1em; margin: 18px 0 6px; }
.sub { color: #555; margin: 0 0 10px; }
#scene { width: 100%; height: 620px; border: 1px solid #bbb; background: #ddd; display: block; }
#controls { display: flex; gap: 10px; align-items: center; margin: 6px 0; }
#controls input[type=range] { flex: 1; }
.legend span { display: inline-block; margin-right: 14px; font-size: 0.9em; }
.legend i { display: inline-block; width: 14px; height: 10px; margin-right: 4px;
            vertical-align: middle; border: 1px solid #0003; }
.figs { display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
.figs figure { margin: 0; background: #fff; border: 1px solid #ddd; padding: 4px; }
.figs img { display: block; max-width: 100%; }
.tables { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
table { border-collapse: collapse; background: #fff; font-size: 0.9em; }
caption { font-weight: bold; text-align: left; padding: 4px 0; }
td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: left; }
td:nth-child(n+2) { font-variant-numeric: tabular-nums; }
"""

# Drives Meshcat's animator (``viewer.animator`` in the frame) from a slider under the view.
_CONTROLS_JS = """
(function () {
  const frame = document.getElementById('scene');
  const slider = document.getElementById('time');
  const label = document.getElementById('time-label');
  const button = document.getElementById('play');
  function animator() {
    const w = frame.contentWindow;
    return (w && w.viewer && w.viewer.animator) ? w.viewer.animator : null;
  }
  button.addEventListener('click', function () {
    const a = animator();
    if (!a) return;
    if (a.playing) { a.pause(); return; }
    if (a.time >= a.duration - 1e-6) { a.reset(); }
    a.play();
  });
  slider.addEventListener('input', function () {
    const a = animator();
    if (!a) return;
    if (a.playing) a.pause();
    a.seek(parseFloat(slider.value));
    a.display_progress(parseFloat(slider.value));
  });
  setInterval(function () {
    const a = animator();
    if (!a || !a.duration) return;
    slider.max = a.duration;
    if (document.activeElement !== slider) slider.value = a.time;
    label.textContent = Number(a.time).toFixed(2) + ' / ' + a.duration.toFixed(2) + ' s';
    button.textContent = a.playing ? 'Pause' : 'Play';
  }, 100);
})();
"""


def _legend(data: ReportData) -> str:
    def swatch(rgb: Sequence[float], text: str, alpha: float = 1.0) -> str:
        r, g, b = (round(255 * c) for c in rgb[:3])
        return (
            f'<span><i style="background: rgba({r},{g},{b},{alpha})"></i>{html.escape(text)}</span>'
        )

    items = [swatch(_path_color(n, k), f"{_path_label(n)} path") for k, n in enumerate(data.paths)]
    if data.trajectory is not None:
        items.append(swatch(_TRACE_RGB, "executed tool path"))
    items += [
        swatch(_OBSTACLE_RGB, "obstacle"),
        swatch(_MARGIN_RGBA, "safety margin", 0.4),
        swatch(_WORKSPACE_RGB, "reachable workspace"),
        swatch(_START_RGB, "start"),
        swatch(_GOAL_RGB, "goal"),
    ]
    if data.corridor is not None:
        items.append(swatch(_CORRIDOR_RGBA, "corridor", 0.5))
    if data.roadmap is not None:
        items.append(swatch(_ROADMAP_RGB, "roadmap"))
    return '<p class="legend">' + "".join(items) + "</p>"


def _page(data: ReportData, scene: str, map_png: str, joints_png: str | None) -> str:
    esc = html.escape
    name = data.scenario.name or "scenario"
    title = data.title or f"{name}: {_path_label(data.primary)}"
    status = data.solver.get("status")
    sub = [f"method {_path_label(data.primary)}"]
    if status is not None:
        sub.append(f"status {status}")
    if data.trajectory is not None:
        sub.append(f"duration {data.trajectory.duration_s:.3f} s")
    else:
        sub.append("path only (no trajectory)")
    # In a double-quoted attribute only '&' and '"' must be escaped.
    srcdoc = scene.replace("&", "&amp;").replace('"', "&quot;")
    if data.trajectory is not None:
        controls = (
            '<div id="controls"><button id="play" type="button">Play</button>'
            '<input id="time" type="range" min="0" max="1" step="0.001" value="0">'
            '<span id="time-label"></span></div>'
            f"<script>{_CONTROLS_JS}</script>"
        )
    else:
        controls = '<p class="sub">Path-only result: the robot is shown at the start.</p>'
    joints = (
        f'<figure><img alt="joint profiles" src="data:image/png;base64,{joints_png}"></figure>'
        if joints_png is not None
        else "<p>No trajectory: joint profiles are not available for a path-only result.</p>"
    )
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{esc(title)}</title>
<style>{_CSS}</style>
</head>
<body>
<h1>{esc(title)}</h1>
<p class="sub">{esc(" · ".join(sub))}</p>
<h2>3D view</h2>
<iframe id="scene" title="3D view" srcdoc="{srcdoc}"></iframe>
{controls}
{_legend(data)}
<h2>Figures</h2>
<div class="figs">
<figure><img alt="map with obstacles, margins, roadmap and paths"
 src="data:image/png;base64,{map_png}"></figure>
{joints}
</div>
<h2>Metrics</h2>
<div class="tables">
{_tables(data)}
</div>
</body>
</html>
"""
