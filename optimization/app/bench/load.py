"""Loading time of large scenario files, median of several runs (``scara-tpp bench load``).

The loader must be linear in the file's size (``docs/formats.md``, "Bad input"): the files here
hold 1 000 and 10 000 obstacles (the most a file may list) in versions 1 and 2 and as a cycle, and
one repeated key among 30 000. Each is loaded ``runs`` times in this process with
:func:`tpp.load_scenario` (JSON decoding, every check, the version-2 base and end tests); the
table gives the medians and, per kind, the ratio of the time per obstacle at 10 000 to that at
1 000 (about 1 when linear).
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from tpp import ScenarioError, load_scenario
from tpp.problem.sections import MAX_OBSTACLES

__all__ = ["main", "many_obstacles"]

#: Obstacle counts timed, the largest the format's limit.
COUNTS = (1_000, MAX_OBSTACLES)
#: Keys of the file with one key given twice.
DUPLICATE_KEYS = 30_000


def many_obstacles(count: int, kind: str, seed: int = 2023) -> dict[str, Any]:
    """A valid scenario document with ``count`` small squares off the tool's way: ``kind`` is
    ``"v1"``, ``"v2"`` (5 cm tall) or ``"cycle"`` (version 2 with two stations)."""
    rng = np.random.default_rng(seed)
    centers = np.column_stack([rng.uniform(0.25, 0.55, count), rng.uniform(-0.3, 0.3, count)])
    obstacles = []
    for i, (x, y) in enumerate(centers.tolist()):
        item: dict[str, Any] = {
            "id": f"o{i}",
            "type": "rectangle",
            "center": [x, y],
            "size": [0.002, 0.002],
        }
        if kind != "v1":
            item["height"] = 0.05
        obstacles.append(item)
    doc: dict[str, Any] = {
        "version": 1 if kind == "v1" else 2,
        "map": {"origin": [-0.6, -0.6], "size": [1.2, 1.2], "resolution": 0.005},
        "safety_margin": 0.001,
        "obstacles": obstacles,
    }
    if kind == "v1":
        doc.update(start=[0.0, 0.45], goal=[0.0, -0.45])
    elif kind == "v2":
        doc.update(start=[0.0, 0.45, 0.1], goal=[0.0, -0.45, 0.1])
    else:
        doc["cycle"] = {
            "stations": [
                {"id": f"s{k}", "point": [x, y, 0.1]}
                for k, (x, y) in enumerate([(0.0, 0.45), (0.0, -0.45), (-0.3, 0.3), (-0.3, -0.3)])
            ],
            "depart_m": 0.02,
            "approach_m": 0.02,
        }
    return doc


def _duplicate_keys_text() -> str:
    """A version-1 document of ``DUPLICATE_KEYS`` top-level keys, one of them given twice (as
    text: a dict cannot hold a key twice)."""
    keys = "".join(f', "k{i}": {i}' for i in range(DUPLICATE_KEYS - 2))
    return '{"version": 1' + keys + ', "k7": 0}'


def _median_load(path: Path, runs: int) -> tuple[float, str]:
    """Median seconds of ``runs`` loads, and what loading said (ok or the error)."""
    times, said = [], "loaded"
    for _ in range(runs):
        t0 = time.perf_counter()
        try:
            load_scenario(path)
        except ScenarioError as exc:
            said = f"refused: {str(exc)[:60]}"
        times.append(time.perf_counter() - t0)
    return statistics.median(times), said


def main(runs: int = 7) -> int:
    """Write the files to a temporary directory, load each ``runs`` times, print the table."""
    rows: list[tuple[str, float, str]] = []
    per: dict[tuple[str, int], float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in ("v1", "v2", "cycle"):
            for count in COUNTS:
                path = Path(tmp) / f"{kind}-{count}.json"
                path.write_text(json.dumps(many_obstacles(count, kind)), encoding="utf-8")
                median, said = _median_load(path, runs)
                per[kind, count] = median / count
                rows.append((f"{kind}, {count:,} obstacles", median, said))
        path = Path(tmp) / "keys.json"
        path.write_text(_duplicate_keys_text(), encoding="utf-8")
        median, said = _median_load(path, runs)
        rows.append((f"{DUPLICATE_KEYS:,} keys, one twice", median, said))
    print(f"loading time, median of {runs} runs (tpp.load_scenario)")
    print(f"{'file':<28} {'median [ms]':>12}  outcome")
    for label, median, said in rows:
        print(f"{label:<28} {1e3 * median:>12.1f}  {said}")
    small, large = COUNTS
    for kind in ("v1", "v2", "cycle"):
        ratio = per[kind, large] / per[kind, small]
        print(f"{kind}: time per obstacle at {large:,} / at {small:,} = {ratio:.2f}")
    return 0
