"""The speed benches' work, for counting the instructions a commit executes (no wall clock).

Run from a checkout's root under valgrind, on the old and on the new commit (copy this file to
the old one)::

    valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
        python docs/benchmarks/instructions.py KIND N

KIND is ``start`` (imports and the robot only: subtract it), ``plan`` (N plane scenarios, each
planned once by TPP, TPP* and PRM), ``grid`` (N scenarios at 10, 2 and 1 mm cells, TPP and TPP*),
``armplan`` (the first N of ``bench arm``'s 200 scenes planned), ``arm`` (planned and optimised),
``free`` and ``block`` (N placements of ``bench cycle``'s standard cycle, 1 kg). It runs on the
commits before and after the "one toolkit" work (the module paths moved; both are tried).
"""

import dataclasses
import sys

from scara import Scara
from tpp import Method, NoPathError, plan_path, random_scenarios

try:  # after the "one toolkit" work
    import optimization.app.bench.cycle as bench_cycle
    from tpp.cspace.planner import plan_arm_path
    from tpp.generate.arm import random_scenarios3d
except ImportError:  # before it (491f9db)
    import optimization.bench.cycle as bench_cycle  # type: ignore[no-redef]
    from tpp.generate3d import random_scenarios3d  # type: ignore[no-redef]
    from tpp.plan3d import plan_arm_path  # type: ignore[no-redef]
from optimization.arm.pipeline import optimize_arm
from optimization.cycle.legs import plan_leg

KINDS = ("start", "plan", "grid", "armplan", "arm", "free", "block")


def main(kind: str, n: int) -> None:
    robot = Scara()
    if kind == "plan":
        for s in random_scenarios(n, 2023):
            for m in (Method.TPP, Method.TPP_STAR, Method.PRM):
                plan_path(s, m, robot=robot)
    elif kind == "grid":
        for s in random_scenarios(n, 2023):
            for res in (0.01, 0.002, 0.001):
                fine = dataclasses.replace(s, map=type(s.map)(size=s.map.size, resolution_m=res))
                for m in (Method.TPP, Method.TPP_STAR):
                    plan_path(fine, m, robot=robot)
    elif kind in ("armplan", "arm"):
        for s in random_scenarios3d(200, 2023)[:n]:
            try:
                planned = plan_arm_path(s, robot=robot)
            except NoPathError:  # 15 of the 200
                continue
            if kind == "arm":
                optimize_arm(s, planned, robot=robot)
    elif kind in ("free", "block"):
        block = kind == "block"
        for _, a, b in bench_cycle.placements(robot)[:n]:
            scenario = bench_cycle.standard_cycle(a, b, 1.0, block=block)
            elbow = first = None
            for j, leg in enumerate(scenario.cycle.legs()):
                moved = plan_leg(
                    scenario,
                    leg,
                    start_elbow=elbow,
                    goal_elbow=first if j == 1 else None,
                    robot=robot,
                    heights=None if block else [leg.floor_m],
                )
                if moved is None:
                    break
                first = moved.plan.elbows[0] if first is None else first
                elbow = moved.end_elbow
    elif kind != "start":
        print(f"error: KIND: {kind!r} is not one of {', '.join(KINDS)}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 0)
