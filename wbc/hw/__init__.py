"""The hardware loop and its robot interfaces (``wbc hw run``).

- :mod:`wbc.hw.interface`: what the loop asks of a robot (:class:`RobotInterface`);
- :mod:`wbc.hw.loop`: the fixed-rate loop around :meth:`wbc.control.controller.Controller.tick`
  (:func:`run_on_robot`): deadline, overruns, watchdog, command limits, dry run, start check;
- :mod:`wbc.hw.franka`: a Franka arm through ``pylibfranka`` (``pip install 'wbc[franka]'``),
  imported only when asked for;
- :mod:`wbc.hw.sim_robot`: the package's own simulator behind the same interface.

Nothing here is imported by ``wbc run``.
"""

from wbc.hw.interface import HwStopKind, Reading, RobotInterface
from wbc.hw.loop import LoopOptions, OverrunPolicy, StartRefused, run_on_robot

__all__ = [
    "HwStopKind",
    "LoopOptions",
    "OverrunPolicy",
    "Reading",
    "RobotInterface",
    "StartRefused",
    "run_on_robot",
]
