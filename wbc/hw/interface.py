"""What the hardware loop asks of a robot: read a measurement, send a command, stop.

A backend (:mod:`wbc.hw.franka` for a Franka arm through ``pylibfranka``,
:mod:`wbc.hw.sim_robot` for the package's own simulator) implements :class:`RobotInterface`;
the loop (:mod:`wbc.hw.loop`) never reaches past it. The command is what the stack's formulation
outputs: joint accelerations [rad/s^2] in the acceleration formulation. How a backend turns them
into what its arm takes (a joint velocity, a torque) is the backend's to document.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np


class HwStopKind(str, Enum):
    """What ended a hardware run (besides the controller's :class:`wbc.core.stop.StopKind`)."""

    WATCHDOG = "watchdog"
    """No fresh measurement came within the watchdog's number of periods, or the interface
    reported that it stopped measuring (a lost connection)."""
    OVERRUN = "overrun"
    """A period's work ended after its deadline, under the overrun policy ``stop``."""
    COMMAND_LIMIT = "command_limit"
    """A command would have crossed the robot file's acceleration or velocity limit."""


@dataclass(frozen=True)
class Reading:
    """One measurement of the arm, as the controller reads it.

    Attributes:
        t: the robot's own clock [s] (a fresh reading has a later ``t`` than the one before).
        q: joint positions (nq,) [rad].
        v: joint velocities (nv,) [rad/s].
        wrench_in_tool: the wrench exerted on the tool, tool frame [N, N m] (zero for an arm
            without a force sensor: see the backend).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench_in_tool: np.ndarray


class RobotInterface(Protocol):
    """A robot the hardware loop drives (a real arm's client or a simulator)."""

    name: str
    """The backend's name, for messages and the run's metrics."""

    measures_wrench: bool
    """Whether :attr:`Reading.wrench_in_tool` is measured (a stack with a force task needs it)."""

    def read_state(self) -> Reading:
        """The arm's state before control starts (for the start check), without moving it."""

    def start(self, send_commands: bool, period_s: float) -> None:
        """Start reading the arm and, if ``send_commands``, commanding it every ``period_s`` [s].

        Without ``send_commands`` (a dry run) the arm is only read: no motion is started and
        :meth:`send` is never called.
        """

    def read(self) -> Reading | None:
        """The latest measurement, or None if none came since the previous call."""

    def send(self, command: np.ndarray) -> None:
        """Send this period's command (joint accelerations [rad/s^2])."""

    def hold(self) -> None:
        """Keep the last commanded joint velocity (zero acceleration) for this period.

        Instead of a new command: an overrun under the policy ``hold``, a period without a
        fresh measurement.
        """

    def fault(self) -> str | None:
        """The interface's own error (a lost connection, a refused command), or None."""

    def stop(self) -> None:
        """Bring the arm to rest through the interface's own stop; safe to call twice."""

    def close(self) -> None:
        """Release the connection (after :meth:`stop`)."""
