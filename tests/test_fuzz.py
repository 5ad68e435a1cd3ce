"""Bad input never crashes: mutated scenario files either load or raise a one-line ScenarioError.

The files are the example scenarios of every format and the bad-scenario tests' ``BASE``, mutated
by :mod:`tests.fuzz_cases` (values replaced, keys deleted, added or repeated, lists changed,
numbers scaled or nudged, points put exactly on limits, the version switched, obstacle types
swapped, map images random or broken, bytes damaged). The loader (:func:`tpp.load_scenario`,
:func:`tpp.parse_scenario`) must return a scenario or raise :class:`~tpp.errors.ScenarioError`;
``scara-tpp plan`` must exit with a documented status, one ``error:`` line on bad input and no
result file unless it succeeded.

Hypothesis settings: the profile ``fuzz-default`` (a few hundred examples in all, the same on
every run, no example database); ``HYPOTHESIS_PROFILE=explore`` (the session profile of
``tests/conftest.py``) selects ``fuzz-explore``: twenty times the examples, drawn afresh. The
profiles are applied per test, so the session's profile is left as it is.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
import tracemalloc
import warnings
from datetime import timedelta
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, note, settings

import tpp.load
from optimization.app.cli import main
from tests.fuzz_cases import (
    KNOWN,
    SEEDS,
    Case,
    ContractViolation,
    Deep,
    blank_png,
    cases,
    check_contract,
    map_image,
)
from tpp import Scene, load_scenario, parse_scenario
from tpp.errors import ScenarioError

settings.register_profile(
    "fuzz-default",
    derandomize=True,
    database=None,
    deadline=timedelta(seconds=5),
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("fuzz-explore", settings.get_profile("fuzz-default"), derandomize=False)
_EXPLORE = os.environ.get("HYPOTHESIS_PROFILE") == "explore"
_PROFILE = settings.get_profile("fuzz-explore" if _EXPLORE else "fuzz-default")
_SCALE = 20 if _EXPLORE else 1


def fuzz(examples: int, **overrides: object) -> settings:
    """The fuzz profile with ``examples`` examples (twenty times as many when exploring)."""
    return settings(_PROFILE, max_examples=examples * _SCALE, **overrides)


def load_case(case: Case) -> Scene | ScenarioError:
    """Write ``case`` into a fresh directory and load it under the contract."""
    with tempfile.TemporaryDirectory() as directory:
        path = case.write(Path(directory))
        return check_contract(lambda: load_scenario(path))


# The harness itself ------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS, ids=[s[0] for s in SEEDS])
def test_every_seed_is_a_valid_scenario(seed):
    name, doc, images = seed
    assert isinstance(load_case(Case(seed=name, doc=doc, images=images)), Scene)


def test_the_contract_check_flags_every_other_exception_and_bad_messages():
    def raising(exc: Exception):
        def load():
            raise exc

        return load

    def warning():
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)

    for load in (
        raising(ValueError("x")),
        raising(IndexError(0)),
        raising(OverflowError()),
        warning,
        lambda: None,
        raising(ScenarioError("start: line one\nline two")),
        raising(ScenarioError("")),
    ):
        with pytest.raises(ContractViolation):
            check_contract(load)
    refused = check_contract(raising(ScenarioError("map.size[0]: must be > 0, got 0")))
    assert isinstance(refused, ScenarioError)


def test_the_fuzz_body_fails_on_a_planted_crash(monkeypatch):
    name, doc, images = SEEDS[0]

    def crash(scenario, robot):
        raise IndexError("planted")

    monkeypatch.setattr(tpp.load, "check_scenario", crash)
    with pytest.raises(ContractViolation, match="IndexError instead of ScenarioError: planted"):
        load_case(Case(seed=name, doc=doc, images=images))


# The breaches found so far, and the loader's memory -----------------------------------------------
@pytest.mark.parametrize("case", [c for _, c in KNOWN], ids=[i for i, _ in KNOWN])
def test_the_breaches_found_so_far_are_refused_naming_the_field(case):
    assert isinstance(load_case(case), ScenarioError), case


@pytest.mark.parametrize("key", ["name", "start", "map", "obstacles", "colour"])
def test_arrays_nested_as_deep_as_the_decoder_reaches_are_refused(key):
    # The decoder's reach and the messages' depth differ by a few frames: try every depth near it.
    name, doc, _ = SEEDS[0]
    for margin in range(60):
        refused = load_case(Case(seed=name, doc={**doc, key: Deep(margin)}))
        assert isinstance(refused, ScenarioError), f"{key} nested to the stack limit less {margin}"


def test_a_small_png_of_millions_of_pixels_is_refused_without_decoding_it():
    # 9 kB of file claiming 4000 x 4000 pixels for a map of 60 x 60 cells: its size alone tells
    # that it is not the map's, and decoding it first takes hundreds of megabytes.
    name, doc, _ = SEEDS[0]
    case = Case(
        seed=name, doc={**doc, "map_image": "map.png"}, images={"map.png": blank_png(4000, 4000)}
    )
    load_case(Case(seed=name, doc=doc))  # the imports and caches, before measuring
    tracemalloc.start()
    try:
        refused = load_case(case)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert isinstance(refused, ScenarioError) and str(refused).startswith("map_image:")
    assert peak < 32 * 2**20, f"peak {peak / 2**20:.0f} MiB to refuse a 9 kB image"


# The loader --------------------------------------------------------------------------------------
@fuzz(250)
@given(case=cases())
def test_load_scenario_returns_a_scenario_or_raises_scenario_error(case):
    note(repr(case))
    load_case(case)


@fuzz(150)
@given(case=cases(damage=False))
def test_parse_scenario_returns_a_scenario_or_raises_and_leaves_its_input_alone(case):
    note(repr(case))
    try:
        obj = json.loads(case.text())
    except (ValueError, RecursionError):  # past the decoder's limits: load_scenario's part
        assume(False)
    before = repr(obj)
    with tempfile.TemporaryDirectory() as directory:
        case.write(Path(directory))
        check_contract(lambda: parse_scenario(obj, base_dir=directory))
    assert repr(obj) == before, "parse_scenario modified its input"


@fuzz(100)
@given(case=cases(max_steps=2, first=map_image))
def test_random_and_broken_map_images_load_or_raise_scenario_error(case):
    note(repr(case))
    load_case(case)


# The command line --------------------------------------------------------------------------------
@fuzz(40, deadline=timedelta(seconds=30))
@given(case=cases(max_steps=3))
def test_plan_exits_with_a_documented_status_and_writes_nothing_on_error(case):
    note(repr(case))
    with tempfile.TemporaryDirectory() as directory:
        path = case.write(Path(directory))
        out = Path(directory) / "result.json"
        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            status = main(["plan", str(path), "--no-optimize", "--out", str(out)])
        err = stderr.getvalue()
        # 0 ok, 1 no certified trajectory, 2 bad input, 3 no collision-free path.
        assert status in (0, 1, 2, 3), (status, err)
        assert "Traceback" not in err
        if status == 2:
            lines = err.splitlines()
            assert len(lines) == 1 and lines[0].startswith("error:"), err
        if status != 0:
            assert not out.exists(), f"exit {status} wrote {out.name}"
        else:
            json.loads(out.read_text(encoding="utf-8"))
