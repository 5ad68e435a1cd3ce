"""The application: the ``scara-tpp`` command (:mod:`~optimization.app.cli`,
:mod:`~optimization.app.plan_command`, :mod:`~optimization.app.usage`), the benchmarks
(:mod:`optimization.app.bench`) and the HTML reports (:mod:`optimization.app.report`). It sits on
top of the library; no other module imports it (``tests/test_structure.py``)."""
