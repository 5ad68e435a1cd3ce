"""The cell as it is now: the certificate of a motion in it, and where a motion first meets it.

:class:`Cell` wraps a version-1 or version-2 scenario (the new one) with the robot and the
limits of the motion being executed. :meth:`Cell.certify` is the toolkit's certificate of a
planned motion (:func:`~optimization.plane.checks.plane_certificate`,
:func:`~optimization.arm.checks.arm_certificate`) for a motion that may start moving: its ends
are where it starts and where it ends, and only the end must be at rest. :meth:`Cell.collision`
names the first sampled time a body (the tool point, version 1) comes inside the safety margin
of an obstacle, and which: what an ``unavoidable`` answer reports.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from optimization.arm.checks import arm_certificate
from optimization.core.certificate import Certificate, certify
from optimization.core.joint_box import JointBox
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion, sample_times
from optimization.plane.checks import plane_certificate
from scara import Scara
from scara.bodies import MOVING_BODIES, body_distances
from scara.kinematics import fk, tip_points
from tpp.cspace.checker import prisms_of
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.shapes import Circle, obstacle_name
from tpp.tolerances import GEOMETRIC_TOL_M

__all__ = ["Cell", "Collision"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Collision:
    """Where a motion first meets the cell: ``t_s`` on the executed motion's clock, the moving
    ``body`` (``tool`` for version 1) and the ``obstacle`` (its id or ``#index``)."""

    t_s: float
    body: str
    obstacle: str

    def __str__(self) -> str:
        return f"{self.body} meets {self.obstacle} at t = {self.t_s:.3f} s"


@dataclass(frozen=True)
class Cell:
    """A scenario (version 1 or 2) with the robot and the limits of the motion in it."""

    scenario: Scenario | Scenario3D
    robot: Scara
    limits: JointLimits
    #: A cycle leg's vertical depart and approach (the depart: what is left of it where the
    #: motions certified start), and its end station's point: the approach is checked on a
    #: motion that ends there.
    keep_m: tuple[float, float] | None = None
    station_m: tuple[float, float, float] | None = None

    @property
    def dof(self) -> int:
        return 2 if isinstance(self.scenario, Scenario) else 3

    @functools.cached_property
    def _field(self) -> ObstacleField:
        assert isinstance(self.scenario, Scenario)
        return ObstacleField.from_scenario(self.scenario)

    @functools.cached_property
    def prisms(self) -> tuple[Any, ...]:
        assert isinstance(self.scenario, Scenario3D)
        return prisms_of(self.scenario)

    def point(self, q: Array) -> Any:
        """The scenario point of configuration ``q``: the tool point (x, y), or the tip
        (x, y, z)."""
        if self.dof == 2:
            return tuple(float(v) for v in fk(self.robot, q))
        return tuple(float(v) for v in tip_points(self.robot, q[None, :])[0])

    def from_rest_at(self, q: Array) -> Scenario | Scenario3D:
        """The scenario of a motion from rest at ``q`` (its elbow branch) to the goal."""
        elbow = 1 if q[1] >= 0 else -1
        if isinstance(self.scenario, Scenario):
            return dataclasses.replace(self.scenario, start=self.point(q), start_elbow=elbow)
        return dataclasses.replace(self.scenario, start=self.point(q), start_elbow=elbow)

    def certify(self, motion: Motion, *, rest: tuple[bool, bool] = (False, True)) -> Certificate:
        """The certificate of ``motion`` in the cell, its ends where it starts and ends."""
        q, *_ = motion.evaluate(np.array([0.0, motion.duration_s]))
        if isinstance(self.scenario, Scenario):
            ends = dataclasses.replace(self.scenario, start=self.point(q[0]), goal=self.point(q[1]))
            return plane_certificate(motion, ends, robot=self.robot, field=self._field, rest=rest)
        return arm_certificate(
            motion,
            self.scenario,
            robot=self.robot,
            limits=self.limits,
            start=q[0],
            goal=q[1],
            prisms=self.prisms,
            keep_m=self._keep(q[1]),
            rest=rest,
        )

    def _keep(self, end: Array) -> tuple[float, float] | None:
        if self.keep_m is None or self.station_m is None:
            return self.keep_m
        at_station = np.allclose(self.point(end), self.station_m, rtol=0.0, atol=1e-6)
        return (self.keep_m[0], self.keep_m[1] if at_station else 0.0)

    def rates(self, motion: Motion) -> Certificate:
        """The certificate's rates and joint box alone (no geometry): a quick screen."""
        return certify(
            motion,
            self.robot,
            self.limits,
            interval_parts=[JointBox.of(self.robot, self.dof)],
            rest=(False, False),
        )

    def collision(
        self, motion: Motion, offset_s: float, *, dt_s: float = 1e-3, closest: bool = False
    ) -> Collision | None:
        """The first sample (every ``dt_s``) where ``motion`` is inside the safety margin; times
        on the clock ``offset_s + t``. None when no sample is; with ``closest``, the sample
        nearest to an obstacle then."""
        t = sample_times(motion.duration_s, dt_s)
        q = motion.evaluate(t)[0]
        margin = self.scenario.safety_margin_m - GEOMETRIC_TOL_M
        if closest:
            margin = math.inf
        if isinstance(self.scenario, Scenario):
            if self._field.empty:
                return None
            p = fk(self.robot, q)
            d = self._field.distance(p)
            hit = np.nonzero(d < margin)[0]
            if not hit.size:
                return None
            k = int(np.argmin(d)) if closest else int(hit[0])
            return Collision(offset_s + float(t[k]), "tool", _nearest_shape(self.scenario, p[k]))
        if not self.prisms:
            return None
        dist = body_distances(self.robot, q, list(self.prisms))
        first: tuple[int, str, int] | None = None
        nearest = math.inf
        for body in MOVING_BODIES:
            near = dist[body].min(axis=1, initial=math.inf)
            if closest:
                k = int(np.argmin(near))
                if near[k] < nearest:
                    nearest, first = float(near[k]), (k, body, int(np.argmin(dist[body][k])))
                continue
            hit = np.nonzero(near < margin)[0]
            if hit.size and (first is None or hit[0] < first[0]):
                first = (int(hit[0]), body, int(np.argmin(dist[body][hit[0]])))
        if first is None:
            return None
        k, body, j = first
        return Collision(offset_s + float(t[k]), body, self.prisms[j].name)


def _nearest_shape(scenario: Scenario, p: Array) -> str:
    """The name of the obstacle nearest to point ``p`` (``map_image`` for the image's pixels)."""
    best, name = math.inf, "map_image"
    point = shapely.Point(float(p[0]), float(p[1]))
    for i, o in enumerate(scenario.obstacles):
        if isinstance(o, Circle):
            d = max(math.hypot(p[0] - o.center[0], p[1] - o.center[1]) - o.radius_m, 0.0)
        else:
            d = float(shapely.Polygon(o.vertices()).distance(point))
        if d < best:
            best, name = d, obstacle_name(scenario, i)
    if scenario.occupancy is not None and best > scenario.safety_margin_m:
        return "map_image"
    return name
