"""Result files planned once per session for the export tests: the default scenario (version 1),
a version-2 scene and the standard cycle, each written by the command line."""

from pathlib import Path

import pytest

from optimization.app.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


@pytest.fixture(scope="session")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    files = {}
    for name in ("default", "arm_post", "cycle_standard"):
        target = out / f"{name}.json"
        assert main(["plan", str(EXAMPLES / f"{name}.json"), "--out", str(target), "--quiet"]) == 0
        files[name] = target
    return files
