"""Pick-and-place cycles on the whole arm: legs as arches over a traverse timed by the arm's
pipeline (:mod:`~optimization.cycle.legs`, :mod:`~optimization.cycle.arch`,
:mod:`~optimization.cycle.scurve`), the whole cycle and its thermal check
(:mod:`~optimization.cycle.plan`, :mod:`~optimization.cycle.thermal`) and where the time goes
(:mod:`~optimization.cycle.activity`); a cycle's set-points for a controller are its result file
exported (:mod:`optimization.export`)."""
