"""Studies: many runs of a scenario as tasks on a Dask cluster, from a laptop to a cluster.

The execution layer of ``wbc sweep``, ``wbc compare``, ``wbc montecarlo`` and ``wbc study``,
one idea per module:

- :mod:`.cluster`: the ``dask.distributed`` client: a local cluster of one single-threaded
  worker process per core (``--jobs``), or an existing one (``--scheduler ADDRESS``);
- :mod:`.task`: a run as data, the resolved scenario text and its key (SHA-256);
- :mod:`.worker`: what a worker does with a run (a run that raises is a row, not an error);
- :mod:`.execute`: submit, collect, resume, progress, Ctrl-C;
- :mod:`.dataset`: ``results.parquet``, one row per run;
- :mod:`.progress`: the bar over finished runs with the count of failures;
- :mod:`.sampling`: ``--sample PATH=DIST`` and reproducible draws;
- :mod:`.criterion`: the ``--success`` expression;
- :mod:`.summary`: per value or bin, success fractions with Wilson intervals, metric statistics;
- :mod:`.figures`: each metric against each varied or sampled value;
- :mod:`.montecarlo`: the ``wbc montecarlo`` command;
- :mod:`.worker_setup`: the preload of the local cluster's workers;
- :mod:`.registry`: registered studies (``STUDIES``, ``Study``, ``VariantStudy``; the papers'
  are in their packs) and the sweep's figures a pack adds (``SWEEP_FIGURES``);
- :mod:`.command`: ``wbc study list`` and ``wbc study run``;
- :mod:`.compare`, :mod:`.sweep`: ``wbc compare`` and ``wbc sweep``;
- :mod:`.report`: a study's ``report.html``.
"""
