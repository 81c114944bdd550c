"""The base of every declaration model: unknown keys, non-finite and absurdly large numbers refused.

Every model read from a YAML declaration derives from :class:`Declaration` (through
:class:`wbc.core.spec.Spec`, or directly for the simulated world's specs, which do not depend on the
rest of wbc): a key it does not know is an error, and so is a NaN or an infinity wherever a
number is expected, and a number (not an integer) beyond :data:`MAX_MAGNITUDE` in magnitude.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, field_validator

__all__ = ["MAX_MAGNITUDE", "Declaration"]

MAX_MAGNITUDE = 1.0e9
"""Largest magnitude of a number of a declaration, in its SI unit (gains, stiffnesses, times,
rates, sizes, limits): beyond a billion a value is a typing error, and the arithmetic of a tick
that mixes it with millimetres and milliseconds has lost its precision. Integers (counts,
seeds) are not bounded by it."""


def _too_large(value: Any, nested: bool = False) -> float | None:
    """The first float beyond :data:`MAX_MAGNITUDE` in a value, or None.

    Lists are searched, and the direct values of a mapping (mappings inside it are validated by
    their own models).
    """
    if isinstance(value, float):
        return value if abs(value) > MAX_MAGNITUDE else None
    if isinstance(value, (list, tuple)):
        for item in value:
            found = _too_large(item, True)
            if found is not None:
                return found
    elif isinstance(value, dict) and not nested:
        for item in value.values():
            if isinstance(item, float) and abs(item) > MAX_MAGNITUDE:
                return item
    return None


class Declaration(BaseModel):
    """Base of every declaration model (see the module)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    @field_validator("*")
    @classmethod
    def _not_absurdly_large(cls, value: Any) -> Any:
        found = _too_large(value)
        if found is not None:
            raise ValueError(
                f"{found:g} is out of range: numbers of a declaration are at most "
                f"{MAX_MAGNITUDE:g} in magnitude"
            )
        return value
