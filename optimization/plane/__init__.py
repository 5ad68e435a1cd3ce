"""Trajectories of the tool point in the plane (version 1): the corridor of disks, the refinement
in it, the plane's checks, the pipeline and ``--objective time``.

Modules: :mod:`~optimization.plane.corridor` (free disks around the path),
:mod:`~optimization.plane.joint_paths` (joint paths through the corridor and along the polyline),
:mod:`~optimization.plane.refine` (the KTO program with the tool point in its disks),
:mod:`~optimization.plane.checks` (the tool point's checks, the plane's certificate),
:mod:`~optimization.plane.run_state` (the working state of one optimisation),
:mod:`~optimization.plane.pipeline` (``optimize``: the routes and fallbacks),
:mod:`~optimization.plane.objective` (the fastest motion over classes and elbows).
"""
