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

HW_BACKENDS = ("franka", "simulator")
"""The robot interfaces of ``wbc hw run`` (:mod:`wbc.hw`)."""

HW_OVERRUN_POLICIES = ("hold", "stop")
"""What ``wbc hw run`` does with a period's command computed after its deadline."""

HW_REALTIME_CHOICES = ("enforce", "ignore")
"""libfranka's real-time policy of the Franka backend: ``enforce`` needs a real-time kernel (as
the arm's documentation asks); ``ignore`` runs without one (a simulator, a test)."""

HW_WATCHDOG_PERIODS = 5
"""Periods without a fresh measurement after which the hardware loop stops the arm [-]."""

HW_START_TOLERANCE = 0.05
"""Largest distance [rad] of a measured joint from the scenario's initial state at the start."""
