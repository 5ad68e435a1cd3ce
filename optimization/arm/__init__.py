"""Trajectories of the whole arm (version 2): three joints, bodies, heights, payload.

Modules: :mod:`~optimization.arm.blend` (the polyline's corners blended inside proven-free boxes),
:mod:`~optimization.arm.boxes` (joint-space boxes proven free, the box corridor),
:mod:`~optimization.arm.refine` (the KTO program with the arm in its boxes),
:mod:`~optimization.arm.checks` (each body's clearance, the map, the joint box and the vertical
ends bounded between samples; the arm's certificate), :mod:`~optimization.arm.pipeline` (from an
:class:`~tpp.cspace.planner.ArmPlan` to the fastest certified motion).
"""
