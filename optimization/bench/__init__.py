"""Benchmarks behind ``scara-tpp bench``: the one front end (see :mod:`optimization.cli`).

- :mod:`~optimization.bench.plan`: the planners against the exact Euclidean optimum, plan times,
  the paper's table 4 metrics, grid scaling (``scara-tpp bench plan``);
- :mod:`~optimization.bench.optimize`: the whole pipeline, path to certified trajectory
  (``scara-tpp bench optimize``);
- :mod:`~optimization.bench.report`: size and writing time of the HTML report
  (``scara-tpp bench report``).

Benchmarks time with ``time.perf_counter`` in one process and report medians; no decision of the
pipeline depends on wall time, and no test asserts one.
"""
