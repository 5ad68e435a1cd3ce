"""A replanner kept warm for a motion under way: the result read once, and the quick answer
when a change leaves the motion alone.

:class:`Replanner` holds what replanning a motion needs before any change is known: the result
file read back (the motion rebuilt from its samples and knots, its limits, its cell). When a
new cell differs from the old one only in its obstacles (the same map, margin, image, start,
goal, payload), the rest of the motion was certified against every obstacle the new cell kept,
so only the obstacles added or moved can stop it: :meth:`Replanner.replan` first bounds the
clearance of the rest of the motion (from ``at``) to those alone, sampled every millisecond,
with the most any point of a body (the tool point, version 1) can move between two samples at
the joints' speed limits subtracted; at least the safety margin everywhere is ``unchanged`` at
once. Anything else goes to :func:`optimization.replan.replan` (cycles always).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from optimization.export.source import Source, read_result
from optimization.replan.entry import replan
from optimization.replan.motions import Window
from optimization.replan.search import DEFAULT_COMMIT_S, Outcome, Replanned, check_result
from scara import Scara
from scara.bodies import MOVING_BODIES, body_distances, lipschitz_bounds
from scara.kinematics import fk
from tpp.cspace.checker import prisms_of
from tpp.load import parse_scenario
from tpp.plane.geometry import ObstacleField
from tpp.problem.cycle import CycleScenario
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.scene import Scene

__all__ = ["Replanner"]

#: The quick check's sampling step [s].
QUICK_DT_S = 1e-3


@dataclass(frozen=True)
class Replanner:
    """A motion under way, ready to be replanned (module docstring)."""

    doc: Mapping[str, Any]
    source: Source
    scenario: Scene
    robot: Scara

    @classmethod
    def of(cls, doc: Mapping[str, Any], *, robot: Scara | None = None) -> Replanner:
        """Read result ``doc`` once (a :class:`~tpp.errors.ScenarioError` when it is none)."""
        robot = robot or Scara()
        source = read_result(doc, robot=robot)
        return cls(doc, source, parse_scenario(doc["scenario"], robot=robot), robot)

    def replan(
        self, scenario: Scene, at_s: float, *, commit_s: float = DEFAULT_COMMIT_S
    ) -> Replanned:
        """:func:`optimization.replan.replan` of this motion, answered at once when the
        obstacles added or moved leave the rest of it clear (module docstring)."""
        t0 = time.perf_counter()
        if not isinstance(scenario, CycleScenario) and math.isfinite(commit_s) and commit_s >= 0:
            clear = self.quick_clearance(scenario, at_s)
            if clear is not None and clear >= 0.0:
                piece = self.source.pieces[0]
                return Replanned(
                    Outcome.UNCHANGED,
                    at_s,
                    min(at_s + commit_s, piece.duration_s),
                    piece.reference,
                    None,
                    scenario,
                    None,
                    True,
                    "the rest of the motion clears the obstacles added or moved by "
                    f"{clear:.4g} m beyond the margin (the others are the old certificate's)",
                    time.perf_counter() - t0,
                    old=self.source,
                )
        return replan(self.doc, scenario, at_s, commit_s=commit_s, robot=self.robot)

    def quick_clearance(self, scenario: Scene, at_s: float) -> float | None:
        """The quick check's bound of the clearance of the rest of the motion (from ``at_s``)
        to the obstacles added or moved, beyond the margin [m] (>= 0: ``unchanged``); None when
        the cells differ in more than their obstacles. Raises what :func:`replan` raises on a
        cell that does not belong to the motion."""
        piece = check_result(self.source, self.doc, scenario, at_s)
        added = self._added(scenario)
        if added is None:
            return None
        return self._clearance(scenario, added, Window(piece.reference, at_s, piece.duration_s))

    def _added(self, scenario: Scene) -> tuple[Any, ...] | None:
        """The obstacles of ``scenario`` the old cell does not have, when nothing else differs
        (None otherwise)."""
        old = self.scenario
        if type(scenario) is not type(old) or isinstance(scenario, CycleScenario):
            return None
        same = dataclasses.replace(scenario, obstacles=old.obstacles, name=old.name)
        if same != old or (scenario.occupancy is None) != (old.occupancy is None):
            return None
        if old.occupancy is not None and not np.array_equal(
            np.asarray(scenario.occupancy), old.occupancy
        ):
            return None
        return tuple(o for o in scenario.obstacles if o not in old.obstacles)

    def _clearance(self, scenario: Scene, added: tuple[Any, ...], rest: Window) -> float:
        """The smallest clearance of the rest of the motion to ``added`` beyond the margin,
        less what a point moves between two samples at the speed limits [m] (inf: none)."""
        if not added:
            return math.inf
        only = dataclasses.replace(scenario, obstacles=added, map_image=None, occupancy=None)
        t = np.arange(0.0, rest.duration_s, QUICK_DT_S)
        q = rest.evaluate(np.append(t, rest.duration_s))[0]
        limits = self.source.pieces[0].limits
        half = QUICK_DT_S / 2.0
        margin = scenario.safety_margin_m
        if isinstance(only, Scenario):
            r = self.robot
            speed = (r.l1_m + r.l2_m) * limits.velocity[0] + r.l2_m * limits.velocity[1]
            d = ObstacleField.from_scenario(only).distance(fk(r, q))
            return float(np.min(d)) - speed * half - margin
        assert isinstance(only, Scenario3D)
        dist = body_distances(self.robot, q, list(prisms_of(only)))
        speeds = lipschitz_bounds(self.robot)
        return min(
            float(np.min(dist[b])) - float(speeds[b] @ limits.velocity) * half - margin
            for b in MOVING_BODIES
        )
