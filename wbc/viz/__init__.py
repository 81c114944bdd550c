"""Visualisation: meshcat scenes, live sessions (:mod:`wbc.viz.live`), self-contained replays.

Modules: :mod:`~wbc.viz.scene` (what is drawn), :mod:`~wbc.viz.live` (``LiveView``, streaming a
session), :mod:`~wbc.viz.replay` (``replay.html`` of a run), :mod:`~wbc.viz.recorder` (a
serverless meshcat window), :mod:`~wbc.viz.server` (the meshcat server process on 127.0.0.1),
:mod:`~wbc.viz.commands` (``wbc view``).
"""

import warnings

with warnings.catch_warnings():
    # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop at import time
    warnings.filterwarnings("ignore", category=DeprecationWarning, module="meshcat")
    warnings.filterwarnings("ignore", message=".*zmq.eventloop.ioloop is deprecated.*")
    import meshcat  # noqa: F401
