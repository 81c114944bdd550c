"""Visualisation: meshcat scenes, live sessions (:mod:`wbc.viz.live`), self-contained replays.

Modules: :mod:`~wbc.viz.scene` (what is drawn), :mod:`~wbc.viz.live` (``LiveView``, streaming a
session), :mod:`~wbc.viz.replay` (``replay.html`` of a run), :mod:`~wbc.viz.recorder` (a
serverless meshcat window), :mod:`~wbc.viz.server` (the meshcat server process on 127.0.0.1),
:mod:`~wbc.viz.commands` (``wbc view``), :mod:`~wbc.viz.mesh_files` (which mesh files are read;
it imports no meshcat, the others import meshcat through :mod:`~wbc.viz._meshcat`).
"""
