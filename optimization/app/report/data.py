"""The report's input: :class:`ReportData` and :class:`ReportTrajectory`, validated on creation.

The input is this package's own type, so the report does not depend on the planner's or the
optimiser's types; callers copy their results into it (or read a result file with
:meth:`ReportData.from_result_json`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara import Scara
from tpp.problem.scenario import Scenario

__all__ = ["ReportData", "ReportError", "ReportTrajectory"]

_LIMIT_KEYS = ("velocity", "acceleration", "jerk", "torque")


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
    """A read-only copy of ``value``."""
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
        DiskCorridor disk centres [m] and radii [m].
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
    alternatives : sequence of mapping
        The result file's ``alternatives`` entries (homotopy classes, elbows, durations), for a
        table; their paths are among ``paths``.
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
    alternatives: Sequence[Mapping[str, Any]] = ()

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
        """Build report data from a result file's JSON object (``docs/formats.md``, version 1).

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
        alternatives = tuple(doc.get("alternatives", ()))
        own = doc["path"].get("signature")
        for alt in alternatives:  # each other class once, drawn in its own colour
            name = f"class {alt['signature']}"
            if alt["signature"] != own and name not in paths:
                paths[name] = alt["points"]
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
            alternatives=alternatives,
        )
