"""The package's own simulator as a robot interface: the hardware loop without hardware.

:class:`SimulatedRobot` lets :func:`wbc.hw.loop.run_on_robot` drive a
:class:`~wbc.sim.simulator.Simulator` in real time, the way it drives an arm: every
:meth:`~SimulatedRobot.read` advances the plant by one control period under the command sent in
the period before (zero acceleration, the last commanded velocity kept, if none was sent), so
that time passes on the plant whether or not the loop sends anything (a dry run, an overrun).
"""

from __future__ import annotations

import numpy as np

from wbc.hw.interface import Reading
from wbc.sim.simulator import Observation, Simulator


class SimulatedRobot:
    """A :class:`~wbc.sim.simulator.Simulator` behind the :class:`~wbc.hw.interface.RobotInterface`.

    Args:
        simulator: the plant, at the loop's control rate, in the acceleration actuation; it is
            reset here (its initial state is where the arm stands before the run).
    """

    name = "simulator"
    measures_wrench = True

    def __init__(self, simulator: Simulator):
        self.sim = simulator
        self._obs: Observation = simulator.reset()
        self._command = np.zeros(simulator.robot.nv)
        self._started = False
        self._first = True
        self.stopped = False
        self.commands_sent = 0

    @staticmethod
    def _reading(obs: Observation) -> Reading:
        return Reading(obs.t, obs.q.copy(), obs.v.copy(), obs.wrench_in_tool.copy())

    def read_state(self) -> Reading:
        """The plant's current state."""
        return self._reading(self._obs)

    def start(self, send_commands: bool, period_s: float) -> None:
        """Start the run (the plant advances from the next :meth:`read`)."""
        self._started = True

    def read(self) -> Reading | None:
        """One control period of the plant under the pending command; its observation."""
        if not self._started or self.stopped:
            return None
        if self._first:
            self._first = False
        else:
            self._obs = self.sim.step(self._command)
        self._command = np.zeros_like(self._command)
        return self._reading(self._obs)

    def send(self, command: np.ndarray) -> None:
        """The joint accelerations [rad/s^2] of the next period."""
        self._command = np.array(command, dtype=float)
        self.commands_sent += 1

    def hold(self) -> None:
        """Zero acceleration for the next period: the arm keeps its velocity."""
        self._command = np.zeros_like(self._command)

    def fault(self) -> str | None:
        """The plant's stop (a diverged state, a refused command), as text."""
        return None if self._obs.stop is None else str(self._obs.stop)

    def stop(self) -> None:
        """No more periods."""
        self.stopped = True

    def close(self) -> None:
        """Nothing to release."""
