"""A result file read back as what an export needs: its motions, their problem, their limits.

:func:`read_result` takes a decoded result document (version 1, version 2, a cycle) and returns
a :class:`Source`: the scenario the result embeds (its ``scenario`` block: the obstacles the
executed motion is certified against), and one :class:`Piece` per motion (a cycle: per leg, in
order, each with the rest that follows it). A piece's ``reference`` is the certified trajectory
as the file holds it: its samples (position, velocity and acceleration at every one) joined by
the quintic that matches them at both ends (:class:`~optimization.export.executed.Interpolated`),
exact at the samples. A document that is not such a result raises
:class:`~tpp.errors.ScenarioError` naming the field.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.arm.checks import arm_certificate
from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion, Window
from optimization.export.executed import Interpolated
from optimization.plane.checks import plane_certificate
from scara import Scara
from scara.kinematics import fk, tip_points
from scara.urdf import urdf_text, urdf_text_3d
from tpp.cspace.checker import prisms_of
from tpp.errors import ScenarioError
from tpp.load import parse_scenario
from tpp.problem.cycle import CycleScenario
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D

__all__ = ["Piece", "Source", "joint_names", "read_result", "smallest_clearances"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Piece:
    """One motion of a result: a plan's, or a cycle leg's (``label`` ``"from A to B"``)."""

    label: str
    reference: Interpolated
    limits: JointLimits
    scenario: Scenario | Scenario3D
    keep_m: tuple[float, float] | None = None
    dwell_after_s: float = 0.0
    #: The reference's points an export must keep: the ends and the motion's knots.
    required: NDArray[np.bool_] | None = None
    #: Before this time the motion ran in another cell: a replanned result's ``replan.at``
    #: (the certificate covers the motion from then on, :meth:`Source.certificate`) [s].
    from_s: float = 0.0

    @property
    def duration_s(self) -> float:
        return self.reference.duration_s

    @functools.cached_property
    def prisms(self) -> tuple[Any, ...]:
        """The obstacle solids of a version-2 piece, built once."""
        assert isinstance(self.scenario, Scenario3D)
        return prisms_of(self.scenario)


@dataclass(frozen=True)
class Source:
    """A result file's motions in order, the problem they solve and the robot's joint names."""

    version: int
    pieces: tuple[Piece, ...]
    joint_names: tuple[str, ...]
    robot: Scara
    is_cycle: bool

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def certificate(self, piece: Piece, motion: Motion) -> Certificate:
        """The toolkit's certificate of ``motion`` as ``piece``'s: every limit, the clearance
        against the true obstacles, the joint box and the map, the ends at rest where the
        piece's are, a leg's vertical depart and approach."""
        ref = piece.reference
        start, goal = ref.q[0], ref.q[-1]
        rest = (True, True)
        scenario = piece.scenario
        keep = piece.keep_m
        if piece.from_s > 0.0:  # a replanned result: from the change on, the arm moving there
            motion = Window(motion, piece.from_s, motion.duration_s)
            start = motion.evaluate(np.zeros(1))[0][0]
            rest = (False, True)
            if keep is not None:  # what is left of the depart there
                tips = tip_points(self.robot, np.vstack([ref.q[0], start]))
                over = np.hypot(*(tips[1, :2] - tips[0, :2])) < 1e-6
                keep = (max(0.0, tips[0, 2] + keep[0] - tips[1, 2]) if over else 0.0, keep[1])
            if isinstance(scenario, Scenario):
                point = fk(self.robot, start)
                scenario = dataclasses.replace(scenario, start=(float(point[0]), float(point[1])))
        if self.version == 1:
            assert isinstance(scenario, Scenario)
            return plane_certificate(motion, scenario, robot=self.robot, rest=rest)
        assert isinstance(scenario, Scenario3D)
        return arm_certificate(
            motion,
            scenario,
            robot=self.robot,
            limits=piece.limits,
            start=start,
            goal=goal,
            keep_m=keep,
            prisms=piece.prisms,
            rest=rest,
        )


def smallest_clearances(certs: list[Certificate]) -> dict[str, float]:
    """The smallest clearance over ``certs`` per body (version 2) or of the tool point (``tool``,
    version 1) [m]; ``inf`` where there is no obstacle."""
    out: dict[str, float] = {}
    for cert in certs:
        values = dict(cert.group("clearance_m"))
        if "clearance_m" in cert.margins:
            values["tool"] = cert.margins["clearance_m"]
        for key, value in values.items():
            out[key] = min(out.get(key, math.inf), value)
    return out


def joint_names(robot: Scara, dof: int) -> tuple[str, ...]:
    """The URDF's moving joints in order (revolute and prismatic), the first ``dof``."""
    text = urdf_text(robot) if dof == 2 else urdf_text_3d(robot)
    root = ET.fromstring(text)
    names = [
        j.get("name", "")
        for j in root.iter("joint")
        if j.get("type") in ("revolute", "prismatic", "continuous")
    ]
    return tuple(names[:dof])


def _field(doc: Any, key: str, where: str) -> Any:
    if not isinstance(doc, dict) or key not in doc:
        raise ScenarioError(f"{where}{key}: missing")
    return doc[key]


def _trajectory(block: Any, where: str, dof: int) -> tuple[Interpolated, NDArray[np.bool_]]:
    """The quintic through a ``trajectory`` block's samples and knots (module docstring), and
    which of its points are the ends or knots."""
    arrays = {}
    for key in ("t", "q", "qd", "qdd"):
        value = _field(block, key, where)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ScenarioError(f"{where}{key}: not an array of numbers") from None
        if not np.all(np.isfinite(arr)):
            raise ScenarioError(f"{where}{key}: holds a value that is not a finite number")
        arrays[key] = arr
    t = arrays["t"]
    if t.ndim != 1 or t.size < 2:
        raise ScenarioError(f"{where}t: needs two or more samples")
    if not np.all(np.diff(t) > 0.0) or t[0] != 0.0:
        raise ScenarioError(f"{where}t: must start at 0 and increase")
    for key in ("q", "qd", "qdd"):
        if arrays[key].shape != (t.size, dof):
            raise ScenarioError(
                f"{where}{key}: needs {t.size} rows of {dof} numbers, got shape "
                f"{list(arrays[key].shape)}"
            )
    q, qd, qdd = arrays["q"], arrays["qd"], arrays["qdd"]
    required = np.zeros(t.size, dtype=bool)
    knots = block.get("knots")
    if knots is not None:
        t, q, qd, qdd, required = _with_knots(
            t, q, qd, qdd, _knots(knots, f"{where}knots.", dof, t[-1])
        )
    required[[0, -1]] = True
    return Interpolated.through(t, q, qd, qdd, 5), required


#: A sample this close to a knot gives way to it: a quintic over a shorter step amplifies the
#: rounding of its ends (its jerk divides by the step cubed) [s].
KNOT_GAP_S = 2e-4


def _knots(block: Any, where: str, dof: int, duration: float) -> tuple[Array, ...]:
    out = []
    for key in ("t", "q", "qd", "qdd"):
        try:
            arr = np.asarray(_field(block, key, where), dtype=float)
        except (TypeError, ValueError):
            raise ScenarioError(f"{where}{key}: not an array of numbers") from None
        if not np.all(np.isfinite(arr)):
            raise ScenarioError(f"{where}{key}: holds a value that is not a finite number")
        out.append(arr)
    t = out[0]
    if t.ndim != 1 or np.any(np.diff(t) <= 0) or np.any((t <= 0) | (t >= duration)):
        raise ScenarioError(f"{where}t: must increase strictly inside the motion's duration")
    rows = []
    for key, arr in zip(("q", "qd", "qdd"), out[1:], strict=True):
        if t.size == 0:
            rows.append(np.zeros((0, dof)))
        elif arr.shape != (t.size, dof):
            raise ScenarioError(f"{where}{key}: needs {t.size} rows of {dof} numbers")
        else:
            rows.append(arr)
    return (*rows, t)


def _with_knots(
    t: Array, q: Array, qd: Array, qdd: Array, knots: tuple[Array, ...]
) -> tuple[Array, Array, Array, Array, NDArray[np.bool_]]:
    """The samples and the knots in time order, a sample within ``KNOT_GAP_S`` of a knot (or a
    knot within it of the one before) left out; the ends are kept."""
    kq, kqd, kqdd, kt = knots
    if kt.size == 0:
        return t, q, qd, qdd, np.zeros(t.size, dtype=bool)
    keep = np.concatenate([[True], np.diff(kt) > KNOT_GAP_S])
    keep &= (kt > KNOT_GAP_S) & (kt < t[-1] - KNOT_GAP_S)
    kt, kq, kqd, kqdd = kt[keep], kq[keep], kqd[keep], kqdd[keep]
    near = np.zeros(t.size, dtype=bool)
    if kt.size:
        at = np.clip(np.searchsorted(kt, t), 1, kt.size) - 1
        gap = np.minimum(np.abs(t - kt[at]), np.abs(t - kt[np.minimum(at + 1, kt.size - 1)]))
        near = gap < KNOT_GAP_S
    near[[0, -1]] = False
    tt = np.concatenate([t[~near], kt])
    order = np.argsort(tt, kind="stable")
    stack = [np.concatenate([a[~near], b])[order] for a, b in ((q, kq), (qd, kqd), (qdd, kqdd))]
    is_knot = np.concatenate([np.zeros(int((~near).sum()), dtype=bool), np.ones(kt.size, bool)])
    return tt[order], stack[0], stack[1], stack[2], is_knot[order]


def read_result(doc: Any, *, robot: Scara | None = None) -> Source:
    """The :class:`Source` of a decoded result document (module docstring)."""
    robot = robot or Scara()
    if not isinstance(doc, dict):
        raise ScenarioError("result: not a JSON object")
    version = _field(doc, "version", "")
    if version not in (1, 2):
        raise ScenarioError(f"version: must be 1 or 2, got {version!r}")
    if doc.get("status") != "ok":
        raise ScenarioError(f'status: must be "ok", got {doc.get("status")!r}')
    if "scenario" not in doc:
        raise ScenarioError(
            "scenario: missing (a result file written before results carried their scenario: "
            "plan it again)"
        )
    try:
        scenario = parse_scenario(doc["scenario"], robot=robot)
    except ScenarioError as exc:
        raise ScenarioError(f"scenario.{exc}") from None
    if scenario.version != version:
        raise ScenarioError(f"scenario.version: {scenario.version}, the result's is {version}")
    dof = 2 if version == 1 else 3
    names = joint_names(robot, dof)
    if isinstance(scenario, CycleScenario):
        legs = _field(doc, "legs", "")
        planned = scenario.cycle.legs()
        if not isinstance(legs, list) or len(legs) != len(planned):
            raise ScenarioError(f"legs: needs {len(planned)} legs, one per leg of the cycle")
        pieces = []
        for i, (block, leg) in enumerate(zip(legs, planned, strict=True)):
            where = f"legs[{i}]."
            if (block.get("from"), block.get("to")) != (leg.start.id, leg.end.id):
                raise ScenarioError(f"{where}from: not the cycle's leg {leg.label}")
            dwell = block.get("dwell_s", leg.end.dwell_s)
            if not isinstance(dwell, (int, float)) or not math.isfinite(dwell) or dwell < 0:
                raise ScenarioError(f"{where}dwell_s: must be a number >= 0, got {dwell!r}")
            reference, required = _trajectory(
                _field(block, "trajectory", where), f"{where}trajectory.", dof
            )
            pieces.append(
                Piece(
                    leg.label,
                    reference,
                    JointLimits.arm(robot, leg.payload_kg),
                    scenario.leg_scenario(leg, None, None),
                    (leg.depart_m, leg.approach_m),
                    float(dwell),
                    required,
                )
            )
        replanned = doc.get("replan")
        current = replanned.get("leg") if isinstance(replanned, dict) else None
        if isinstance(current, int) and 0 <= current < len(pieces):
            start = sum(p.duration_s + p.dwell_after_s for p in pieces[:current])
            from_s = min(max(_replan_at(doc) - start, 0.0), pieces[current].duration_s)
            pieces[current] = dataclasses.replace(pieces[current], from_s=from_s)
        return Source(version, tuple(pieces), names, robot, True)
    if "trajectory" not in doc:
        raise ScenarioError(
            "trajectory: missing (a path-only result: plan it without --no-optimize)"
        )
    reference, required = _trajectory(doc["trajectory"], "trajectory.", dof)
    if version == 1:
        limits = JointLimits.plane(robot)
    else:
        assert isinstance(scenario, Scenario3D)
        limits = JointLimits.arm(robot, scenario.payload_kg)
    piece = Piece("motion", reference, limits, scenario, required=required, from_s=_replan_at(doc))
    return Source(version, (piece,), names, robot, False)


def _replan_at(doc: dict[str, Any]) -> float:
    """A replanned result's ``replan.at`` (0 for any other result) [s]."""
    block = doc.get("replan")
    at = block.get("at") if isinstance(block, dict) else None
    if at is None:
        return 0.0
    if not isinstance(at, (int, float)) or not math.isfinite(at) or at < 0:
        raise ScenarioError(f"replan.at: must be a number >= 0, got {at!r}")
    return float(at)
