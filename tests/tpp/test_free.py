"""One definition of "free": the point test, its explanation and the segment test agree."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from scara import Scara, fk, jacobian, reachable
from tpp.core.grid import Grid
from tpp.plane.free import FreeChecker, annulus_decides, why_not_free
from tpp.problem.scenario import Circle, MapSpec, Polygon, Rectangle, Scenario
from tpp.tolerances import HARD_TOL_M

ROBOT = Scara()
PAPER_MAP = MapSpec(size=(0.6, 0.6), resolution_m=0.01)
BIG_MAP = MapSpec(size=(1.4, 1.4), resolution_m=0.01, origin=(-0.7, -0.7))  # holds the workspace
OBSTACLES = (
    Circle((0.3, 0.3), 0.04),
    Rectangle((0.45, 0.15), (0.08, 0.05), 0.3),
    Polygon(((0.1, 0.4), (0.18, 0.42), (0.14, 0.5))),
    Circle((-0.4, -0.1), 0.05),
    Rectangle((-0.3, 0.45), (0.1, 0.04), -0.7),
)


def scenario_on(spec: MapSpec, obstacles: tuple = OBSTACLES) -> Scenario:
    return Scenario(
        map=spec, safety_margin_m=0.04, start=(0.0, 0.0), goal=(0.0, 0.0), obstacles=obstacles
    )


def jitter(points: np.ndarray, rng: np.random.Generator, scale_m: float = 2e-6) -> np.ndarray:
    """Move each point ``(N, 2)`` by up to ``scale_m`` in a random direction."""
    angle = rng.uniform(0.0, 2.0 * math.pi, points.shape[0])
    d = rng.uniform(0.0, scale_m, points.shape[0])
    return points + np.stack([d * np.cos(angle), d * np.sin(angle)], axis=1)


def near_limits(spec: MapSpec, rng: np.random.Generator, n: int = 400) -> np.ndarray:
    """Points within 2e-6 m of the map sides, both reach circles and the joint-limit arcs."""
    (x0, y0), (w, h) = spec.origin, spec.size
    t = rng.uniform(0.0, 1.0, n)
    sides = [
        np.stack([np.full(n, x0), y0 + t * h], 1),
        np.stack([np.full(n, x0 + w), y0 + t * h], 1),
        np.stack([x0 + t * w, np.full(n, y0)], 1),
        np.stack([x0 + t * w, np.full(n, y0 + h)], 1),
    ]
    circles = []
    for radius in (ROBOT.r_min_m, ROBOT.r_max_m):
        a = rng.uniform(-math.pi, math.pi, 4 * n)
        circles.append(radius * np.stack([np.cos(a), np.sin(a)], 1))
    joints = []
    for t1 in ROBOT.q_min[0], ROBOT.q_max[0]:  # the joint-1 limits, on both elbow branches
        t2 = rng.uniform(ROBOT.q_min[1], ROBOT.q_max[1], 4 * n)
        joints.append(fk(ROBOT, np.stack([np.full_like(t2, t1), t2], 1)))
    return jitter(np.concatenate([*sides, *circles, *joints]), rng)


def random_points(spec: MapSpec, rng: np.random.Generator, n: int = 1500) -> np.ndarray:
    """Uniform points over the map widened by 1 cm."""
    (x0, y0), (w, h) = spec.origin, spec.size
    x = rng.uniform(x0 - 0.01, x0 + w + 0.01, n)
    return np.stack([x, rng.uniform(y0 - 0.01, y0 + h + 0.01, n)], 1)


@pytest.mark.parametrize("spec", [PAPER_MAP, BIG_MAP], ids=["paper-map", "joint-limits-cross"])
def test_points_free_and_why_not_free_agree(spec):
    rng = np.random.default_rng(2023)
    scenario = scenario_on(spec)
    checker = FreeChecker.from_scenario(scenario, ROBOT)
    assert checker.sector_check == (spec is BIG_MAP)
    edges = near_limits(spec, rng)
    points = np.concatenate([edges, random_points(spec, rng)])
    free = checker.points_free(points)
    for k, (p, ok) in enumerate(zip(points, free, strict=True)):
        reason = checker.why_not_free(p)
        assert ok == (reason is None), f"point {k} {tuple(p)!r}: points_free {ok}, {reason!r}"
    # The points straddle the limits: both verdicts occur close to them.
    near = free[: edges.shape[0]]
    assert near.any() and not near.all()
    for p in points[::97]:
        assert why_not_free(scenario, tuple(p)) == checker.why_not_free(p)


@pytest.mark.parametrize("spec", [PAPER_MAP, BIG_MAP], ids=["paper-map", "joint-limits-cross"])
def test_a_segment_of_length_zero_is_free_where_its_point_is(spec):
    rng = np.random.default_rng(90211)
    checker = FreeChecker.from_scenario(scenario_on(spec), ROBOT)
    points = np.concatenate([near_limits(spec, rng, n=200), random_points(spec, rng, n=500)])
    segments = checker.segments_free(points, points)
    np.testing.assert_array_equal(segments, checker.points_free(points))


def outward(t1: float, t2: float) -> tuple[np.ndarray, np.ndarray]:
    """A point of the joint-1 limit arc and the unit normal there that leaves the workspace."""
    p0 = fk(ROBOT, np.array([t1, t2]))
    n = np.array([math.cos(t1 + t2), math.sin(t1 + t2)])  # radial from the elbow
    if reachable(ROBOT, p0 + 1e-4 * n):
        n = -n
    assert not reachable(ROBOT, p0 + 1e-4 * n) and reachable(ROBOT, p0 - 1e-4 * n)
    return p0, n


def limit_cases() -> list[tuple[str, MapSpec, np.ndarray, np.ndarray, str]]:
    """(name, map, a point on a hard limit, the unit normal leaving it, expected message)."""
    diagonal = np.array([math.sqrt(0.5), math.sqrt(0.5)])
    cases = []
    for spec, tag in ((PAPER_MAP, "paper"), (BIG_MAP, "big")):
        cases += [
            (f"outer-circle-{tag}", spec, ROBOT.r_max_m * diagonal, diagonal, "radius"),
            (f"inner-circle-{tag}", spec, ROBOT.r_min_m * diagonal, -diagonal, "radius"),
        ]
    for t1 in ROBOT.q_max[0], ROBOT.q_min[0]:
        p0, n = outward(t1, math.radians(60.0) * math.copysign(1.0, t1))
        cases.append((f"joint1-{t1:+.2f}", BIG_MAP, p0, n, "joint angles beyond the limits"))
    cases.append(("map-side", PAPER_MAP, np.array([0.6, 0.2]), np.array([1.0, 0.0]), "outside"))
    return cases


LIMIT_CASES = limit_cases()


@pytest.mark.parametrize(
    ("name", "spec", "p0", "n", "message"), LIMIT_CASES, ids=[c[0] for c in LIMIT_CASES]
)
def test_every_hard_limit_has_the_one_tolerance(name, spec, p0, n, message):
    checker = FreeChecker.from_scenario(scenario_on(spec, obstacles=()), ROBOT)
    inside, outside = p0 + 0.9 * HARD_TOL_M * n, p0 + 1.1 * HARD_TOL_M * n
    assert checker.points_free(inside), name
    assert checker.why_not_free(inside) is None, name
    assert not checker.points_free(outside), name
    assert message in (checker.why_not_free(outside) or ""), name


def distance_to_workspace(p: np.ndarray) -> float:
    """Distance from ``p`` to the joint box's image: dense joint samples, then a local solve."""
    q1 = np.linspace(ROBOT.q_min[0], ROBOT.q_max[0], 201)
    q2 = np.linspace(ROBOT.q_min[1], ROBOT.q_max[1], 201)
    q = np.stack(np.meshgrid(q1, q2), axis=-1).reshape(-1, 2)
    d2 = np.sum((fk(ROBOT, q) - p) ** 2, axis=1)
    bounds = list(zip(ROBOT.q_min, ROBOT.q_max, strict=True))

    def cost(x: np.ndarray) -> tuple[float, np.ndarray]:  # in um^2, and its gradient
        e = (fk(ROBOT, x) - p) * 1e6
        return float(e @ e), 2e6 * jacobian(ROBOT, x).T @ e

    best = math.inf
    for start in q[np.argsort(d2)[:3]]:
        result = minimize(
            cost, start, jac=True, method="L-BFGS-B", bounds=bounds, options={"ftol": 1e-15}
        )
        best = min(best, math.sqrt(result.fun) * 1e-6)
    return best


def test_reach_test_matches_an_optimiser_near_the_joint_limits():
    rng = np.random.default_rng(7)
    checker = FreeChecker.from_scenario(scenario_on(BIG_MAP, obstacles=()), ROBOT)
    points = near_limits(BIG_MAP, rng, n=40)[-320:]  # the joint-limit arcs
    points = points[~reachable(ROBOT, points)][:40]
    got = checker.in_reach(points)
    want = np.array([distance_to_workspace(p) for p in points])
    decided = np.abs(want - HARD_TOL_M) > 1e-9
    assert np.count_nonzero(decided & (want <= HARD_TOL_M)) >= 5
    assert np.count_nonzero(decided & (want > HARD_TOL_M)) >= 5
    bad = np.nonzero(decided & (got != (want <= HARD_TOL_M)))[0]
    assert bad.size == 0, f"{points[bad]!r}: in_reach {got[bad]}, distance {want[bad]} m"


@pytest.mark.parametrize(
    "robot",
    [
        Scara(),
        Scara(l1_m=0.3, l2_m=0.35),
        Scara(q_min=(math.radians(-120), math.radians(-170)), q_max=(math.radians(170), 1.5)),
    ],
    ids=["default", "long-forearm", "asymmetric"],
)
@pytest.mark.parametrize(
    "spec",
    [
        PAPER_MAP,
        MapSpec(size=(0.6, 0.6), resolution_m=0.01, origin=(-0.6, 0.0)),
        MapSpec(size=(0.6, 1.2), resolution_m=0.01, origin=(0.0, -0.6)),
        MapSpec(size=(0.5, 0.4), resolution_m=0.01, origin=(-0.5, -0.45)),
        BIG_MAP,
    ],
    ids=["first-quadrant", "second-quadrant", "right-half", "third-quadrant", "whole"],
)
def test_the_annulus_decides_only_where_every_annulus_point_is_reachable(robot, spec):
    if not annulus_decides(robot, Grid.from_map(spec)):
        return
    rng = np.random.default_rng(11)
    (x0, y0), (w, h) = spec.origin, spec.size
    p = np.stack([rng.uniform(x0, x0 + w, 20000), rng.uniform(y0, y0 + h, 20000)], 1)
    r = np.hypot(p[:, 0], p[:, 1])
    p = p[(r >= robot.r_min_m + 1e-9) & (r <= robot.r_max_m - 1e-9)]
    assert reachable(robot, p).all()
