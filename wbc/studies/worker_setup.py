"""Set-up of the worker processes of a local cluster (a Dask worker preload).

Ctrl-C in a terminal interrupts every process of the foreground group, the workers of the local
cluster included. They ignore it: the command itself catches it, writes the dataset and stops
the cluster, so that its workers end cleanly instead of each printing a traceback.

The workers also import the simulation while the cluster starts (all at once), rather than
in their first run.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """Called by Dask when a worker starts: ignore SIGINT, import what a run needs."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    import wbc.runs.rundir
    import wbc.runs.runner
    import wbc.studies.worker  # noqa: F401
