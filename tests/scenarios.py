"""Scenarios shared by the test packages."""

from tpp.scenario import Circle, MapSpec, Polygon, Rectangle, Scenario


def spec_example() -> Scenario:
    """The example scenario of ``shared/spec/interface.md`` (without its map image)."""
    return Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=0.04,
        start=(0.15, 0.15),
        goal=(0.42, 0.33),
        obstacles=(
            Circle((0.30, 0.30), 0.04),
            Rectangle((0.45, 0.15), (0.08, 0.05), 0.3),
            Polygon(((0.10, 0.40), (0.18, 0.42), (0.14, 0.50))),
        ),
        name="example",
    )
