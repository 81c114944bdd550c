"""Defaults that the command line shows and the API shares, in a module that imports nothing.

``wbc --help`` and every ``wbc CMD --help`` print them without importing the modules that do
the work (Pinocchio, NumPy, pydantic, Dask).
"""

SENSOR_THICKNESS = 0.035
"""Default sensor thickness of ``wbc robot init`` [m] (that of the bundled robots' sensor)."""

DEFAULT_TOOL = "flat:0.043x0.043x0.010"
"""Default ``--tool`` of ``wbc robot init``: Solanes et al.'s 43 x 43 x 10 mm flat tool."""

DEFAULT_SUCCESS = "completed"
"""The success criterion of a study when none is given: the run ends without a safety stop."""
