"""The planning problem's values and its file formats.

Values (plain typed dataclasses, no geometry): :mod:`~tpp.problem.shapes` (obstacle shapes, the
map rectangle), :mod:`~tpp.problem.scene` (:class:`~tpp.problem.scene.Scene`, what every version
holds), :mod:`~tpp.problem.scenario` (version 1), :mod:`~tpp.problem.scenario3d` (version 2),
:mod:`~tpp.problem.cycle` (pick-and-place cycles on version 2). Formats: :mod:`~tpp.problem.fields`
(typed readers with one-line errors), :mod:`~tpp.problem.sections` (the sections the versions
share), :mod:`~tpp.problem.scenario_file` (version 1), :mod:`~tpp.problem.scenario3d_file` (version
2), :mod:`~tpp.problem.cycle_file` (the cycle), :mod:`~tpp.problem.files` (the one way files are
written). What needs the geometry is checked beside it (:mod:`tpp.plane.validate`,
:mod:`tpp.cspace.validate`); :mod:`tpp.load` reads a file of any version.
"""
