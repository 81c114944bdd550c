r"""Latency of the actuation: the command reaches the servo a whole number of plant steps late.

A real arm applies a command some time after the controller computed it (bus, interpolation,
the servo's own cycle); Solanes et al. 3.6.2 name such delays as why a real system may not cross a
constraint boundary in one step. The scenario declares the delay in whole control periods and
plant steps (``plant.command_delay``); the plant holds a ring buffer of the commands of the last
``D = periods * steps_per_period + steps`` plant steps and applies, at plant step ``k``, the
command of step ``k - D``. Before the first command has come through, the plant applies the
*hold* command given at reset (zero acceleration: the arm holds its velocity; for the torque
actuation the torque that holds the arm at its initial state).

Jitter and lost commands (``plant.command_delay.jitter``, ``drop_probability``): what a
hardware loop measures is not one fixed latency but a spread of them, and now and then a cycle
whose command never reaches the arm. Each control period's command then gets an extra delay of
its own, drawn from the declared distribution in seconds, rounded to the nearest plant step,
never negative and at most the declared maximum; with probability ``drop_probability`` it is
lost instead. A command arrives ``D + j_k`` plant steps after its period began (``j_k`` its
extra delay); the servo applies the newest command that has arrived (one overtaken by a newer
command is discarded when it arrives late, as a sequence-numbered link does), and holds it
through lost ones. The draws come from two seeded streams of their own (:data:`JITTER_STREAM`,
:data:`DROP_STREAM`), seeded by the reset seed (the scenario's): the same scenario and seed give
the same bits, and turning the losses on leaves the delays unchanged. Without ``jitter`` and
``drop_probability`` nothing is drawn (the same bits as before they existed); with a jitter that
is always zero and no loss the plant takes the same steps, bit for bit, as the fixed delay.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from wbc.core.declaration import Declaration

__all__ = [
    "DROP_STREAM",
    "JITTER_STREAM",
    "MAX_DELAY_STEPS",
    "MAX_JITTER_S",
    "CommandDelay",
    "CommandDelaySpec",
    "CommandLink",
    "CommandTiming",
    "JitterSpec",
]

MAX_DELAY_STEPS = 100_000
"""Longest command delay [plant steps]: 100 s at the default 1 ms step, far beyond any arm."""

MAX_JITTER_S = 10.0
"""Longest extra delay a jitter may declare [s]: ten seconds, far beyond any arm's link."""

JITTER_STREAM, DROP_STREAM = 2, 3
"""Second words of the seeds ``(seed, 2)`` and ``(seed, 3)`` of the extra delays' and the losses'
generators: streams apart from the sensor's noise ``(seed)`` and spikes ``(seed, 1)``."""

_UNIFORM_FIELDS, _NORMAL_FIELDS = ("low", "high"), ("mean", "std", "max")


class JitterSpec(Declaration):
    """The distribution of a period's extra command delay [s] (rounded to plant steps).

    ``uniform``: between ``low`` and ``high``; ``normal``: of mean ``mean`` and standard
    deviation ``std``, a draw below zero taken as zero and one above ``max`` as ``max``.
    """

    distribution: Literal["uniform", "normal"] = Field(
        description="uniform (low, high) or normal (mean, std, max)"
    )
    low: float | None = Field(None, ge=0, le=MAX_JITTER_S, description="uniform: shortest [s]")
    high: float | None = Field(None, ge=0, le=MAX_JITTER_S, description="uniform: longest [s]")
    mean: float | None = Field(None, ge=0, le=MAX_JITTER_S, description="normal: mean [s]")
    std: float | None = Field(None, ge=0, le=MAX_JITTER_S, description="normal: std [s]")
    max: float | None = Field(
        None, ge=0, le=MAX_JITTER_S, description="normal: longest [s]; longer draws are cut"
    )

    @model_validator(mode="after")
    def _check(self) -> JitterSpec:
        own, other = (
            (_UNIFORM_FIELDS, _NORMAL_FIELDS)
            if self.distribution == "uniform"
            else (_NORMAL_FIELDS, _UNIFORM_FIELDS)
        )
        given = [k for k in other if getattr(self, k) is not None]
        if given:
            raise ValueError(
                f"{', '.join(given)} is not a parameter of the {self.distribution} distribution "
                f"(it takes {', '.join(own)} [s])"
            )
        missing = [k for k in own if getattr(self, k) is None]
        if missing:
            raise ValueError(
                f"the {self.distribution} distribution needs {', '.join(missing)} [s] "
                f"(it takes {', '.join(own)})"
            )
        if self.distribution == "uniform" and self.given("high") < self.given("low"):
            raise ValueError(f"high ({self.high} s) is below low ({self.low} s)")
        if self.distribution == "normal" and self.given("max") < self.given("mean"):
            raise ValueError(f"max ({self.max} s) is below mean ({self.mean} s)")
        return self

    def given(self, name: str) -> float:
        """A parameter of the declared distribution [s] (the validation made sure it is given)."""
        value: float | None = getattr(self, name)
        if value is None:
            raise ValueError(f"the {self.distribution} distribution needs {name} [s]")
        return value

    @property
    def longest(self) -> float:
        """The longest extra delay [s]: ``high`` or ``max``."""
        return self.given("high") if self.distribution == "uniform" else self.given("max")


class CommandDelaySpec(Declaration):
    """How late the plant applies a command (added up: ``periods`` control periods + ``steps``)."""

    periods: int = Field(
        0, ge=0, le=MAX_DELAY_STEPS, description="delay in whole control periods [-]"
    )
    steps: int = Field(0, ge=0, le=MAX_DELAY_STEPS, description="extra delay in plant steps [-]")
    jitter: JitterSpec | None = Field(
        None,
        description="a further delay of each period's command, drawn per period [s], rounded "
        "to plant steps",
    )
    drop_probability: float = Field(
        0.0, ge=0, le=1, description="probability that a period's command is lost [-]"
    )

    def plant_steps(self, steps_per_period: int) -> int:
        """The fixed delay in plant steps [-] (without the jitter)."""
        return self.periods * steps_per_period + self.steps

    def timing(self, steps_per_period: int, dt: float) -> CommandTiming | None:
        """The jitter and the losses at the plant step ``dt`` [s]; None when neither is declared.

        The plant is given it with the fixed delay (:meth:`plant_steps`):
        ``Plant(..., command_delay_steps=spec.plant_steps(n), command_timing=spec.timing(n, dt))``.
        """
        if self.jitter is None and self.drop_probability == 0:
            return None
        return CommandTiming(dt, self.jitter, self.drop_probability)


@dataclass(frozen=True)
class CommandTiming:
    """How a period's command is delayed further, or lost (:class:`CommandDelaySpec`).

    Attributes:
        dt: the plant step [s].
        jitter: the extra delay's distribution, or None (no extra delay).
        drop_probability: the probability that a period's command is lost [-].
    """

    dt: float
    jitter: JitterSpec | None = None
    drop_probability: float = 0.0

    @property
    def longest_steps(self) -> int:
        """The longest extra delay [plant steps] (the declared maximum, rounded down)."""
        if self.jitter is None:
            return 0
        return math.floor(self.jitter.longest / self.dt + 1e-9)

    def to_steps(self, delay: float) -> int:
        """An extra delay [s] in plant steps: the nearest, never negative, at most the longest."""
        return min(max(math.floor(delay / self.dt + 0.5), 0), self.longest_steps)


class CommandLink:
    """The link from the controller to the servo: each period's command delayed or lost.

    :meth:`send` enters a period's command with its draws; :meth:`segments` says which command
    the plant enters into its fixed delay line at each of the period's steps: the newest that
    has arrived (before the first, the hold command given at :meth:`reset`).

    Args:
        timing: the jitter and the losses.

    Attributes:
        extra_steps: each period's extra delay [plant steps], -1 for a lost command.
    """

    def __init__(self, timing: CommandTiming):
        self.timing = timing
        self.extra_steps: list[int] = []
        self._pending: list[tuple[int, int, np.ndarray]] = []  # (arrival step, period, command)
        self._current: np.ndarray | None = None
        self._current_period = -1
        self._jitter_rng = np.random.default_rng((0, JITTER_STREAM))  # as reset(seed=None)
        self._drop_rng = np.random.default_rng((0, DROP_STREAM))

    def reset(self, hold: np.ndarray, seed: int | None) -> None:
        """Empty the link; ``hold`` is entered until the first command arrives."""
        self._jitter_rng = np.random.default_rng((seed or 0, JITTER_STREAM))
        self._drop_rng = np.random.default_rng((seed or 0, DROP_STREAM))
        self._pending.clear()
        self._current = np.array(hold, dtype=float)
        self._current_period = -1
        self.extra_steps = []

    def _draw_steps(self) -> int:
        j = self.timing.jitter
        if j is None:
            return 0
        if j.distribution == "uniform":
            delay = self._jitter_rng.uniform(j.given("low"), j.given("high"))
        else:
            delay = self._jitter_rng.normal(j.given("mean"), j.given("std"))
        return self.timing.to_steps(delay)

    def send(self, command: np.ndarray, step: int) -> None:
        """The command of the period that begins at plant step ``step`` [-]: draw its fate."""
        if self._current is None:
            raise RuntimeError("CommandLink.send called before reset()")
        extra = self._draw_steps()  # drawn lost or not: the delays do not depend on the losses
        lost = self.timing.drop_probability > 0 and (
            self._drop_rng.random() < self.timing.drop_probability
        )
        period = len(self.extra_steps)
        self.extra_steps.append(-1 if lost else extra)
        if not lost:
            item = (step + extra, period, np.array(command, dtype=float))
            bisect.insort(self._pending, item, key=lambda p: (p[0], p[1]))

    def segments(self, step: int, n_steps: int) -> list[tuple[int, np.ndarray]]:
        """The commands to enter over plant steps ``[step, step + n_steps)``, in runs.

        Returns:
            ``(steps, command)`` runs that add up to ``n_steps``; the arrivals they pass are
            taken off the link.
        """
        if self._current is None:
            raise RuntimeError("CommandLink.segments called before reset()")
        runs: list[tuple[int, np.ndarray]] = []
        at, end = step, step + n_steps
        while self._pending and self._pending[0][0] < end:
            arrival, period, command = self._pending.pop(0)
            if period < self._current_period:
                continue  # overtaken by a newer command: discarded
            if arrival > at:
                runs.append((arrival - at, self._current))
                at = arrival
            self._current, self._current_period = command, period
        runs.append((end - at, self._current))
        return [(n, c) for n, c in runs if n > 0]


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
