"""The control period and the plant steps in it, derived once, with one tolerance.

A scenario's controller runs every ``T = 1 / controller.rate_hz`` seconds and its plant steps
``dt`` seconds; the period must be a whole number of plant steps. The scenario's declaration
(:class:`wbc.runs.scenario.ScenarioSpec`), the simulator and the force sensor all use
:func:`plant_steps_per_period`, so a rate that one accepts the others accept too.
"""

from __future__ import annotations

import math

WHOLE_STEPS_RTOL = 1.0e-6
"""Relative tolerance of "a whole number of plant steps": ``|T/dt - n| <= 1e-6 T/dt``, far
above the round-off of ``T/dt`` (1e-16 relative) and far below a step's worth of error."""


def control_period(rate_hz: float) -> float:
    """The control period ``1 / rate_hz`` [s] (inf for a rate that underflows)."""
    return 1.0 / rate_hz


def plant_steps_per_period(rate_hz: float, plant_dt: float) -> int:
    """The number of plant steps ``n = T / dt`` in one control period ``T = 1 / rate_hz``.

    Args:
        rate_hz: the control rate [Hz], positive.
        plant_dt: the plant step [s], positive.

    Raises:
        ValueError: a rate or step that is not positive and finite, or a period that is not a
            whole number (>= 1) of plant steps (within :data:`WHOLE_STEPS_RTOL`).
    """
    if not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise ValueError(f"the control rate must be positive [Hz], got {rate_hz}")
    if not (plant_dt > 0 and math.isfinite(plant_dt)):
        raise ValueError(f"the plant step must be a positive time [s], got {plant_dt}")
    ratio = control_period(rate_hz) / plant_dt
    steps = round(ratio) if math.isfinite(ratio) else 0
    if steps < 1 or abs(ratio - steps) > WHOLE_STEPS_RTOL * ratio:
        raise ValueError(
            f"the control period 1/{rate_hz:g} Hz must be a whole number of plant steps of "
            f"{plant_dt:g} s, not {ratio:.6g}"
        )
    return steps
