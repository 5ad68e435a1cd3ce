"""Replanning from a moving state over generated scenarios, with checks that do not trust it.

``scara-tpp bench replan --count N --seed S --out DIR`` draws ``N`` version-1 scenarios (the
paper's table 3) and ``N`` version-2 ones, plans each (TPP, optimised), and for each planned
motion draws a time ``at`` (10 % to 60 % of the motion) and three changed cells:

- **block**: a new obstacle on the rest of the path (a disk of 5 to 20 mm at the tool point of
  a time drawn from ``at + 0.8 s`` to 0.2 s before the end; version 2: a tall solid, or a low
  one 1 cm above the tool tip there); the old motion must meet it;
- **aside** (a control): a new obstacle at least 10 cm from the whole tool path (version 2: 1
  cm tall), which should change nothing;
- **moved**: an existing obstacle moved by 1 to 3 cm.

Each is replanned by a warm replanner (:class:`optimization.replan.Replanner`, made from the
result before the change is known; default commit 50 ms). Reported: the outcome counts; the
latency (the call's wall time) per outcome, median and p95; the
continuation's time from the junction to the goal against a motion planned from rest at the
junction's position in the same cell (what the moving start saves or costs). Three checks:

- **every executed motion**, from ``at`` on, sampled every 0.5 ms against the new cell with
  exact distances (the plane: shapely; the arm: :func:`scara.bodies.body_distances`, every body
  against every solid) and its rates by finite differences, no planner code;
- **a path where one exists**: where the answer is a stop short of the goal, or unavoidable, an
  optimistic joint-space grid search (0.5 degree cells, quill up; a cell free when its centre
  is) from the junction's and from the stop's configuration to the goal: a "path exists" there
  that the replan did not take is counted;
- **the file**: the written result read back as ``scara-tpp export`` reads it (the motion
  rebuilt from its samples and knots) and certified against the new cell, as the export does;
- **no stop missed**: where the answer is unavoidable, a finer and slower stop search than the
  replan's own (every 2.5 % of the limits, a delay every 5 ms up to 0.8 s for the braking
  controller and 1.5 s for the smooth stop) must also collide.

Writes ``replan.json`` (every case), ``replan.md`` (the summary) and ``replan.png`` (latency
per outcome and version, and the continuation's time against planning from rest) to ``DIR``,
and in ``DIR/cases`` the result and the changed cell of every case short of the goal.
"""

from __future__ import annotations

import copy
import json
import math
import statistics
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from optimization.app.bench.arm import ends_apart, independent_clearance, no_path_confirmed
from optimization.errors import CertificationError
from optimization.export.source import read_result
from optimization.replan import Outcome, Replanner, replan
from optimization.replan.cell import Cell
from optimization.replan.document import replan_document
from optimization.replan.motions import Window, state_at
from optimization.replan.stop import StopSearch, fastest_stop
from optimization.result import result_document
from optimization.solve import solve
from scara import Scara
from scara.kinematics import fk, tip_points
from tpp.errors import NoPathError, ScenarioError
from tpp.generate.arm import random_scenarios3d
from tpp.generate.plane import random_scenarios
from tpp.load import parse_scenario
from tpp.plane.geometry import ObstacleField
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D

__all__ = ["Case", "main", "run"]

#: The independent check's step [s].
CHECK_DT_S = 5e-4
#: The finer stop search of the "no stop missed" check: finer than the replan's own slower
#: search (every 5 % of the limits, a delay every 10 ms) on every count.
SLOW_STOP = StopSearch(
    shares=tuple(float(x) for x in np.linspace(1.0, 0.05, 39)),
    brake_delays_s=tuple(0.005 * k for k in range(161)),
    delays_s=tuple(0.005 * k for k in range(301)),
    bisections=14,
)
KINDS = ("block", "aside", "moved")
#: A blocking obstacle sits where the old motion would be at least this long after ``at`` [s]
#: (the fastest stop from full speed takes about 0.7 s).
LEAD_S = 0.8


@dataclass(frozen=True)
class Case:
    name: str
    version: int
    kind: str
    at_s: float
    outcome: str
    reached_goal: bool
    latency_s: float
    duration_s: float  # the executed motion's (nan: unavoidable)
    rest_s: float  # from rest at the junction's position in the new cell (nan: none)
    continuation_s: float  # from the junction to the goal (continued, unchanged)
    clearance_m: float  # independent, from at on (nan: unavoidable)
    rates_ok: bool
    path_from_junction: bool  # the optimistic search's answer (True unless checked)
    path_from_stop: bool
    stop_missed: bool  # unavoidable, but the slower search finds a collision-free stop
    file_certified: bool = True  # the written result, read back as the export does, certified

    @property
    def motion_checked(self) -> bool:
        """Whether there is an executed motion to check (all but unavoidable)."""
        return self.outcome != Outcome.UNAVOIDABLE.value


def _tool_points(version: int, robot: Scara, q: np.ndarray) -> np.ndarray:
    return fk(robot, q[:, :2]) if version == 1 else tip_points(robot, q)[:, :2]


def _changed(doc: dict[str, Any], kind: str, rng: np.random.Generator, at: float) -> Any:
    """A changed cell of ``kind`` (module docstring), or None when none is drawn in 20 tries."""
    source = read_result(doc)
    piece = source.pieces[0]
    old, robot = piece.reference, source.robot
    version = source.version
    t = np.linspace(0.0, old.duration_s, 400)
    path = _tool_points(version, robot, old.evaluate(t)[0])
    base = doc["scenario"]
    for _ in range(20):
        scenario = copy.deepcopy(base)
        if kind == "block":
            lo = at + LEAD_S
            if lo > old.duration_s - 0.2:
                return None
            tb = float(rng.uniform(lo, old.duration_s - 0.2))
            q = old.evaluate(np.array([min(tb, old.duration_s)]))[0]
            p = _tool_points(version, robot, q)[0]
            o: dict[str, Any] = {
                "type": "circle",
                "center": [round(float(p[0]), 4), round(float(p[1]), 4)],
                "radius": round(float(rng.uniform(0.005, 0.02)), 4),
                "id": "new",
            }
            if version == 2:
                z = float(tip_points(robot, q)[0, 2])
                low = round(min(z + 0.01, 0.2), 4)
                o["height"] = 0.35 if rng.uniform() < 0.5 else low
            scenario["obstacles"] = [*base.get("obstacles", []), o]
        elif kind == "aside":
            w, h = base["map"]["size"]
            p = np.array([rng.uniform(0.0, w), rng.uniform(0.0, h)])
            if np.min(np.linalg.norm(path - p, axis=1)) < 0.1:
                continue
            o = {"type": "circle", "center": [round(float(x), 4) for x in p], "radius": 0.01}
            o["id"] = "aside"
            if version == 2:
                o["height"] = 0.01
            scenario["obstacles"] = [*base.get("obstacles", []), o]
        else:
            obstacles = scenario.get("obstacles", [])
            if not obstacles:
                return None
            k = int(rng.integers(len(obstacles)))
            angle, dist = rng.uniform(0, 2 * math.pi), rng.uniform(0.01, 0.03)
            shift = np.array([math.cos(angle), math.sin(angle)]) * dist
            _move(obstacles[k], shift)
        try:
            new = parse_scenario(scenario, robot=robot)
        except ScenarioError:
            continue
        if kind == "block":
            cell = Cell(new, robot, piece.limits)
            if cell.collision(Window(old, at + 0.05, old.duration_s), at) is None:
                continue
        return new
    return None


def _move(o: dict[str, Any], shift: np.ndarray) -> None:
    if "center" in o:
        o["center"] = [round(float(c + d), 4) for c, d in zip(o["center"], shift, strict=True)]
    else:
        o["vertices"] = [
            [round(float(x + shift[0]), 4), round(float(y + shift[1]), 4)] for x, y in o["vertices"]
        ]


def _plane_clearance(scenario: Scenario, motion: Any, robot: Scara) -> float:
    """The tool point's smallest distance to the obstacles (shapely) minus the margin."""
    t = np.arange(0.0, motion.duration_s, CHECK_DT_S)
    points = shapely.points(fk(robot, motion.evaluate(t)[0]))
    field = ObstacleField.from_scenario(scenario)
    best = math.inf
    if field.polygons is not None:
        best = float(np.min(shapely.distance(field.polygons, points)))
    for c, r in zip(field.centers, field.radii, strict=True):
        best = min(best, float(np.min(shapely.distance(shapely.Point(c), points))) - r)
    return best - scenario.safety_margin_m


def _rates_ok(motion: Any, limits: Any) -> bool:
    t = np.arange(0.0, motion.duration_s, CHECK_DT_S)
    q = motion.evaluate(t)[0]
    v = (q[2:] - q[:-2]) / (2 * CHECK_DT_S)
    a = (q[2:] - 2 * q[1:-1] + q[:-2]) / CHECK_DT_S**2
    qdd = motion.evaluate(t)[2]
    jerk = np.diff(qdd, axis=0) / CHECK_DT_S
    return bool(
        np.all(np.abs(v) <= limits.velocity * (1 + 1e-3))
        and np.all(np.abs(a) <= limits.acceleration * (1 + 1e-2))
        and np.all(np.abs(jerk) <= limits.jerk * (1 + 1e-3))
    )


def plane_no_path_confirmed(scenario: Scenario, robot: Scara) -> bool:
    """The optimistic search of :func:`optimization.app.bench.arm.no_path_confirmed` for the
    tool point: a configuration free when the tool point is (in the map, the margin from every
    shape)."""
    field = ObstacleField.from_scenario(scenario)
    o = np.asarray(scenario.map.origin)
    size = np.asarray(scenario.map.size)

    def is_free(q: np.ndarray) -> np.ndarray:
        p = fk(robot, q)
        inside = np.all((p >= o) & (p <= o + size), axis=1)
        return np.asarray(inside & (field.distance(p) >= scenario.safety_margin_m))

    return ends_apart(scenario, robot, is_free)


def _path_exists(cell: Cell, q: np.ndarray) -> bool:
    scenario = cell.from_rest_at(q)
    if isinstance(scenario, Scenario3D):
        return not no_path_confirmed(scenario, cell.robot)
    return not plane_no_path_confirmed(scenario, cell.robot)


def _from_rest(cell: Cell, q: np.ndarray) -> float:
    try:
        solution = solve(cell.from_rest_at(q), robot=cell.robot)
    except (NoPathError, ScenarioError, CertificationError):
        return math.nan
    return solution.duration_s


def _case(name: str, doc: dict[str, Any], kind: str, new: Any, at: float) -> Case:
    warm = Replanner.of(doc)  # ready before the change is known
    source = warm.source
    piece, robot = source.pieces[0], source.robot
    t0 = time.perf_counter()
    answer = warm.replan(new, at)
    latency = time.perf_counter() - t0
    cell = Cell(new, robot, piece.limits)
    q_junction = state_at(piece.reference, answer.junction_s)[0]
    duration = clearance = continuation = math.nan
    rates = file_ok = True
    if answer.motion is not None:
        motion = answer.motion
        duration = motion.duration_s
        window = Window(motion, at, motion.duration_s)
        clearance = (
            _plane_clearance(new, window, robot)
            if source.version == 1
            else independent_clearance(new, window, robot)
        )
        rates = _rates_ok(window, piece.limits)
        written = read_result(replan_document(answer, doc), robot=robot)
        file_ok = all(written.certificate(p, p.reference).ok for p in written.pieces)
        if answer.outcome in (Outcome.CONTINUED, Outcome.UNCHANGED):
            continuation = duration - answer.junction_s
    rest = _from_rest(cell, q_junction) if answer.outcome is not Outcome.UNCHANGED else math.nan
    from_junction = from_stop = True
    missed = False
    if not answer.reached_goal:
        from_junction = _path_exists(cell, q_junction)
        if answer.motion is not None:
            from_stop = _path_exists(cell, state_at(answer.motion, answer.motion.duration_s)[0])
    if answer.outcome is Outcome.UNAVOIDABLE:
        stop = fastest_stop(
            cell.rates, piece.reference, robot, piece.limits, answer.junction_s, search=SLOW_STOP
        )
        if stop is not None:
            from optimization.core.motion import ChainMotion

            whole = ChainMotion((Window(piece.reference, 0.0, answer.junction_s), stop))
            missed = cell.collision(Window(whole, at, whole.duration_s), at) is None
    return Case(
        name,
        source.version,
        kind,
        at,
        answer.outcome.value,
        answer.reached_goal,
        latency,
        duration,
        rest,
        continuation,
        clearance,
        rates,
        from_junction,
        from_stop,
        missed,
        file_ok,
    )


def run(count: int, seed: int, keep: Path | None = None) -> list[Case]:
    """Every case (module docstring); with ``keep``, the result and the changed cell of every
    case that does not reach the goal are written there (``NAME-KIND.result.json``,
    ``NAME-KIND.cell.json`` with its ``at``), to replay it."""
    robot = Scara()
    rng = np.random.default_rng(seed + 1)
    scenes: list[Any] = [*random_scenarios(count, seed), *random_scenarios3d(count, seed)]
    cases = []
    warm = True
    for scenario in scenes:
        try:
            planned = solve(scenario, robot=robot)
        except (NoPathError, CertificationError):
            continue
        doc = result_document(planned)
        duration = planned.duration_s
        at = float(rng.uniform(0.1, 0.6) * duration)
        for kind in KINDS:
            new = _changed(doc, kind, rng, at)
            if new is None:
                continue
            if warm:  # imports, Drake, caches: not timed
                replan(doc, new, at)
                warm = False
            case = _case(scenario.name or "", doc, kind, new, at)
            cases.append(case)
            if keep is not None and not case.reached_goal:
                keep.mkdir(parents=True, exist_ok=True)
                stem = keep / f"{case.name}-{kind}"
                Path(f"{stem}.result.json").write_text(json.dumps(doc))
                Path(f"{stem}.cell.json").write_text(json.dumps({**new.to_json(), "at": at}))
    return cases


def _spread(values: list[float], scale: float = 1.0) -> str:
    if not values:
        return "none"
    return (
        f"median {statistics.median(values) * scale:.1f}, p95 "
        f"{float(np.percentile(values, 95)) * scale:.1f} (n = {len(values)})"
    )


def summary(cases: list[Case]) -> str:
    """The report, with units."""
    lines = ["# bench replan", ""]
    for version in (1, 2):
        mine = [c for c in cases if c.version == version]
        if not mine:
            continue
        lines.append(f"## version {version}: {len(mine)} cases")
        for kind in KINDS:
            counts = Counter(c.outcome for c in mine if c.kind == kind)
            lines.append(f"- {kind}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
        for outcome in Outcome:
            latency = [c.latency_s for c in mine if c.outcome == outcome.value]
            if latency:
                lines.append(f"- latency, {outcome.value}: {_spread(latency, 1e3)} [ms]")
        lines.append(f"- latency, all: {_spread([c.latency_s for c in mine], 1e3)} [ms]")
        ratio = [
            c.continuation_s / c.rest_s
            for c in mine
            if c.outcome == "continued" and c.rest_s == c.rest_s
        ]
        if ratio:
            lines.append(
                "- continuation / from rest at the junction: median "
                f"{statistics.median(ratio):.3f}, min {min(ratio):.3f}, max {max(ratio):.3f} "
                f"(n = {len(ratio)})"
            )
        moved = [c for c in mine if c.motion_checked]
        worst = min((c.clearance_m for c in moved), default=math.nan)
        lines.append(
            f"- independent check: {sum(c.clearance_m >= -1e-6 and c.rates_ok for c in moved)} of "
            f"{len(moved)} executed motions pass; smallest clearance {worst * 1e3:.3f} [mm]"
        )
        short = [c for c in mine if not c.reached_goal]
        from_stop = sum(c.outcome == "stopped" and c.path_from_stop for c in short)
        lines.append(
            "- a path from the junction the replan did not reach: "
            f"{sum(c.path_from_junction for c in short)}; from the stop: {from_stop}"
        )
        files = [c for c in mine if c.motion_checked]
        lines.append(
            f"- written results certified as the export reads them: "
            f"{sum(c.file_certified for c in files)} of {len(files)}"
        )
        missed = sum(c.stop_missed for c in mine)
        lines.append(f"- unavoidable where the slower search finds a stop: {missed}")
        lines.append("")
    return "\n".join(lines)


def figure(cases: list[Case]) -> bytes:
    """Latency per outcome and version; the continuation against planning from rest."""
    import io

    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), dpi=90, layout="constrained")
    ax, bx = fig.subplots(1, 2)
    labels, data = [], []
    for version in (1, 2):
        for outcome in Outcome:
            values = [
                c.latency_s * 1e3
                for c in cases
                if c.version == version and c.outcome == outcome.value
            ]
            if values:
                labels.append(f"v{version} {outcome.value}")
                data.append(values)
    if data:
        ax.boxplot(data, tick_labels=labels)
        ax.tick_params(axis="x", labelrotation=35)
    ax.set_yscale("log")
    ax.set_ylabel("replanning latency [ms]")
    for version, colour in ((1, "tab:purple"), (2, "tab:green")):
        ratio = [
            c.continuation_s / c.rest_s
            for c in cases
            if c.version == version and c.outcome == "continued" and c.rest_s == c.rest_s
        ]
        if ratio:
            bx.hist(ratio, bins=20, alpha=0.6, color=colour, label=f"version {version}")
    bx.axvline(1.0, color="k", lw=0.8)
    bx.set_xlabel("continuation / motion from rest at the junction")
    bx.set_ylabel("cases")
    bx.legend()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def main(count: int, seed: int, out: Path) -> int:
    """Run, write the files, print the summary; exit status 1 when a check fails."""
    cases = run(count, seed, keep=out / "cases")
    out.mkdir(parents=True, exist_ok=True)
    rows = [asdict(c) for c in cases]
    (out / "replan.json").write_text(json.dumps(rows, indent=1, allow_nan=True))
    text = summary(cases)
    (out / "replan.md").write_text(text + "\n")
    (out / "replan.png").write_bytes(figure(cases))
    print(text)
    bad = [c for c in cases if c.motion_checked and not (c.clearance_m >= -1e-6 and c.rates_ok)]
    bad += [c for c in cases if c.stop_missed]
    return 1 if bad else 0
