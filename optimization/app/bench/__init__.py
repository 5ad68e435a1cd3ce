"""Benchmarks behind ``scara-tpp bench``: the one front end (see :mod:`optimization.app.cli`).

The full experiment (``scara-tpp bench [all] --count 100 --seed 2023 --out DIR``,
``docs/benchmarks.md``):

- :mod:`~optimization.app.bench.config`: its settings and the tasks they expand to;
- :mod:`~optimization.app.bench.ours`, :mod:`~optimization.app.bench.peers`: the measurements, ours
  (planners, optimisation stage, sweeps) and the peers' (OMPL, the ruckig bound);
- :mod:`~optimization.app.bench.execute`: the tasks run here, in a process pool or on Dask;
- :mod:`~optimization.app.bench.results`: ``results.csv``;
- :mod:`~optimization.app.bench.summary`, :mod:`~optimization.app.bench.tables`,
  :mod:`~optimization.app.bench.figures`, :mod:`~optimization.app.bench.page`: ``summary.json``, the
  tables, the PNG figures, ``index.html``;
- :mod:`~optimization.app.bench.full`: the run and its front end.

The single benchmarks:

- :mod:`~optimization.app.bench.plan`: the planners against the exact Euclidean optimum, plan times,
  the paper's table 4 metrics, grid scaling (``scara-tpp bench plan``);
- :mod:`~optimization.app.bench.optimize`: the whole pipeline, path to certified trajectory
  (``scara-tpp bench optimize``);
- :mod:`~optimization.app.bench.report`: size and writing time of the HTML report
  (``scara-tpp bench report``);
- :mod:`~optimization.app.bench.golden`: result files recorded and compared (``bench golden``).

Benchmarks time with ``time.perf_counter`` in one process and report medians; no decision of the
pipeline depends on wall time, and no test asserts one.
"""
