"""The motions replanned by these tests, planned once per session by the command line (the
default scenario, version 1; the arm among a post, version 2), and the changed cells."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from optimization.app.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


@pytest.fixture(scope="session")
def planned(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("planned")
    files = {}
    for name in ("default", "arm_post"):
        target = out / f"{name}.json"
        assert main(["plan", str(EXAMPLES / f"{name}.json"), "--out", str(target), "--quiet"]) == 0
        files[name] = target
    return files


def read(path: Path) -> dict[str, Any]:
    return dict(json.loads(path.read_text()))


def with_obstacles(doc: dict[str, Any], *extra: dict[str, Any]) -> dict[str, Any]:
    """The scenario of result ``doc`` with ``extra`` obstacles added."""
    scenario = copy.deepcopy(doc["scenario"])
    scenario["obstacles"] = [*scenario.get("obstacles", []), *extra]
    return dict(scenario)


def ring(cx: float, cy: float, half: float, wall: float = 0.01) -> list[dict[str, Any]]:
    """Four walls around ``(cx, cy)``, ``half`` from it: what is inside is shut in."""
    sides = [
        (cx, cy + half + wall / 2, 2 * half + 2 * wall, wall),
        (cx, cy - half - wall / 2, 2 * half + 2 * wall, wall),
        (cx - half - wall / 2, cy, wall, 2 * half),
        (cx + half + wall / 2, cy, wall, 2 * half),
    ]
    return [
        {"type": "rectangle", "center": [x, y], "size": [sx, sy], "id": f"wall_{i}"}
        for i, (x, y, sx, sy) in enumerate(sides)
    ]


@pytest.fixture(scope="session")
def cycle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The standard pick-and-place cycle, planned by the command line."""
    target = tmp_path_factory.mktemp("planned") / "cycle_standard.json"
    scenario = str(EXAMPLES / "cycle_standard.json")
    assert main(["plan", scenario, "--out", str(target), "--quiet"]) == 0
    return target
