"""Version-2 scenes with known answers, shared by the tests of the whole arm."""

import math

from tpp.problem.scenario import Circle, MapSpec, Rectangle
from tpp.problem.scenario3d import Scenario3D

MAP = MapSpec(size=(0.7, 0.7), resolution_m=0.01)


def polar(r, deg, z):
    a = math.radians(deg)
    return (round(r * math.cos(a), 6), round(r * math.sin(a), 6), z)


def low_block(height):
    """A block across the tool's way from (0.5, 0.15) to (0.15, 0.5), tip at 5 cm: lifting over
    it pays while it is low, going around once it is tall."""
    return Scenario3D(
        map=MAP,
        safety_margin_m=0.02,
        start=(0.5, 0.15, 0.05),
        goal=(0.15, 0.5, 0.05),
        obstacles=(Rectangle((0.37, 0.37), (0.16, 0.05), -math.pi / 4, height_m=height),),
    )


def column_under_link2():
    """A tall column at radius 0.5 m between start and goal at radius 0.62 m: the tool point
    passes 0.09 m from it, link 2 (elbow at 0.35 m to the tip) sweeps over it."""
    return Scenario3D(
        map=MAP,
        safety_margin_m=0.02,
        start=polar(0.62, 12.0, 0.1),
        goal=polar(0.62, 62.0, 0.1),
        obstacles=(Circle(polar(0.5, 37.0, 0.0)[:2], 0.03, height_m=0.5, id="column"),),
    )


def tall_under_link1(with_post=True):
    """A post taller than link 1's bottom (0.38 m) within link 1's reach: from the tool at 5 deg
    to 85 deg (radius 0.5 m), theta1 sweeps -31..49 deg on elbow +1 and 41..121 deg on elbow
    -1; the post at 95 deg, 0.3 m out, lies in the second sweep only."""
    post = (Circle(polar(0.3, 95.0, 0.0)[:2], 0.03, height_m=0.42, id="post"),)
    return Scenario3D(
        map=MAP,
        safety_margin_m=0.02,
        start=polar(0.5, 5.0, 0.1),
        goal=polar(0.5, 85.0, 0.1),
        obstacles=post if with_post else (),
    )


__all__ = ["MAP", "column_under_link2", "low_block", "polar", "tall_under_link1"]
