"""Replanning from a moving state: the motion under way meets a changed cell.

:func:`replan_motion` takes the motion being executed (a result file's, read back as the export
reads it: :func:`optimization.export.source.read_result`), the cell as it is now (the same
robot, start and goal, other obstacles), the time ``at`` along the motion when the change is
known, and ``commit``, how long the arm keeps following the old motion while the new one is
computed. From the old motion's exact state at the junction ``at + commit``, the answer is one
of (:class:`Outcome`; :func:`answer_motion`, which a cycle's current leg shares):

- ``unchanged``: the rest of the old motion, from ``at``, is certified in the new cell;
- ``continued``: the old motion to the junction, then either the fastest stop along its path
  (:mod:`optimization.replan.stop`) left at the junction or a quarter, half or three quarters of
  the way to rest, then a quintic in time (:mod:`optimization.replan.join`) onto a motion
  planned from rest in the new cell (:func:`optimization.solve`) from where that stop ends, or
  from the junction's position: the faster. Position, velocity and acceleration are continuous
  where the pieces meet, and the executed motion from ``at`` is certified in the new cell;
- ``stopped``: no continuation is certified: the fastest stop found along the old path (the
  path is the old one, only the time law changes), then, where a path from the stop exists, a
  motion from rest to the goal (``reached_goal``);
- ``unavoidable``: even the stop meets an obstacle, after a slower stop search
  (:data:`ESCALATED`) too: :attr:`Replanned.collision` says when and which body and obstacle.

The executed motion is the old one up to the junction, then the new one; its certificate covers
it from ``at`` on (before ``at`` the arm moved in the old cell, under the old certificate).
Everything is deterministic: the same files give the same answer (``plan_time_s`` aside).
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

from optimization.core.certificate import Certificate
from optimization.core.motion import ChainMotion, Motion
from optimization.errors import CertificationError
from optimization.export.source import Piece, Source, read_result
from optimization.replan.cell import Cell, Collision
from optimization.replan.join import join
from optimization.replan.motions import Window, state_at
from optimization.replan.stop import StopSearch, fastest_stop
from optimization.solve import Solution, solve
from scara import Scara
from tpp.errors import NoPathError, ScenarioError
from tpp.problem.cycle import CycleScenario
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.scene import Scene
from tpp.tolerances import REST_TOL

__all__ = [
    "DEFAULT_COMMIT_S",
    "Outcome",
    "Replanned",
    "answer_motion",
    "check_result",
    "read_motion",
    "replan_motion",
]

Array = NDArray[np.float64]

#: How long the arm follows the old motion while the new one is computed, by default [s].
DEFAULT_COMMIT_S = 0.05
#: Where along the stop a join may leave it (shares of the stop's duration; also the junction).
JOIN_FROM_STOP = (0.25, 0.5, 0.75)
#: The slower stop search tried before an answer is "unavoidable": every 5 % of the limits, a
#: delay every 10 ms.
ESCALATED = StopSearch(
    shares=tuple(float(x) for x in np.linspace(0.97, 0.1, 19)),
    brake_delays_s=tuple(0.01 * k for k in range(61)),
    delays_s=tuple(0.01 * k for k in range(121)),
    bisections=12,
)


class Outcome(enum.StrEnum):
    """What a replan found (module docstring)."""

    UNCHANGED = "unchanged"
    CONTINUED = "continued"
    STOPPED = "stopped"
    UNAVOIDABLE = "unavoidable"


@dataclass(frozen=True)
class Replanned:
    """The answer of :func:`optimization.replan.replan`.

    Attributes
    ----------
    outcome : Outcome
    at_s, junction_s : float
        When the change is known, and where the new motion begins (``at + commit``, at most the
        old motion's end) [s].
    motion : Motion or None
        The whole motion as executed from t = 0 (a cycle: the current leg's, on its clock);
        None when ``unavoidable``, or for a cycle resting at a station.
    certificate : Certificate or None
        Its certificate in the new cell from ``at_s`` on (None without a motion).
    scenario : Scene
        The new cell.
    solution : Solution or None
        The motion planned from rest in the new cell that the executed motion ends with (from
        the junction's position or from a stop's end); None otherwise, and for a cycle (its
        legs are in ``legs``).
    reached_goal : bool
    reason : str
        One line on why this outcome.
    plan_time_s : float
        Wall time of the call [s] (reported, never used for a decision).
    collision : Collision or None
        ``unavoidable``: where the stop meets the cell.
    stop_s : float or None
        ``stopped``: when the arm comes to rest [s].
    old : Source
        The motion being executed, as read.
    """

    outcome: Outcome
    at_s: float
    junction_s: float
    motion: Motion | None
    certificate: Certificate | None
    scenario: Scene
    solution: Solution | None
    reached_goal: bool
    reason: str
    plan_time_s: float
    collision: Collision | None = None
    stop_s: float | None = None
    old: Source | None = field(default=None, repr=False)
    #: A cycle: the leg moving at ``at`` (None: resting at a station), and every leg of the
    #: executed cycle that differs from the old one (``optimization.replan.cycle.LegAnswer``).
    leg: int | None = None
    legs: tuple[Any, ...] = ()

    def block(self) -> dict[str, Any]:
        """The result file's ``replan`` block (``docs/formats.md``)."""
        out: dict[str, Any] = {
            "outcome": self.outcome.value,
            "at": self.at_s,
            "junction_t": self.junction_s,
            "reached_goal": self.reached_goal,
            "reason": self.reason,
            "plan_time_s": self.plan_time_s,
        }
        if self.stop_s is not None:
            out["stop_t"] = self.stop_s
        if self.old is not None and self.old.is_cycle:
            out["leg"] = self.leg
            out["legs_replanned"] = [answer.index for answer in self.legs]
        if self.collision is not None:
            out["collision"] = {
                "t": self.collision.t_s,
                "body": self.collision.body,
                "obstacle": self.collision.obstacle,
            }
        return out


def _same(a: Any, b: Any) -> bool:
    """Whether ``a`` and ``b`` are the same numbers (to 1e-9); False for anything else."""
    try:
        x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        return False
    return x.shape == y.shape and bool(np.allclose(x, y, rtol=0.0, atol=1e-9))


def check_result(
    source: Source, doc: Mapping[str, Any] | None, scenario: Scene, at_s: float
) -> Piece:
    """The piece being executed (a cycle: its first leg), after the checks that the result
    belongs to ``scenario``: the version, a cycle or not, the start and goal (a cycle's stations
    are :mod:`optimization.replan.cycle`'s), the payload, the robot's limits; and ``at_s`` in
    the motion (a cycle's clock: :mod:`optimization.replan.cycle`)."""
    old = source.pieces[0].scenario
    piece = source.pieces[0]
    if scenario.version != source.version:
        raise ScenarioError(
            f"version: the new scenario is version {scenario.version}, the result's is "
            f"{source.version}"
        )
    if isinstance(scenario, CycleScenario) != source.is_cycle:
        raise ScenarioError(
            "cycle: the new scenario and the result must both be cycles, or neither"
        )
    if not source.is_cycle:
        assert isinstance(scenario, (Scenario, Scenario3D))
        assert isinstance(old, (Scenario, Scenario3D))
        for name in ("start", "goal"):
            if not _same(getattr(scenario, name), getattr(old, name)):
                raise ScenarioError(
                    f"{name}: {list(getattr(scenario, name))} is not the result's "
                    f"{list(getattr(old, name))} (replanning keeps the robot, start and goal)"
                )
        if isinstance(scenario, Scenario3D) and scenario.payload_kg != piece.limits.payload_kg:
            raise ScenarioError(
                f"payload_kg: {scenario.payload_kg} is not the result's {piece.limits.payload_kg}"
            )
    limits = doc.get("limits") if doc is not None else None
    if isinstance(limits, dict):
        for key, value in piece.limits.to_json().items():
            theirs = limits.get(key)
            if not _same(theirs, value):
                raise ScenarioError(
                    f"limits.{key}: the result was planned for another robot ({theirs!r}, this "
                    f"robot's is {value})"
                )
    duration = piece.duration_s
    if not source.is_cycle and not (math.isfinite(at_s) and 0.0 <= at_s <= duration):
        raise ScenarioError(f"at: {at_s!r} s is outside the motion (0 to {duration:.6g} s)")
    return piece


def read_motion(
    result: Mapping[str, Any] | Source, robot: Scara | None, commit_s: float
) -> tuple[Scara, Mapping[str, Any] | None, Source]:
    """The robot, the result document (None when a :class:`Source` was given) and the motion
    read back; a negative or non-finite ``commit_s`` is a :class:`ScenarioError`."""
    robot = robot or Scara()
    doc = None if isinstance(result, Source) else result
    source = result if isinstance(result, Source) else read_result(result, robot=robot)
    if not (math.isfinite(commit_s) and commit_s >= 0.0):
        raise ScenarioError(f"commit: must be a finite number >= 0, got {commit_s!r}")
    return robot, doc, source


def replan_motion(
    result: Mapping[str, Any] | Source,
    scenario: Scene,
    at_s: float,
    *,
    commit_s: float = DEFAULT_COMMIT_S,
    robot: Scara | None = None,
) -> Replanned:
    """Replan the motion of ``result`` (a decoded result file, or a read :class:`Source`) in
    the cell ``scenario`` from time ``at_s`` with ``commit_s`` of the old motion kept (module
    docstring).

    Raises
    ------
    ScenarioError
        The result does not belong to ``scenario`` (version, start, goal, robot), ``at_s`` is
        outside the motion, ``commit_s`` is negative, or the result file is not one.
    """
    t0 = time.perf_counter()
    robot, doc, source = read_motion(result, robot, commit_s)
    piece = check_result(source, doc, scenario, at_s)
    if isinstance(scenario, CycleScenario):
        raise ScenarioError("cycle: replanned by optimization.replan.replan")
    assert isinstance(scenario, (Scenario, Scenario3D))
    cell = Cell(scenario, robot, piece.limits)
    old = piece.reference
    end = piece.duration_s
    junction = min(at_s + commit_s, end)

    core = answer_motion(cell, old, at_s, junction, lambda q: _plan_from(cell, q))
    return Replanned(
        core.outcome,
        at_s,
        junction,
        core.motion,
        core.certificate,
        scenario,
        core.payload,
        core.reached_goal,
        core.reason,
        time.perf_counter() - t0,
        core.collision,
        core.stop_s,
        source,
    )


#: What a planner hook returns: the certified motion from rest and what made it (a Solution, a
#: cycle's leg), or why there is none.
PlanFrom = Callable[[Array], "tuple[Motion, Any] | str"]


@dataclass(frozen=True)
class Core:
    """The answer for one motion (:func:`answer_motion`): as :class:`Replanned`, with
    ``payload`` what the planner hook made the new motion from."""

    outcome: Outcome
    motion: Motion | None
    certificate: Certificate | None
    payload: Any
    reached_goal: bool
    reason: str
    collision: Collision | None = None
    stop_s: float | None = None


def answer_motion(
    cell: Cell, old: Motion, at_s: float, junction: float, plan_from: PlanFrom
) -> Core:
    """Unchanged, continued, stopped or unavoidable (module docstring) for the motion ``old``
    in ``cell``, the change known at ``at_s`` and the new motion leaving it at ``junction``;
    ``plan_from(q)`` plans from rest at ``q`` to the goal."""
    end = old.duration_s
    rest_cert = cell.certify(Window(old, at_s, end))
    if rest_cert.ok:
        return Core(
            Outcome.UNCHANGED,
            old,
            rest_cert,
            None,
            True,
            "the rest of the motion is certified in the new cell",
        )
    state = state_at(old, junction)
    moving = max(np.abs(state[1]).max(), np.abs(state[2]).max()) > REST_TOL
    head = Window(old, 0.0, junction)
    hit = cell.collision(Window(old, at_s, end), at_s)
    changed = f"the old motion meets the new cell ({hit})"
    if hit is None:
        changed = f"the old motion is not certified in the new cell ({rest_cert.failures[0]})"
    tried: list[Core | None] = []

    def join_from_junction() -> Core | None:
        """A continuation planned from the junction itself (tried once)."""
        if not tried:
            new = plan_from(state[0])
            joined = None if isinstance(new, str) else join(cell, at_s, [(head, state)], new[0])
            tried.append(
                None
                if joined is None or isinstance(new, str)
                else Core(Outcome.CONTINUED, joined[0], joined[1], new[1], True, changed)
            )
        return tried[0]

    # The quick stop search, then (only when its stop meets the cell and no continuation from
    # the junction is certified) the slower one.
    for search in (None, ESCALATED):
        stop = _stop(cell, old, at_s, junction, moving, search)
        if isinstance(stop, _Stop):
            break
        if search is None and (found := join_from_junction()) is not None:
            return found
    if isinstance(stop, _Stop):
        after = plan_from(state_at(stop.motion, stop.motion.duration_s)[0])
        if not isinstance(after, str):
            joined = join(cell, at_s, stop.prefixes(head, state), after[0])
            if joined is not None:
                found = Core(Outcome.CONTINUED, joined[0], joined[1], after[1], True, changed)
                # A motion planned from the junction itself may be joined sooner: the faster.
                direct = join_from_junction()
                faster = direct is not None and _sooner(direct, found)
                return direct if faster and direct is not None else found
            motion = ChainMotion((stop.motion, after[0]))
            cert = cell.certify(Window(motion, at_s, motion.duration_s))
            if cert.ok:
                return Core(
                    Outcome.STOPPED,
                    motion,
                    cert,
                    after[1],
                    True,
                    f"{changed}; no join onto the motion planned from the stop is certified: "
                    "stopped, then moved from rest",
                    stop_s=stop.end_s,
                )
            why = f"the motion from the stop is not certified ({cert.failures[0]})"
        else:
            why = after
        # From the junction itself: the stop's end may be shut in where the junction is not.
        if (found := join_from_junction()) is not None:
            return found
        cert = cell.certify(Window(stop.motion, at_s, stop.motion.duration_s))
        return Core(
            Outcome.STOPPED,
            stop.motion,
            cert,
            None,
            False,
            f"{changed}; stopped: from the stop, {why}",
            stop_s=stop.end_s,
        )
    return Core(
        Outcome.UNAVOIDABLE,
        None,
        None,
        None,
        False,
        f"{changed}; no continuation is certified and the fastest stop from t = "
        f"{junction:.3f} s collides ({stop})",
        collision=stop,
    )


def _sooner(a: Core, b: Core) -> bool:
    """Whether ``a``'s motion reaches the goal before ``b``'s."""
    return (
        a.motion is not None and b.motion is not None and a.motion.duration_s < b.motion.duration_s
    )


@dataclass(frozen=True)
class _Stop:
    """A certified stop: the executed motion from t = 0 to rest, the stop's own part after the
    junction (None when the arm is at rest there or the old motion is the stop), and when the
    arm comes to rest."""

    motion: Motion
    warped: Motion | None
    end_s: float

    def prefixes(
        self, head: Motion, state: tuple[Array, Array, Array]
    ) -> list[tuple[Motion, tuple[Array, Array, Array]]]:
        """Where a join may leave the stop: at the junction, and a quarter, half and three
        quarters of the way to rest (each: the executed motion so far and its state)."""
        out = [(head, state)]
        if self.warped is None:
            return out
        for share in JOIN_FROM_STOP:
            t = share * self.warped.duration_s
            out.append((ChainMotion((head, Window(self.warped, 0.0, t))), state_at(self.warped, t)))
        return out


def _plan_from(cell: Cell, q: Array) -> tuple[Motion, Solution] | str:
    """The certified motion from rest at ``q`` to the goal in the cell and its solution, or
    why there is none."""
    try:
        solution = solve(cell.from_rest_at(q), robot=cell.robot)
    except NoPathError as exc:
        return f"no path from there ({exc})"
    except ScenarioError as exc:
        return f"cannot plan from there ({exc})"
    except CertificationError as exc:
        return f"no certified motion from there ({exc})"
    if solution.outcome is None or not solution.outcome.ok:
        return "no certified motion from there"
    return solution.outcome.certified_motion, solution


def _stop(
    cell: Cell,
    old: Motion,
    at_s: float,
    junction: float,
    moving: bool,
    search: StopSearch | None = None,
) -> _Stop | Collision:
    """The fastest certified stop along the old path from the junction (module docstring) that
    ``search`` finds; or where it meets the cell."""
    head = Window(old, 0.0, junction)
    if not moving:
        return _checked(cell, _Stop(head, None, junction), at_s)
    best = fastest_stop(cell.rates, old, cell.robot, cell.limits, junction, search=search)
    if best is None:  # the old motion itself is the stop
        return _checked(cell, _Stop(old, None, old.duration_s), at_s)
    motion = ChainMotion((head, best))
    return _checked(cell, _Stop(motion, best, motion.duration_s), at_s)


def _checked(cell: Cell, stop: _Stop, at_s: float) -> _Stop | Collision:
    """``stop`` when it is certified in the cell from ``at_s`` on, else where it meets it."""
    window = Window(stop.motion, at_s, stop.motion.duration_s)
    collision = cell.collision(window, at_s)
    if collision is None and not cell.certify(window).ok:
        # Inside the margin only between samples: name the closest approach.
        collision = cell.collision(window, at_s, closest=True)
    return stop if collision is None else collision
