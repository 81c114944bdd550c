"""The Dask cluster a study runs on: a local one started for the command, or an existing one.

By default a :class:`distributed.LocalCluster` is started with one single-threaded worker
process per core (a simulation holds the GIL, so threads would not run two runs at once); its
scheduler and dashboard listen on 127.0.0.1 only, the dashboard's address is printed, and the
cluster is stopped when the command ends (Ctrl-C included). ``--scheduler ADDRESS`` connects
to an existing cluster instead (``dask scheduler`` and ``dask worker`` processes, or one
deployed on SLURM, PBS, Kubernetes or a cloud by Dask's own projects); that cluster is left
running. Workers need nothing but ``wbc`` installed: they receive the resolved scenario as
text. Dask sends pickled Python objects between the client, the scheduler and the workers, and
unpickling runs code: connect only to a cluster you trust, on a network you trust (or with
Dask's TLS security configured), as you would give it a shell.

A worker that dies while it runs a run has that run rescheduled on another worker by the
scheduler, up to Dask's ``distributed.scheduler.allowed-failures`` times (default 3).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Callable, Iterator
from typing import Any

from wbc.core.errors import WbcError
from wbc.core.extras import require

ALLOWED_FAILURES = 3
"""Worker deaths a run survives on a local cluster before it is recorded as lost."""

CONNECT_TIMEOUT_S = 30.0
"""How long to try to reach a ``--scheduler`` before giving up [s]."""


def default_jobs() -> int:
    """The number of cores this process may use (the local cluster's default worker count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def check_cluster_options(scheduler: str | None, jobs: int | None) -> None:
    """Refuse a worker count below one, or ``--jobs`` together with ``--scheduler``.

    Raises:
        WbcError: the options contradict each other or ``jobs`` < 1.
    """
    if jobs is not None and jobs < 1:
        raise WbcError(f"jobs must be >= 1, got {jobs}")
    if scheduler is not None and jobs is not None:
        raise WbcError(
            "--jobs sets the workers of the local cluster; with --scheduler the cluster "
            "brings its own workers: give one of the two"
        )
    if scheduler is not None and not scheduler.strip():
        raise WbcError("--scheduler: empty address (expected e.g. tcp://host:8786)")


@contextlib.contextmanager
def open_client(
    scheduler: str | None = None,
    jobs: int | None = None,
    log: Callable[[str], None] | None = None,
) -> Iterator[Any]:
    """A ``distributed.Client`` on a new local cluster, or on the cluster at ``scheduler``.

    Args:
        scheduler: address of an existing scheduler (``tcp://host:8786``); None starts a local
            cluster.
        jobs: worker processes of the local cluster (default: one per core).
        log: receives one line naming the cluster and its dashboard (None: silent).

    Yields:
        The connected client. On exit the client is closed and a local cluster stopped, its
        worker processes with it.

    Raises:
        WbcError: bad options, or the scheduler cannot be reached.
    """
    check_cluster_options(scheduler, jobs)
    import logging

    require("studies", "a study")
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise WbcError(f"--scheduler {scheduler}: cannot connect ({exc})") from exc
        try:
            if log is not None:
                n = len(client.nthreads())
                dashboard = client.dashboard_link or "none"
                log(f"dask: scheduler {scheduler}, {n} workers, dashboard {dashboard}")
            yield client
        finally:
            client.close()
        return
    n_workers = default_jobs() if jobs is None else jobs
    config = {"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}
    with dask.config.set(config):
        cluster = LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.ERROR,
            preload=["wbc.studies.worker_setup"],  # the workers leave Ctrl-C to the command
        )
    try:
        client = Client(cluster)
        try:
            if log is not None:
                log(
                    f"dask: local cluster of {n_workers} worker process(es), "
                    f"dashboard {cluster.dashboard_link}"
                )
            yield client
        finally:
            # the workers stop before the scheduler, and their last heartbeats may fail: quiet
            with contextlib.suppress(Exception):
                client.run(_quiet_logs)
            client.close()
    finally:
        cluster.close()


def _quiet_logs() -> None:
    """On a worker about to be stopped: no more log lines from Dask."""
    import logging

    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--jobs``, ``--scheduler`` and ``--fresh`` to a multi-run command."""
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="worker processes of the local cluster (default: one per core)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on an existing Dask cluster, e.g. tcp://host:8786; only one you trust: "
        "Dask exchanges pickled data, which runs code when read",
    )
    parser.add_argument(
        "--fresh",
        action="store_true",
        help="recompute every run, ignoring the results already in --out",
    )


def stderr_log(line: str) -> None:
    """Print a line to stderr (the default ``log`` of the commands)."""
    print(line, file=sys.stderr, flush=True)
