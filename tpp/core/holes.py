"""The holes of a scene's plan view, for homotopy classes: the tool point's paths in version 1,
the tool tip's at a traverse height in version 2 (:mod:`tpp.cspace.classes` passes the plan view
of the solids the tip cannot pass over there).

A hole is a connected piece of the obstacle set grown by the safety margin that the free space
surrounds (:mod:`tpp.core.homotopy`, where signatures are defined and computed). Holes are found on
the free region built with shapely (arcs as fine polygons, as in :mod:`tpp.plane.visibility`);
joint-1 limits are not cut out of it, so an obstacle that touches only the unreachable sector
behind a joint limit still counts as a hole (harmless: every path then passes it on the same
side).
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from scara import Scara
from tpp.core.homotopy import Hole, Holes, principal_angle
from tpp.problem.scenario import Circle, Polygon, Rectangle, Scenario, obstacle_name

__all__ = ["QUAD_SEGS", "holes_of"]

Array = NDArray[np.float64]
#: Segments per quarter circle of the grown shapes (their vertices lie on the true arcs).
QUAD_SEGS = 16


def _grown(scenario: Scenario) -> list[tuple[int | None, shapely.Geometry]]:
    """Each obstacle (its index) and the map image (None) grown by the margin, as polygons."""
    m = scenario.safety_margin_m
    out: list[tuple[int | None, shapely.Geometry]] = []
    for i, o in enumerate(scenario.obstacles):
        if isinstance(o, Circle):
            shape = shapely.Point(o.center).buffer(o.radius_m + m, quad_segs=QUAD_SEGS)
        elif isinstance(o, Rectangle | Polygon):
            shape = shapely.Polygon(o.vertices()).buffer(m, quad_segs=QUAD_SEGS)
        out.append((i, shape))
    occ = scenario.occupancy
    if occ is not None and occ.any():
        res, (ox, oy) = scenario.map.resolution_m, scenario.map.origin
        r, c = np.nonzero(occ)
        x0, y0 = ox + c * res, oy + (occ.shape[0] - 1 - r) * res
        pixels = shapely.union_all(shapely.box(x0, y0, x0 + res, y0 + res))
        out.append((None, pixels.buffer(m, quad_segs=QUAD_SEGS)))
    return out


def _inside_point(hole: shapely.Polygon, start: Array, goal: Array) -> tuple[float, float]:
    """A point inside ``hole`` off the straight line through start and goal (where the swept
    angle of the straight line would be ambiguous)."""
    d = goal - start
    norm = float(np.hypot(*d)) or 1.0

    def off_line(p: Array) -> Array:
        return np.asarray(np.abs(d[0] * (p[..., 1] - start[1]) - d[1] * (p[..., 0] - start[0])))

    rep = np.asarray(hole.representative_point().coords[0])
    if off_line(rep) / norm > 1e-7:
        return (float(rep[0]), float(rep[1]))
    x0, y0, x1, y1 = hole.bounds
    xs, ys = np.meshgrid(np.linspace(x0, x1, 17)[1:-1], np.linspace(y0, y1, 17)[1:-1])
    cand = np.stack([xs.ravel(), ys.ravel()], axis=1)
    cand = cand[shapely.contains_xy(hole, cand[:, 0], cand[:, 1])]
    if cand.size == 0:
        return (float(rep[0]), float(rep[1]))
    best = cand[int(np.argmax(off_line(cand)))]
    return (float(best[0]), float(best[1]))


def holes_of(scenario: Scenario, robot: Scara | None = None) -> Holes:
    """Find the holes of the free space that holds the start (module docstring)."""
    robot = robot or Scara()
    ox, oy = scenario.map.origin
    w, h = scenario.map.size
    base = shapely.Point(0.0, 0.0)
    region = shapely.box(ox, oy, ox + w, oy + h).intersection(
        base.buffer(robot.r_max_m, quad_segs=QUAD_SEGS)
    )
    region = region.difference(base.buffer(robot.r_min_m, quad_segs=QUAD_SEGS))
    grown = _grown(scenario)
    if grown:
        region = region.difference(shapely.union_all([g for _, g in grown]))
    start = np.asarray(scenario.start, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    parts = list(shapely.get_parts(region))
    holes: list[Hole] = []
    if parts:
        part = min(parts, key=lambda p: p.distance(shapely.Point(start)))
        for ring in part.interiors:
            inside = shapely.Polygon(ring)
            members = tuple(i for i, g in grown if i is not None and g.intersects(inside))
            has_image = any(i is None and g.intersects(inside) for i, g in grown)
            labels = [obstacle_name(scenario, i) for i in members] + (
                ["image"] if has_image else []
            )
            holes.append(
                Hole(
                    name="+".join(labels) or "hole",
                    obstacles=members,
                    point=_inside_point(inside, start, goal),
                    outline=np.asarray(ring.coords, dtype=float),
                )
            )
    holes.sort(key=lambda hole: (min(hole.obstacles, default=len(grown)), hole.point))
    names: dict[str, int] = {}
    unique = []
    for hole in holes:  # map-image holes share a name; number the repeats
        count = names[hole.name] = names.get(hole.name, 0) + 1
        unique.append(hole if count == 1 else Hole(f"{hole.name}@{count}", *_rest(hole)))
    points = np.array([hole.point for hole in unique], dtype=float).reshape(-1, 2)
    v = np.stack([start - points, goal - points], axis=1)
    return Holes(
        holes=tuple(unique),
        points=points,
        start=start,
        goal=goal,
        base_angles=np.asarray(principal_angle(v[:, 0], v[:, 1]), dtype=float).reshape(-1),
    )


def _rest(hole: Hole) -> tuple[tuple[int, ...], tuple[float, float], Array]:
    return hole.obstacles, hole.point, hole.outline
