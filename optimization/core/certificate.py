"""The certificate of a timed motion, for every problem: every limit, and the checks the problem
plugs in, at the samples and between them.

:func:`certify` evaluates the motion once, on the certificate's grid (``t = k dt`` while
``t < duration``, then the duration; ``dt`` = 1 ms by default) together with the motion's
breakpoints, and checks (tolerances in :mod:`tpp.tolerances`; ``docs/formats.md``, "What
certified means"):

- **rates**: ``|qd|``, ``|qdd|``, ``|qddd|`` and the efforts per joint within the limits times
  ``1 + RATE_RTOL``, at every sample (the reported ``margins``) and on every interval between
  samples (:func:`optimization.core.bounds.bound_intervals`, intervals halved where a bound comes
  close; the bounds decide as well);
- **the problem's checks**, as parts: :class:`SampledPart` s look at the samples with their own
  bound between them (the plane's tool point against the true shapes, the map, the reach and the
  corridor, along chords between samples; the ends reached; a leg's vertical ends), and
  :class:`IntervalCheck` s are bounded on every interval with the rates, halved with them (the
  joint box, for every problem; the whole arm's bodies against the obstacle solids and the tool
  tip over the map);
- **rest** at both ends (or at the end only, for a motion that starts moving: a replanned
  continuation, :mod:`optimization.replan`): ``|qd|`` and ``|qdd|`` at most ``REST_TOL``.

``certify`` never raises on a violation: it reports it (one message per failed check).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.bounds import (
    MAX_REFINE,
    QUANTITIES,
    IntervalPart,
    Intervals,
    Samples,
    bound_intervals,
    sample_motion,
)
from optimization.core.limits import JointLimits
from optimization.core.motion import Motion, sample_times
from scara import Scara
from tpp.tolerances import RATE_RTOL, REST_TOL

__all__ = ["Certificate", "Finding", "IntervalCheck", "SampledPart", "certify"]

Array = NDArray[np.float64]
Efforts = Callable[[ArrayLike, ArrayLike, ArrayLike], Array]


@dataclass(frozen=True)
class Finding:
    """One check's outcome.

    Attributes
    ----------
    check : str
        The check's name (``"velocity"``, ``"clearance"``, ...), as ``failed_checks`` lists it.
    key : str
        The name its value is reported under (``"clearance_m"``, a body's name, ...).
    value : float
        The reported value: a slack (negative: violated) or a bound, in the check's unit.
    failure : str or None
        Why it failed, naming the worst value; None when it passed.
    group : str
        Values of one kind reported together (``"clearance_m"``: per body); empty for the
        certificate's ``margins``.
    """

    check: str
    key: str
    value: float
    failure: str | None = None
    group: str = ""


class SampledPart(Protocol):
    """A check on the motion at its samples, with its own bound between them."""

    def check(self, samples: Samples, points: Samples) -> list[Finding]:
        """The findings, given the motion at the certificate's samples and at the grid with
        the breakpoints added (``points``)."""
        ...


class IntervalCheck(IntervalPart, Protocol):
    """An :class:`~optimization.core.bounds.IntervalPart` that reports what its bounds found."""

    def findings(self, intervals: Intervals) -> list[Finding]:
        """The findings from the bounds of every interval left after the halvings."""
        ...


@dataclass(frozen=True)
class Certificate:
    """What :func:`certify` found.

    Attributes
    ----------
    ok : bool
        Every check passed within its tolerance.
    failures : tuple of str
        One message per failed check, naming it and the worst value.
    failed_checks : tuple of str
        The names of the failed checks (``"velocity"``, ``"clearance"``, ``"corridor"``, ...).
    dt_s, duration_s : float
        Sampling step and motion duration [s].
    num_samples : int
        Samples on the certificate's grid.
    num_points : int
        Samples with the motion's breakpoints added (the intervals' ends before halving).
    findings : tuple of Finding
        Every check's outcome, in order.
    ratios : dict
        Per rate (``velocity``, ``acceleration``, ``jerk``, ``effort``) the largest bound over
        the motion, between samples included, divided by the limit, per joint.
    worst_time_s : dict
        Per rate, the start of the interval with the largest ratio [s].
    intervals : int
        Intervals bounded, halvings included.
    """

    ok: bool
    failures: tuple[str, ...]
    failed_checks: tuple[str, ...]
    dt_s: float
    duration_s: float
    num_samples: int
    num_points: int
    findings: tuple[Finding, ...]
    ratios: dict[str, tuple[float, ...]]
    worst_time_s: dict[str, float]
    intervals: int

    @property
    def margins(self) -> dict[str, float]:
        """The reported slacks by key (sampled rates relative, ``1 - max |x| / limit``; the
        problem's checks in their units), in order."""
        return {f.key: f.value for f in self.findings if not f.group}

    def group(self, name: str) -> dict[str, float]:
        """The values reported together as ``name`` (e.g. ``"clearance_m"``: per body)."""
        return {f.key: f.value for f in self.findings if f.group == name}


def _label(name: str, joint: int) -> str:
    """How messages name a rate of a joint: the effort is the torque of the revolute joints 1-2
    and the force of joint 3."""
    if name != "effort":
        return name
    return "torque" if joint < 2 else "force"


def _rates_at_samples(s: Samples, limits: JointLimits) -> list[Finding]:
    """The rate limits at the samples: the slack of each, and a failure past the tolerance."""
    out = []
    for name, x in (
        ("velocity", s.qd),
        ("acceleration", s.qdd),
        ("jerk", s.qddd),
        ("effort", s.effort),
    ):
        lim = getattr(limits, name)
        ratio = np.abs(x) / lim
        worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        slack = 1.0 - float(ratio[worst])
        failure = None
        if slack < -RATE_RTOL:
            failure = (
                f"{_label(name, int(worst[1]))} of joint {worst[1] + 1} is "
                f"{abs(float(x[worst])):.6g} at t = {s.t[worst[0]]:.4f} s, over its limit "
                f"{lim[worst[1]]:.6g}"
            )
        out.append(Finding(name, name, slack, failure))
    return out


def _rate_ratios(
    intervals: Intervals, limits: JointLimits
) -> tuple[dict[str, tuple[float, ...]], dict[str, float]]:
    """Per rate, the largest bound over the limit per joint and where it is largest."""
    ratios: dict[str, tuple[float, ...]] = {}
    worst: dict[str, float] = {}
    for name in QUANTITIES:
        r = intervals.bounds[name] / getattr(limits, name)
        ratios[name] = tuple(float(x) for x in r.max(axis=0, initial=0.0))
        worst[name] = float(intervals.starts_s[int(np.argmax(r.max(axis=1)))]) if r.size else 0.0
    return ratios, worst


def certify(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    *,
    sampled_parts: Sequence[SampledPart] = (),
    interval_parts: Sequence[IntervalCheck] = (),
    sample_efforts: Efforts | None = None,
    dt_s: float = 1e-3,
    max_samples: int = 5_000_000,
    max_refine: int = MAX_REFINE,
    rest: tuple[bool, bool] = (True, True),
) -> Certificate:
    """Check every limit and the problem's parts (module docstring); never raise on violation.

    Parameters
    ----------
    motion : Motion
        The timed trajectory (two or three joints, as ``limits``).
    robot : Scara
    limits : JointLimits
    sampled_parts, interval_parts : keyword-only
        The problem's checks (module docstring).
    sample_efforts : callable, keyword-only
        ``(q, qd, qdd) -> effort`` for the checks at the samples (the plane takes Drake's
        ``CalcInverseDynamics``); default the analytic model the bounds use.
    dt_s : float, keyword-only
        Sampling step [s], default 1 ms.
    max_samples : int, keyword-only
        A longer motion fails the ``"duration"`` check without being sampled.
    max_refine : int, keyword-only
        Halvings of an interval whose bound breaks a limit while its ends keep it.
    rest : (bool, bool), keyword-only
        Whether the motion must be at rest at its start and at its end (default both).
    """
    record = _Record()
    duration = motion.duration_s
    if not (math.isfinite(duration) and duration / dt_s <= max_samples):
        why = f"duration {duration!r} s needs more than {max_samples} samples"
        record.note(Finding("duration", "duration", math.nan, why))
        return record.certificate(dt_s, duration, 0, 0, {}, {}, 0)
    t = sample_times(duration, dt_s)
    grid = np.union1d(t, np.clip(motion.breakpoints_s(), 0.0, duration))
    points = sample_motion(motion, robot, limits, grid, interval_parts)
    finite = all(np.all(np.isfinite(x)) for x in (points.q, points.qd, points.qdd, points.qddd))
    samples = points.take(np.searchsorted(grid, t))
    if not finite:
        record.note(Finding("finite", "finite", math.nan, "the motion has non-finite samples"))
        samples = dataclasses.replace(
            samples,
            **{
                k: np.nan_to_num(getattr(samples, k), nan=1e9, posinf=1e9, neginf=-1e9)
                for k in ("q", "qd", "qdd", "qddd")
            },
        )
    if sample_efforts is not None:
        effort = np.asarray(sample_efforts(samples.q, samples.qd, samples.qdd), dtype=float)
        samples = dataclasses.replace(samples, effort=effort)
    for found in _rates_at_samples(samples, limits):
        record.note(found)
    intervals = None
    ratios: dict[str, tuple[float, ...]] = {}
    worst: dict[str, float] = {}
    if finite:
        intervals = bound_intervals(
            motion, robot, limits, points, interval_parts, max_refine=max_refine
        )
        ratios, worst = _rate_ratios(intervals, limits)
        record.rates_between(ratios, worst)
    for part in sampled_parts:
        for found in part.check(samples, points):
            record.note(found)
    if intervals is not None:
        for interval_part in interval_parts:
            for found in interval_part.findings(intervals):
                record.note(found)
    ends = [i for i, at_rest in zip((0, -1), rest, strict=True) if at_rest]
    rest_dev = (
        float(max(np.abs(samples.qd[ends]).max(), np.abs(samples.qdd[ends]).max())) if ends else 0.0
    )
    failure = None
    if rest_dev > REST_TOL:
        failure = f"not at rest at an end: |qd| or |qdd| = {rest_dev:.3g}"
    record.note(Finding("rest", "rest", rest_dev, failure))
    count = intervals.intervals if intervals is not None else 0
    return record.certificate(dt_s, duration, t.size, grid.size, ratios, worst, count)


class _Record:
    """The findings of one certification, the failed checks and their messages, in order."""

    def __init__(self) -> None:
        self.findings: list[Finding] = []
        self.checks: list[str] = []
        self.failures: list[str] = []

    def note(self, found: Finding) -> None:
        self.findings.append(found)
        if found.failure is not None:
            self.checks.append(found.check)
            self.failures.append(found.failure)

    def rates_between(self, ratios: dict[str, tuple[float, ...]], worst: dict[str, float]) -> None:
        """A failure per rate whose bound between samples breaks its limit (unless the samples
        already did)."""
        for name in QUANTITIES:
            j = int(np.argmax(ratios[name]))
            if ratios[name][j] > 1.0 + RATE_RTOL and name not in self.checks:
                self.checks.append(name)
                self.failures.append(
                    f"{_label(name, j)} of joint {j + 1} may reach {ratios[name][j]:.9g} x its "
                    f"limit between samples near t = {worst[name]:.4f} s"
                )

    def certificate(
        self,
        dt_s: float,
        duration_s: float,
        num_samples: int,
        num_points: int,
        ratios: dict[str, tuple[float, ...]],
        worst: dict[str, float],
        intervals: int,
    ) -> Certificate:
        return Certificate(
            ok=not self.failures,
            failures=tuple(self.failures),
            failed_checks=tuple(self.checks),
            dt_s=float(dt_s),
            duration_s=float(duration_s),
            num_samples=int(num_samples),
            num_points=int(num_points),
            findings=tuple(self.findings),
            ratios=ratios,
            worst_time_s=worst,
            intervals=int(intervals),
        )
