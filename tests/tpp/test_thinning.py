"""The compiled Zhang-Suen thinning against scikit-image's, pixel for pixel."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage
from skimage.morphology import skeletonize

from scara import Scara
from tpp.core.thinning import skeleton
from tpp.generate.plane import random_scenarios
from tpp.plane.space import free_space
from tpp.problem.scenario import MapSpec


@settings(max_examples=300, deadline=None)
@given(image=arrays(np.bool_, st.tuples(st.integers(1, 40), st.integers(1, 40))))
def test_random_images_thin_as_scikit_image_does(image: np.ndarray) -> None:
    np.testing.assert_array_equal(skeleton(image), skeletonize(image))


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), fill=st.floats(0.5, 0.99))
def test_thick_blobs_thin_as_scikit_image_does(seed: int, fill: float) -> None:
    """Thick shapes (many sub-iterations, holes, thin necks), where the border tracking matters."""
    rng = np.random.default_rng(seed)
    image = ndimage.binary_opening(rng.random((60, 70)) < fill, iterations=2)
    image[rng.random(image.shape) < 0.01] = False  # pin-holes
    np.testing.assert_array_equal(skeleton(image), skeletonize(image))


@pytest.mark.parametrize("resolution_m", [0.01, 0.002])
def test_scenario_free_space_thins_as_scikit_image_does(resolution_m: float) -> None:
    robot = Scara()
    for scenario in random_scenarios(3, seed=2023):
        fine = dataclasses.replace(
            scenario, map=MapSpec(size=scenario.map.size, resolution_m=resolution_m)
        )
        free = np.pad(free_space(fine, robot).free, 1)
        np.testing.assert_array_equal(skeleton(free), skeletonize(free))


def test_empty_and_full_images() -> None:
    for image in (np.zeros((5, 7), bool), np.ones((5, 7), bool), np.ones((1, 1), bool)):
        np.testing.assert_array_equal(skeleton(image), skeletonize(image))


def test_a_small_plane_plan_does_not_start_numba() -> None:
    """numba costs a process about 0.6 s to start: the plane's default grid thins with
    scikit-image's equal loop and never imports it (the command line's start-up)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from tpp import Method, load_scenario, plan_path\n"
        "plan_path(load_scenario('examples/scenarios/default.json'), Method.TPP)\n"
        "assert 'numba' not in sys.modules, 'numba was imported'\n"
    )
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    assert done.returncode == 0, done.stderr


def test_the_roadmap_skeleton_is_the_same_either_way(monkeypatch: pytest.MonkeyPatch) -> None:
    import tpp.core.roadmap as roadmap

    robot = Scara()
    scenario = random_scenarios(1, seed=7)[0]
    space = free_space(scenario, robot)
    monkeypatch.setattr(roadmap, "COMPILED_THINNING_FROM", 0)
    compiled = roadmap.skeleton_roadmap(space)
    monkeypatch.setattr(roadmap, "COMPILED_THINNING_FROM", 10**12)
    monkeypatch.setattr(roadmap, "_numba_started", lambda: False)
    plain = roadmap.skeleton_roadmap(space)
    np.testing.assert_array_equal(compiled, plain)
