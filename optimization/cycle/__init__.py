"""Pick-and-place cycles on the whole arm: legs as arches over a traverse timed by the arm's
pipeline (:mod:`~optimization.cycle.legs`, :mod:`~optimization.cycle.arch`,
:mod:`~optimization.cycle.scurve`), the whole cycle and its thermal check
(:mod:`~optimization.cycle.plan`, :mod:`~optimization.cycle.thermal`), where the time goes
(:mod:`~optimization.cycle.activity`) and the set-points for a controller
(:mod:`~optimization.cycle.setpoints`)."""
