"""Why a run ended before its duration: a typed result, not an exception or a loose string."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class StopKind(str, Enum):
    """What ended the run."""

    NORMAL_FORCE = "normal_force"
    """The true normal contact force crossed the cell's limit."""
    LATERAL_FORCE = "lateral_force"
    """The true lateral contact force crossed the cell's limit."""
    MEASUREMENT = "measurement"
    """A measurement was NaN or infinite."""
    SINGULAR = "singular"
    """The tool's roll-pitch-yaw angles reached their singularity (pitch = +-pi/2)."""
    CONTROLLER = "controller"
    """The controller raised (a singular model, a bad value in a task)."""
    SOLVER = "solver"
    """The solver found no solution."""
    RANK_LOSS = "rank_loss"
    """Level 1 lost rank: fewer independent rows than equality plus active inequality rows, so
    its constraints cannot all be guaranteed and the operation is aborted (Solanes 4.6.2)."""
    PLANT = "plant"
    """The plant refused a step (a non-finite command)."""
    DIVERGED = "diverged"
    """The plant's state is no longer finite, or a joint moves far beyond its limit."""
    INTERRUPTED = "interrupted"
    """The user interrupted the run (Ctrl-C)."""


@dataclass(frozen=True)
class Stop:
    """A safety stop.

    Attributes:
        kind: what ended the run: a :class:`StopKind`, or a kind of the hardware loop's own
            (:class:`wbc.hw.interface.HwStopKind`).
        t: when [s].
        detail: what happened, in words.
        value: the value that crossed the limit (a force [N]), if any.
        limit: the limit it crossed, if any.
    """

    kind: Enum
    t: float
    detail: str
    value: float | None = None
    limit: float | None = None

    def __str__(self) -> str:
        if self.kind is StopKind.INTERRUPTED:  # the user's choice, not a safety stop
            return f"{self.detail} at t = {self.t:.3f} s"
        return f"safety stop at t = {self.t:.3f} s: {self.detail}"
