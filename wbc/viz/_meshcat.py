"""meshcat, imported once with its import-time deprecation warnings silenced.

meshcat 0.3.2 imports pyzmq's deprecated ``zmq.eventloop.ioloop`` when it is imported; every
module of :mod:`wbc.viz` that draws imports meshcat from here, and nothing else imports it, so
``import wbc.viz.mesh_files`` (``wbc validate``) stays free of it.
"""

import warnings

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", category=DeprecationWarning, module="meshcat")
    warnings.filterwarnings("ignore", message=".*zmq.eventloop.ioloop is deprecated.*")
    import meshcat
    import meshcat.geometry as geometry
    from meshcat.visualizer import Visualizer

__all__ = ["Visualizer", "geometry", "meshcat"]
