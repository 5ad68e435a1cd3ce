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


def _doc(name, start, goal, obstacles, **extra):
    """A version-2 scenario file's object on the 0.7 m map."""
    return {
        "version": 2,
        "name": name,
        "map": {"size": [0.7, 0.7], "resolution": 0.01},
        "safety_margin": 0.02,
        "start": list(start),
        "goal": list(goal),
        "obstacles": obstacles,
        **extra,
    }


#: The post of :func:`post_between`: taller than the quill's lowest reach (the tip is at most at
#: 0.22 m) and lower than link 2's bottom (0.32 m) by more than the margin.
POST = {"center": (0.315, 0.315), "radius": 0.03, "height": 0.26}


def post_between(**extra):
    """A post between start and goal (radius 0.47 m, 10 cm tip height) that the links pass over
    and the quill cannot: every motion passes it on the tool's left or on its right."""
    post = {"type": "circle", "center": list(POST["center"]), "radius": POST["radius"]}
    post.update(height=POST["height"], id="post")
    return _doc("post_between", (0.45, 0.15, 0.1), (0.15, 0.45, 0.1), [post], **extra)


def only_elbow_change():
    """Start on elbow +1 only and goal on elbow -1 only (the other branch's joint 1 is beyond its
    limit at each end): every motion changes branch through the straight arm."""
    doc = _doc("only_elbow_change", polar(0.5, 140.0, 0.1), polar(0.5, -140.0, 0.1), [])
    doc["map"] = {"size": [1.4, 1.4], "resolution": 0.01, "origin": [-0.7, -0.7]}
    return doc


def no_straight_arm():
    """A 0.45 m square map from the base: the straight arm's tool tip (0.65 m out) is never in
    it, so no motion changes branch; start and goal are free on both branches."""
    doc = _doc("no_straight_arm", (0.4, 0.1, 0.1), (0.1, 0.4, 0.1), [])
    doc["map"] = {"size": [0.45, 0.45], "resolution": 0.01}
    return doc


def flip_stations(gamma_deg=20.0, theta1_deg=45.0):
    """Two tool-tip points that the arm reaches with joint 1 at ``theta1_deg`` and joint 2 at
    +-``gamma_deg``: changing branch moves joint 2 alone, keeping it moves joint 1 (heavier)."""
    t1, g = math.radians(theta1_deg), math.radians(gamma_deg)
    l1, l2 = 0.35, 0.3
    return [
        (
            round(l1 * math.cos(t1) + l2 * math.cos(t1 + s * g), 6),
            round(l1 * math.sin(t1) + l2 * math.sin(t1 + s * g), 6),
        )
        for s in (1, -1)
    ]


def cycle_flip(closed=False):
    """An open pick-and-place cycle between :func:`flip_stations` with 3 kg after the pick, the
    first station on elbow +1: with the load, the leg is faster changing branch."""
    a, b = flip_stations()
    return {
        "version": 2,
        "name": "cycle_flip",
        "map": {"size": [0.7, 0.7], "resolution": 0.01},
        "safety_margin": 0.02,
        "obstacles": [],
        "start_elbow": 1,
        "cycle": {
            "stations": [
                {"id": "pick", "point": [*a, 0.05], "payload_after_kg": 3.0},
                {"id": "place", "point": [*b, 0.05], "payload_after_kg": 0.0},
            ],
            "depart_m": 0.02,
            "approach_m": 0.02,
            "closed": closed,
        },
    }


__all__ = [
    "MAP",
    "POST",
    "column_under_link2",
    "cycle_flip",
    "flip_stations",
    "low_block",
    "no_straight_arm",
    "only_elbow_change",
    "polar",
    "post_between",
    "tall_under_link1",
]
