"""Regression check: the result files of ``scara-tpp plan`` on generated scenarios, timings aside.

``scara-tpp bench golden --count 100 --seed 2023 --out DIR`` writes the generator's scenarios to
``DIR/scenarios/``, runs ``scara-tpp plan`` on each of them and on the built-in default scenario
in six configurations (TPP, TPP* and PRM without optimisation, TPP with the paper's waypoints, TPP
and TPP* with optimisation), and stores every result file with ``timing`` and ``compute_time_s``
removed in ``DIR/golden.json``. With ``--against OLD_DIR`` it then compares the two and exits 1
when any result or scenario file differs: run it before and after a change that must not change
behaviour.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["RUNS", "compare", "main", "record"]

#: ``(method, extra options)`` of each run per scenario.
RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("tpp", ("--no-optimize",)),
    ("tpp-star", ("--no-optimize",)),
    ("prm", ("--no-optimize",)),
    ("tpp", ("--waypoints", "paper", "--no-optimize")),
    ("tpp", ()),
    ("tpp-star", ()),
)
_VOLATILE = frozenset({"timing", "compute_time_s"})

#: The command line's entry point, ``argv -> exit status`` (``optimization.cli.main``).
Cli = Callable[[Sequence[str]], int]


def _strip(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in _VOLATILE}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def record(cli: Cli, out: Path, *, count: int, seed: int, default_scenario: Path) -> dict[str, Any]:
    """Run every configuration on every scenario through ``cli``; write and return
    ``out/golden.json``. (The command line passes itself, so this module never imports it.)"""
    scenarios = out / "scenarios"
    args = ["scenarios", "--count", str(count), "--seed", str(seed), "--out", str(scenarios)]
    if cli([*args, "--quiet"]) != 0:
        raise RuntimeError("scara-tpp scenarios failed")
    files = sorted(scenarios.glob("*.json"))
    if default_scenario.is_file():  # in a checkout (examples/ is not installed)
        files.append(default_scenario)
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "result.json"
        for file in files:
            for method, options in RUNS:
                plan = ["plan", str(file), "--method", method, "--out", str(target), "--quiet"]
                status = cli([*plan, *options])
                doc = _strip(json.loads(target.read_text())) if status == 0 else None
                results[f"{file.stem} {method} {' '.join(options)}"] = {"rc": status, "doc": doc}
                target.unlink(missing_ok=True)
    (out / "golden.json").write_text(json.dumps(results, sort_keys=True, indent=0))
    return results


def compare(new: Path, old: Path) -> list[str]:
    """Return what differs between two recorded directories (runs, then scenario files)."""
    a = json.loads((old / "golden.json").read_text())
    b = json.loads((new / "golden.json").read_text())
    differ = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    old_files = {p.name: p for p in (old / "scenarios").glob("*.json")}
    new_files = {p.name: p for p in (new / "scenarios").glob("*.json")}
    for name in sorted(set(old_files) | set(new_files)):
        if name not in old_files or name not in new_files:
            differ.append(f"scenario file {name} (only in one)")
        elif old_files[name].read_bytes() != new_files[name].read_bytes():
            differ.append(f"scenario file {name}")
    return differ


def main(cli: Cli, *, out: Path, count: int, seed: int, against: Path | None = None) -> int:
    """Record into ``out`` by running ``cli``; with ``against``, compare and return 1 on any
    difference."""
    default = Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "default.json"
    out.mkdir(parents=True, exist_ok=True)
    results = record(cli, out, count=count, seed=seed, default_scenario=default)
    failed = sum(r["rc"] != 0 for r in results.values())
    print(f"recorded {len(results)} runs in {out / 'golden.json'} ({failed} with exit status != 0)")
    if against is None:
        return 0
    differ = compare(out, against)
    print(f"compared with {against}: {len(differ)} differ")
    for key in differ[:20]:
        print(f"  {key}")
    return 1 if differ else 0
