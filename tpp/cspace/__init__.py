"""The whole arm's planning space (version 2): configuration space ``(theta1, theta2)``, one map per
height of the quill.

Modules: :mod:`~tpp.cspace.checker` (what "free" means for the whole arm, its exact and proven
tests of configurations and joint-space segments), :mod:`~tpp.cspace.space` (the grid over the
joint box at one quill height, a :class:`~tpp.core.space.FreeSpace`), :mod:`~tpp.cspace.bridges`
(cells across necks narrower than a cell, from the grid's rooms), :mod:`~tpp.cspace.estimate` (the
planner's estimate of a motion's time), :mod:`~tpp.cspace.validate` (a scenario's ends and
stations, and the base column), :mod:`~tpp.cspace.layer` (one height's roadmap and its searches),
:mod:`~tpp.cspace.planner` (traverse heights and elbows, TPP, TPP* and PRM on the maps).
"""
