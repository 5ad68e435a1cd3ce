"""What every planning space shares: the grid and its free space, roadmaps, the graph, waypoints,
bridge cells, homotopy classes and alternatives, PRM, and the plan result.

A planning space (the tool point's plane, :mod:`tpp.plane`; the whole arm's configuration space,
:mod:`tpp.cspace`) plugs in through :class:`~tpp.core.space.FreeSpace` and its
:class:`~tpp.core.space.PathChecker` (exact tests of points and straight segments); nothing here
knows which space it runs on. Distances are in the space's unit (metres in the plane, radians in
configuration space).

Modules: :mod:`~tpp.core.grid` (cells and coordinates), :mod:`~tpp.core.space` (the free space
and the checker seam), :mod:`~tpp.core.roadmap` (TPP*'s skeleton and TPP's relaxation),
:mod:`~tpp.core.graph` (the roadmap graph with start and goal joined, Dijkstra),
:mod:`~tpp.core.waypoints` (shortcut, tighten, the paper's points), :mod:`~tpp.core.bridges` (the
probe search and the neck test of bridge cells), :mod:`~tpp.core.homotopy` (H-signatures),
:mod:`~tpp.core.holes` (the holes of a scene's plan view: the tool point's in version 1, the
tool tip's at a traverse height in version 2), :mod:`~tpp.core.alternatives` (paths in distinct
classes; :mod:`~tpp.core.necks` mends the skeleton in necks, :mod:`~tpp.core.lifted` finds a
class's roadmap paths), :mod:`~tpp.core.prm` (the baseline),
:mod:`~tpp.core.plan` (methods, status, :class:`~tpp.core.plan.PlanResult`, candidates).
"""
