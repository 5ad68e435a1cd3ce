"""Random scenarios: the paper's table 3 in the plane (:mod:`~tpp.generate.plane`), with heights for
the whole arm (:mod:`~tpp.generate.arm`), and pick-and-place cycles (:mod:`~tpp.generate.cycle`)."""
