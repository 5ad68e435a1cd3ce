"""Version-2 map images of any shape become solids: rings of dark pixels (a hollow square, any
enclosed hole) load, plan, and their prisms cover exactly the dark pixels (issue 21's first
defect: about a third of random occupancy images crashed the loader)."""

import json

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from scara import Scara
from scara.bodies import MOVING_BODIES, body_distances
from tpp import plan_path
from tpp.cspace.checker import prisms_of
from tpp.load import load_scenario
from tpp.problem.scenario import MapSpec
from tpp.problem.scenario3d import Scenario3D

RES = 0.01
ROBOT = Scara()


def footprint(prism):
    return shapely.Polygon(prism.vertices_m)


def dark_area(occ):
    return float(occ.sum()) * RES * RES


def scene(occ):
    rows, cols = occ.shape
    return Scenario3D(
        map=MapSpec(size=(cols * RES, rows * RES), resolution_m=RES),
        safety_margin_m=0.02,
        start=(0.5, 0.15, 0.1),
        goal=(0.15, 0.5, 0.1),
        map_image="image.png",
        occupancy=occ,
        map_image_height_m=0.1,
    )


def hollow():
    occ = np.zeros((70, 70), dtype=bool)
    occ[40:50, 10:20] = True
    occ[43:47, 13:17] = False  # the hole: white pixels inside a ring of dark ones
    return occ


def test_a_hollow_square_loads_and_plans_and_its_hole_is_free(tmp_path):
    occ = hollow()
    Image.fromarray(np.where(occ, 0, 255).astype(np.uint8)).save(tmp_path / "ring.png")
    doc = {
        "version": 2,
        "map": {"size": [0.7, 0.7], "resolution": RES},
        "safety_margin": 0.02,
        "start": [0.5, 0.15, 0.1],
        "goal": [0.15, 0.5, 0.1],
        "obstacles": [],
        "map_image": "ring.png",
        "map_image_height": 0.1,
    }
    (tmp_path / "ring.json").write_text(json.dumps(doc))
    scenario = load_scenario(tmp_path / "ring.json")
    prisms = prisms_of(scenario)
    union = shapely.union_all([footprint(p) for p in prisms])
    assert abs(union.area - dark_area(occ)) < 1e-9
    # The hole's centre (row 45, column 15: x = 0.155, y = 0.245) is in no prism.
    assert not any(footprint(p).contains(shapely.Point(0.155, 0.245)) for p in prisms)
    assert plan_path(scenario).ok


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.2, 0.6))
def test_random_occupancy_images_become_prisms_of_exactly_their_dark_pixels(seed, density):
    rng = np.random.default_rng(seed)
    occ = np.zeros((70, 70), dtype=bool)
    occ[5:25, 5:25] = rng.random((20, 20)) < density  # holes aplenty, away from the base
    scenario = scene(occ)
    prisms = prisms_of(scenario)
    if not occ.any():
        assert prisms == ()
        return
    pieces = [footprint(p) for p in prisms]
    assert all(p.is_valid and p.area > 0 for p in pieces)
    union = shapely.union_all(pieces)
    assert abs(union.area - dark_area(occ)) < 1e-9
    assert abs(sum(p.area for p in pieces) - dark_area(occ)) < 1e-9  # no overlaps
    # A configuration's distances are defined for every body against every prism.
    q = np.array([[0.3, 1.0, 0.1]])
    for body in MOVING_BODIES:
        assert np.all(np.isfinite(body_distances(ROBOT, q, prisms)[body]))
