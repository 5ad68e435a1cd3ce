"""Shortening a roadmap path: batches of paths give what each path gives alone, and the class
guard holds."""

import numpy as np
import pytest

from tpp import NoPathError, free_space, plan
from tpp.core.holes import holes_of
from tpp.core.waypoints import path_length, shortcut, shortcut_many, tighten, tighten_many


def _raw_paths(scenarios, k):
    """Per scenario with holes: its free space, holes and the raw roadmap paths of up to ``k``
    classes (as alternatives are made from)."""
    out = []
    for s in scenarios:
        holes = holes_of(s)
        if not len(holes):
            continue
        try:
            result = plan(s, alternatives=k)
        except NoPathError:
            continue
        raws = [a.raw_points for a in result.alternatives]
        out.append((free_space(s), holes, raws))
    return out


@pytest.fixture(scope="module")
def cases(generated):
    return _raw_paths(generated[:40], 4)


@pytest.mark.parametrize("guarded", [False, True])
@pytest.mark.parametrize("window", [None, 24])
def test_a_batch_of_shortcuts_equals_each_shortcut_alone(cases, guarded, window):
    compared = 0
    for space, holes, raws in cases:
        guard = holes if guarded else None
        together = shortcut_many(raws, space.checker, guard=guard, window=window)
        for raw, batched in zip(raws, together, strict=True):
            alone = shortcut(raw, space.checker, guard=guard, window=window)
            np.testing.assert_array_equal(batched, alone)
            compared += 1
    assert compared > 40


@pytest.mark.parametrize("guarded", [False, True])
def test_a_batch_tightened_equals_each_path_tightened_alone(cases, guarded):
    compared = changed = 0
    for space, holes, raws in cases:
        guard = holes if guarded else None
        short = shortcut_many(raws, space.checker, guard=guard)
        together = tighten_many(short, space.checker, rounds=3, guard=guard, min_turn_rad=0.15)
        for path, batched in zip(short, together, strict=True):
            alone = tighten(path, space.checker, rounds=3, guard=guard, min_turn_rad=0.15)
            np.testing.assert_array_equal(batched, alone)
            compared += 1
            changed += path_length(batched) < path_length(path) - 1e-9
    assert compared > 40
    assert changed > compared // 2  # tightening did something to most of them


def test_shortened_paths_are_free_no_longer_and_keep_their_class(cases):
    for space, holes, raws in cases:
        short = shortcut_many(raws, space.checker, guard=holes, window=24)
        tight = tighten_many(short, space.checker, rounds=3, guard=holes, min_turn_rad=0.15)
        for raw, path in zip(raws, tight, strict=True):
            assert space.checker.polyline_free(path)
            assert path_length(path) <= path_length(raw) + 1e-12
            assert holes.signature(path) == holes.signature(raw)
            np.testing.assert_array_equal(path[0], raw[0])
            np.testing.assert_array_equal(path[-1], raw[-1])
