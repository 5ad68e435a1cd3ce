"""The planning server's latency against the command line and the in-process call.

``scara-tpp bench serve`` starts ``scara-tpp serve`` on a free local port and, with asyncua's
client, calls it ``calls`` times per case: the default scenario path only (``PlanPath``) and
fully optimised (``Plan``), a version-2 scene (``arm_post``) and the standard cycle. It reports
per case the median and p95 of the client's call-to-result latency, the same work called in
this process (``plan_text``, warm, the same number of times) and the command line's wall time for
it (``scara-tpp plan``, a new process each time, ``cli_runs`` runs), and the server's overhead
over the in-process call at the median (target: at most 10 ms): per call, the client's latency
less the planning's own wall time in the server's worker (its ``LastPlanS``), so the noise of
two separately timed ~0.4 s runs does not swamp a few milliseconds.
"""

from __future__ import annotations

import asyncio
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["main", "run"]

_EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "scenarios"
#: (label, scenario file, optimised)
CASES = (
    ("default, path only", "default.json", False),
    ("default, optimised", "default.json", True),
    ("version 2 (arm_post)", "arm_post.json", True),
    ("standard cycle", "cycle_standard.json", True),
)
OVERHEAD_TARGET_S = 0.010


def _stats(values: list[float]) -> tuple[float, float]:
    return statistics.median(values), float(np.percentile(values, 95))


async def _client_calls(
    text: str, optimize: bool, calls: int, port: int
) -> tuple[list[float], list[float]]:
    from asyncua import Client

    url = f"opc.tcp://127.0.0.1:{port}/scara-tpp/"
    out, overhead = [], []
    async with Client(url, timeout=300, watchdog_intervall=600) as client:
        idx = await client.get_namespace_index("urn:scara-tpp")
        obj = await client.nodes.objects.get_child(f"{idx}:ScaraTpp")
        method = f"{idx}:Plan" if optimize else f"{idx}:PlanPath"
        plan_s = await obj.get_child(f"{idx}:LastPlanS")
        await obj.call_method(method, text)  # warm: the first call of a kind
        for _ in range(calls):
            t0 = time.perf_counter()
            status = (await obj.call_method(method, text))[0]
            out.append(time.perf_counter() - t0)
            if status != 0:
                raise RuntimeError(f"the server answered status {status}")
            overhead.append(out[-1] - await plan_s.read_value())
    return out, overhead


def run(calls: int = 20, cli_runs: int = 5) -> list[dict[str, object]]:
    """Measure every case (module docstring)."""
    from optimization.app.serve import PlanningServer, ServeOptions, free_port
    from optimization.app.worker import plan_text

    rows: list[dict[str, object]] = []
    port = free_port()

    async def serve_all() -> dict[str, tuple[list[float], list[float]]]:
        out = {}
        async with PlanningServer(ServeOptions(port=port)):
            for label, name, optimize in CASES:
                text = (_EXAMPLES / name).read_text()
                out[label] = await _client_calls(text, optimize, calls, port)
        return out

    served = asyncio.run(serve_all())
    for label, name, optimize in CASES:
        text = (_EXAMPLES / name).read_text()
        plan_text(text, optimize)  # warm
        inproc = []
        for _ in range(calls):
            t0 = time.perf_counter()
            plan_text(text, optimize)
            inproc.append(time.perf_counter() - t0)
        cli = []
        with tempfile.TemporaryDirectory() as tmp:
            # What the console script runs: a new interpreter, the imports, the plan.
            argv = [sys.executable, "-c", "from optimization.app.cli import console; console()"]
            argv += ["plan", str(_EXAMPLES / name)]
            argv += ["--out", str(Path(tmp) / "r.json"), "--quiet"]
            if not optimize:
                argv.append("--no-optimize")
            for _ in range(cli_runs):
                t0 = time.perf_counter()
                subprocess.run(argv, check=True, capture_output=True)
                cli.append(time.perf_counter() - t0)
        rows.append(
            {
                "case": label,
                "server": _stats(served[label][0]),
                "in_process": _stats(inproc),
                "cli": _stats(cli),
                # Per call: the client's latency less the planning's own time in the worker.
                "overhead_s": statistics.median(served[label][1]),
            }
        )
    return rows


def report(rows: list[dict[str, object]], calls: int, cli_runs: int) -> str:
    lines = [
        f"latency [ms]: median / p95 of {calls} calls (the command line: of {cli_runs} runs)",
        f"{'case':>22} {'server':>17} {'in process':>17} {'command line':>19} {'overhead':>9}",
    ]
    for r in rows:
        s, i, c = r["server"], r["in_process"], r["cli"]
        lines.append(
            f"{r['case']:>22} {s[0] * 1e3:8.1f} {s[1] * 1e3:8.1f} {i[0] * 1e3:8.1f} "  # type: ignore[index]
            f"{i[1] * 1e3:8.1f} {c[0] * 1e3:9.1f} {c[1] * 1e3:9.1f} "  # type: ignore[index]
            f"{r['overhead_s'] * 1e3:8.1f}"  # type: ignore[operator]
        )
    worst = max(float(r["overhead_s"]) for r in rows)  # type: ignore[arg-type]
    verdict = "met" if worst <= OVERHEAD_TARGET_S else "missed"
    lines.append(
        f"server overhead over the in-process call, median: at most {worst * 1e3:.1f} ms "
        f"(target {OVERHEAD_TARGET_S * 1e3:.0f} ms: {verdict})"
    )
    return "\n".join(lines)


def main(calls: int = 20, cli_runs: int = 5) -> int:
    rows = run(calls, cli_runs)
    print(report(rows, calls, cli_runs))
    return 0
