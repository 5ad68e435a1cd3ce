"""Where planning's time goes, by stage: cProfile's cumulative time of the functions that make
each stage, as a share of the whole (indicative: the profiler slows small calls the most).

Run from a checkout's root, on any commit since the "one toolkit" work::

    python docs/benchmarks/profile_planning.py plane 100    # bench plan's scenes, TPP
    python docs/benchmarks/profile_planning.py grid 5       # the same at 1 mm cells
    python docs/benchmarks/profile_planning.py arm 200      # bench arm's scenes, TPP

Each scene is planned once before the profiled run (imports, caches, compiled code).
"""

from __future__ import annotations

import cProfile
import dataclasses
import pstats
import sys

from scara import Scara

#: Stage -> (module file suffix, function name); cumulative times, so a stage includes what its
#: functions call (the stages below do not nest in one another).
PLANE = {
    "free space (exact distances, bridges)": ("tpp/plane/space.py", "free_space"),
    "skeleton (thinning)": ("tpp/core/roadmap.py", "skeleton_roadmap"),
    "relaxation (distance field, obstacle count)": ("tpp/core/roadmap.py", "tpp_roadmap"),
    "graph edges": ("tpp/core/roadmap.py", "grid_edges"),
    "start and goal links": ("tpp/core/graph.py", "connections"),
    "Dijkstra": ("tpp/core/graph.py", "graph_path"),
    "waypoints (shortcut, tighten)": ("tpp/plane/planner.py", "_finish"),
}
ARM = {
    "configuration-space maps": ("tpp/cspace/space.py", "arm_space"),
    "skeleton (thinning)": ("tpp/core/roadmap.py", "skeleton_roadmap"),
    "relaxation (distance field, obstacle count)": ("tpp/core/roadmap.py", "tpp_roadmap"),
    "graph edges (and their proofs)": ("tpp/core/roadmap.py", "grid_edges"),
    "start and goal links": ("tpp/core/graph.py", "connections"),
    "Dijkstra": ("tpp/core/graph.py", "graph_path"),
    "shortcut": ("tpp/core/waypoints.py", "shortcut"),
    "segment proofs (all of the above's)": ("tpp/cspace/checker.py", "segments_free"),
}


def _shares(stats: pstats.Stats, stages: dict[str, tuple[str, str]], total_fn: str) -> None:
    raw = stats.stats  # type: ignore[attr-defined]
    total = sum(v[3] for (f, _, n), v in raw.items() if n == total_fn and f.endswith("planner.py"))
    print(f"{'total':45s} {total:8.3f} s")
    for stage, (suffix, name) in stages.items():
        t = sum(v[3] for (f, _, n), v in raw.items() if n == name and f.endswith(suffix))
        print(f"{stage:45s} {t:8.3f} s  {100 * t / total:5.1f} %")


def main(kind: str, count: int) -> None:
    robot = Scara()
    profile = cProfile.Profile()
    if kind in ("plane", "grid"):
        from tpp import Method, plan_path, random_scenarios
        from tpp.problem.scenario import MapSpec

        scenes = random_scenarios(count, seed=2023)
        if kind == "grid":
            scenes = [
                dataclasses.replace(s, map=MapSpec(size=s.map.size, resolution_m=0.001))
                for s in scenes
            ]
        for s in scenes:
            plan_path(s, Method.TPP, robot=robot)
        profile.enable()
        for s in scenes:
            plan_path(s, Method.TPP, robot=robot)
        profile.disable()
        _shares(pstats.Stats(profile), PLANE, "plan_path")
    else:
        from tpp.cspace.planner import plan_arm_path
        from tpp.generate.arm import random_scenarios3d

        scenes = random_scenarios3d(count, seed=2023)
        for s in scenes:
            plan_arm_path(s, robot=robot)
        profile.enable()
        for s in scenes:
            plan_arm_path(s, robot=robot)
        profile.disable()
        stats = pstats.Stats(profile)
        _shares(stats, ARM, "plan_arm_path")
        raw = stats.stats  # type: ignore[attr-defined]
        calls = sum(v[1] for (f, _, n), v in raw.items() if n == "plan_arm_path")
        print(f"plan_arm_path calls (retries included): {calls} for {count} scenes")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
