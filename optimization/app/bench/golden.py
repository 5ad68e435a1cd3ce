"""Regression check: the result files of ``scara-tpp plan`` on generated scenarios, timings aside.

``scara-tpp bench golden --count 100 --seed 2023 --out DIR`` records three parts:

- **plane** (version 1): the generator's scenarios (``DIR/scenarios/``) and the built-in default
  scenario in six configurations (TPP, TPP* and PRM without optimisation, TPP with the paper's
  waypoints, TPP and TPP* with optimisation);
- **arm** (version 2): ``count // 5`` generated version-2 scenarios (``DIR/scenarios3d/``) and
  the example scenes ``examples/scenarios/arm_*.json``, with TPP, TPP* and PRM without
  optimisation and TPP with it;
- **cycle**: ``count // 20`` generated pick-and-place cycles (``DIR/cycles/``) and the example
  cycles ``examples/scenarios/cycle_*.json``, with TPP (the examples also with ``--thermal
  enforce``);

and, in a checkout, the set-point CSV of ``examples/export_setpoints.py`` for the default
scenario and the example cycles (as a SHA-256 of the file). Every result file is stored with
``timing`` and ``compute_time_s`` removed in ``DIR/golden.json``. With ``--against OLD_DIR`` it
then compares the two and exits 1 when any result, set-point file or scenario file differs: run
it before and after a change that must not change behaviour.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["ARM_RUNS", "CYCLE_RUNS", "PARTS", "RUNS", "compare", "main", "record"]

#: ``(method, extra options)`` of each run per version-1 scenario.
RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("tpp", ("--no-optimize",)),
    ("tpp-star", ("--no-optimize",)),
    ("prm", ("--no-optimize",)),
    ("tpp", ("--waypoints", "paper", "--no-optimize")),
    ("tpp", ()),
    ("tpp-star", ()),
)
#: The same for each version-2 scenario (the whole arm).
ARM_RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("tpp", ("--no-optimize",)),
    ("tpp-star", ("--no-optimize",)),
    ("prm", ("--no-optimize",)),
    ("tpp", ()),
)
#: The same for each cycle; the example cycles also run with the thermal check enforced.
CYCLE_RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (("tpp", ()),)
_EXAMPLE_CYCLE_RUNS = (*CYCLE_RUNS, ("tpp", ("--thermal", "enforce")))
#: The parts :func:`record` can run.
PARTS = ("plane", "arm", "cycle")
#: Scenario directories below the output directory, per part.
_DIRS = {"plane": "scenarios", "arm": "scenarios3d", "cycle": "cycles"}
#: Wall times, left out of the comparison (``solve_time_s``: version-2 results of earlier
#: versions carried the solver's wall time in ``optimization.solver``).
_VOLATILE = frozenset({"timing", "compute_time_s", "solve_time_s"})
_EXAMPLES = Path(__file__).resolve().parents[3] / "examples"

#: The command line's entry point, ``argv -> exit status`` (``optimization.app.cli.main``).
Cli = Callable[[Sequence[str]], int]


def _strip(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in _VOLATILE}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _generated(part: str, directory: Path, cli: Cli, count: int, seed: int) -> list[Path]:
    """Write the part's generated scenarios into ``directory`` and return their files."""
    if part == "plane":
        args = ["scenarios", "--count", str(count), "--seed", str(seed), "--out", str(directory)]
        if cli([*args, "--quiet"]) != 0:
            raise RuntimeError("scara-tpp scenarios failed")
        return sorted(directory.glob("*.json"))
    from tpp import Scene, dump_scenario
    from tpp.generate.arm import random_scenarios3d
    from tpp.generate.cycle import random_cycle_scenarios

    directory.mkdir(parents=True, exist_ok=True)
    scenes: Sequence[Scene]
    if part == "arm":
        scenes = random_scenarios3d(max(1, count // 5), seed)
    else:
        scenes = random_cycle_scenarios(max(1, count // 20), seed)
    for scene in scenes:
        dump_scenario(scene, directory / f"{scene.name}.json")
    return sorted(directory.glob("*.json"))


def _examples(part: str) -> list[Path]:
    """The example scenarios of a part (in a checkout: ``examples/`` is not installed)."""
    folder = _EXAMPLES / "scenarios"
    pattern = {"plane": "default.json", "arm": "arm_*.json", "cycle": "cycle_*.json"}[part]
    return sorted(folder.glob(pattern)) if folder.is_dir() else []


def _runs(
    cli: Cli, files: Iterable[Path], runs: Sequence[tuple[str, tuple[str, ...]]], prefix: str
) -> dict[str, Any]:
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "result.json"
        for file in files:
            for method, options in runs:
                plan = ["plan", str(file), "--method", method, "--out", str(target), "--quiet"]
                status = cli([*plan, *options])
                doc = _strip(json.loads(target.read_text())) if status == 0 else None
                key = f"{prefix}{file.stem} {method} {' '.join(options)}"
                results[key] = {"rc": status, "doc": doc}
                target.unlink(missing_ok=True)
    return results


def _setpoints() -> dict[str, Any]:
    """The example script's set-point files (a checkout only), by their SHA-256."""
    script = _EXAMPLES / "export_setpoints.py"
    if not script.is_file():
        return {}
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "setpoints.csv"
        for scenario in [*_examples("plane"), *_examples("cycle")]:
            run = subprocess.run(
                [sys.executable, str(script), str(scenario), "--out", str(target)],
                capture_output=True,
                text=True,
                check=False,
            )
            ok = run.returncode == 0
            digest = hashlib.sha256(target.read_bytes()).hexdigest() if ok else None
            out[f"setpoints:{scenario.stem}"] = {"rc": run.returncode, "sha256": digest}
            target.unlink(missing_ok=True)
    return out


def record(
    cli: Cli,
    out: Path,
    *,
    count: int,
    seed: int,
    parts: Sequence[str] = PARTS,
    setpoints: bool = True,
) -> dict[str, Any]:
    """Run every configuration of ``parts`` on their scenarios through ``cli``; write and
    return ``out/golden.json``. (The command line passes itself, so this module never imports
    it.) Version-1 keys are ``"<scenario> <method> <options>"``, the others carry their part
    (``"arm:..."``, ``"cycle:..."``, ``"setpoints:..."``)."""
    results: dict[str, Any] = {}
    for part in parts:
        if part not in PARTS:
            raise ValueError(f"unknown golden part {part!r} (expected one of {', '.join(PARTS)})")
        files = _generated(part, out / _DIRS[part], cli, count, seed)
        examples = _examples(part)
        if part == "plane":
            results.update(_runs(cli, [*files, *examples], RUNS, ""))
        elif part == "arm":
            results.update(_runs(cli, [*files, *examples], ARM_RUNS, "arm:"))
        else:
            results.update(_runs(cli, files, CYCLE_RUNS, "cycle:"))
            results.update(_runs(cli, examples, _EXAMPLE_CYCLE_RUNS, "cycle:"))
    if setpoints:
        results.update(_setpoints())
    (out / "golden.json").write_text(json.dumps(results, sort_keys=True, indent=0))
    return results


def compare(new: Path, old: Path) -> list[str]:
    """Return what differs between two recorded directories (runs, then scenario files)."""
    a = _strip(json.loads((old / "golden.json").read_text()))
    b = _strip(json.loads((new / "golden.json").read_text()))
    differ = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    for folder in _DIRS.values():
        old_files = {p.name: p for p in (old / folder).glob("*.json")}
        new_files = {p.name: p for p in (new / folder).glob("*.json")}
        for name in sorted(set(old_files) | set(new_files)):
            if name not in old_files or name not in new_files:
                differ.append(f"scenario file {folder}/{name} (only in one)")
            elif old_files[name].read_bytes() != new_files[name].read_bytes():
                differ.append(f"scenario file {folder}/{name}")
    return differ


def main(
    cli: Cli,
    *,
    out: Path,
    count: int,
    seed: int,
    against: Path | None = None,
    parts: Sequence[str] = PARTS,
    setpoints: bool = True,
) -> int:
    """Record into ``out`` by running ``cli``; with ``against``, compare and return 1 on any
    difference."""
    out.mkdir(parents=True, exist_ok=True)
    results = record(cli, out, count=count, seed=seed, parts=parts, setpoints=setpoints)
    failed = sum(r["rc"] != 0 for r in results.values())
    print(f"recorded {len(results)} runs in {out / 'golden.json'} ({failed} with exit status != 0)")
    if against is None:
        return 0
    differ = compare(out, against)
    print(f"compared with {against}: {len(differ)} differ")
    for key in differ[:20]:
        print(f"  {key}")
    return 1 if differ else 0
