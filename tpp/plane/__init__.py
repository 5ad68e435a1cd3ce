"""The tool point's planning space (version 1, the paper's problem): the plane among the obstacles'
true shapes.

Modules: :mod:`~tpp.plane.geometry` (exact distances to circles, rectangles, polygons and map-image
pixels), :mod:`~tpp.plane.free` (what "free" means: the map, the reachable workspace, the margin),
:mod:`~tpp.plane.space` (the grid over the map, a :class:`~tpp.core.space.FreeSpace`),
:mod:`~tpp.plane.bridges` (cells across necks narrower than a cell, on the ridge of the two shapes
that make them), :mod:`~tpp.plane.validate` (a scenario's start and goal),
:mod:`~tpp.plane.planner` (TPP, TPP* and PRM with waypoints and alternatives; the free space's
holes: :mod:`tpp.core.holes`), :mod:`~tpp.plane.visibility` (the exact shortest path).
"""
