"""The paper's constants in one place: Batista et al. (2023), tables 3, 4 and 5.

Everything the toolkit takes from the paper to reproduce its experiment lives here: the scenario
parameters of table 3 (used by :mod:`tpp.generate.plane`), the published results of tables 4 and 5
(printed beside ours by the benchmarks), and the timing convention under which the paper-style
joint metrics are computed (:mod:`tpp.metrics`).

References
----------
Batista, J. et al. (2023), topological path planning for SCARA robots (``shared/reference`` of
the project): table 3 (scenario parameters), table 4 (path metrics, mean +- std over 100
scenarios), table 5 (energy, mean +- std).
"""

from __future__ import annotations

from dataclasses import dataclass

from tpp.problem.scenario import MapSpec

__all__ = [
    "SECONDS_PER_POINT",
    "TABLE3_MAP",
    "TABLE3_MARGIN_M",
    "TABLE3_OBSTACLES",
    "TABLE3_SCENARIOS",
    "TABLE3_START",
    "TABLE4",
    "PaperFigure",
    "PaperRow",
]

#: Table 3: a 60 cm x 60 cm grid with 1 cm cells.
TABLE3_MAP = MapSpec(size=(0.60, 0.60), resolution_m=0.01)
#: Table 3: the start, fixed at (15 cm, 15 cm) [m].
TABLE3_START = (0.15, 0.15)
#: Table 3: the safety margin, half the tool's diameter [m].
TABLE3_MARGIN_M = 0.04
#: Table 3: obstacles per scenario, of different shapes.
TABLE3_OBSTACLES = 6
#: Table 3: the number of random scenarios.
TABLE3_SCENARIOS = 100

#: The paper does not say how it timed its paths. Here its path points are read as joint
#: set-points this far apart, derivatives by finite differences; this reproduces the paper's
#: magnitudes (max jerk of a few to ~10 deg/s^3, acceleration std of a few deg/s^2) [s].
SECONDS_PER_POINT = 1.0


@dataclass(frozen=True)
class PaperFigure:
    """A published ``mean +- std`` over the paper's 100 scenarios."""

    mean: float
    std: float


@dataclass(frozen=True)
class PaperRow:
    """One method's row of tables 4 and 5 (the paper's units)."""

    distance_cm: PaperFigure
    points: PaperFigure
    max_jerk_deg_s3: PaperFigure
    accel_std_deg_s2: PaperFigure
    compute_time_s: PaperFigure
    energy_kwh: PaperFigure  # table 5, from the paper's Eq. 6-7 torques


def _row(*pairs: tuple[float, float]) -> PaperRow:
    return PaperRow(*(PaperFigure(m, s) for m, s in pairs))


#: Tables 4 and 5 by method (``prm``, ``tpp-star``, ``tpp``).
TABLE4: dict[str, PaperRow] = {
    "prm": _row(
        (43.03, 6.87), (13.80, 2.05), (10.91, 2.81), (3.35, 0.57), (2.26, 0.82), (0.028, 0.0084)
    ),
    "tpp-star": _row(
        (45.90, 6.48), (14.52, 1.91), (9.05, 4.01), (2.87, 0.55), (2.75, 0.52), (0.030, 0.0095)
    ),
    "tpp": _row(
        (42.86, 6.29), (13.42, 1.82), (7.91, 3.22), (2.69, 0.57), (5.37, 1.82), (0.029, 0.0092)
    ),
}
