r"""Latency of the actuation: the command reaches the servo a whole number of plant steps late.

A real arm applies a command some time after the controller computed it (bus, interpolation,
the servo's own cycle); Solanes et al. 3.6.2 name such delays as why a real system may not cross a
constraint boundary in one step. The scenario declares the delay in whole control periods and
plant steps (``plant.command_delay``); the plant holds a ring buffer of the commands of the last
``D = periods * steps_per_period + steps`` plant steps and applies, at plant step ``k``, the
command of step ``k - D``. Before the first command has come through, the plant applies the
*hold* command given at reset (zero acceleration: the arm holds its velocity; for the torque
actuation the torque that holds the arm at its initial state).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from wbc.declaration import Declaration

__all__ = ["MAX_DELAY_STEPS", "CommandDelay", "CommandDelaySpec"]

MAX_DELAY_STEPS = 100_000
"""Longest command delay [plant steps]: 100 s at the default 1 ms step, far beyond any arm."""


class CommandDelaySpec(Declaration):
    """How late the plant applies a command (added up: ``periods`` control periods + ``steps``)."""

    periods: int = Field(
        0, ge=0, le=MAX_DELAY_STEPS, description="delay in whole control periods [-]"
    )
    steps: int = Field(0, ge=0, le=MAX_DELAY_STEPS, description="extra delay in plant steps [-]")

    def plant_steps(self, steps_per_period: int) -> int:
        """The whole delay in plant steps [-]."""
        return self.periods * steps_per_period + self.steps


class CommandDelay:
    """A ring buffer delaying a command by ``steps`` plant steps.

    Args:
        steps: the delay [plant steps], >= 1.
        size: the command's length (nv).
    """

    def __init__(self, steps: int, size: int):
        if steps < 1:
            raise ValueError(f"a command delay is at least one plant step, got {steps}")
        self.steps = int(steps)
        self._buffer = np.zeros((self.steps, size))
        self._next = 0

    def reset(self, hold: np.ndarray) -> None:
        """Fill the line with the ``hold`` command (applied until the first command comes out)."""
        self._buffer[:] = hold
        self._next = 0

    def push(self, command: np.ndarray) -> np.ndarray:
        """Enter this step's command; return the one of ``steps`` plant steps ago (a copy)."""
        slot = self._buffer[self._next]
        out = slot.copy()
        slot[:] = command
        self._next = (self._next + 1) % self.steps
        return out
