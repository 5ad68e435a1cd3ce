"""Trajectories for the whole arm (version 2): three joints, bodies, heights, payload.

:mod:`optimization.arm.timing` times joint-space paths with toppra under the three joints'
limits; :mod:`optimization.arm.certify` checks a timed motion over its whole duration, between
samples included; :mod:`optimization.arm.pipeline` turns a :class:`tpp.cspace.planner.ArmPlan` into a
certified trajectory; :mod:`optimization.result.arm` writes it as a version-2 result file.
"""
