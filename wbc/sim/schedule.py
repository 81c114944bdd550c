r"""Piecewise-linear keyframe schedules of scalars or vectors.

A schedule is a list of keys ``(t_i, v_i)`` with strictly increasing times. Between two keys the
value is interpolated linearly; before the first key it equals the first value and after the last
key the last value (no extrapolation):

.. math::

    v(t) = v_i + \frac{t - t_i}{t_{i+1} - t_i} (v_{i+1} - v_i), \qquad t_i \le t < t_{i+1}.

The rate :math:`\dot v(t)` is the slope of the segment that contains ``t`` (right-sided at a key,
so a ramp starting at ``t_0`` already moves at ``t_0``) and zero outside ``[t_0, t_n)``.

In YAML a schedule is written as a plain list of keys::

    tilt_schedule:
      - {t: 0.0, value: [0.0, 0.0, 0.0]}    # [s], [rad]
      - {t: 10.0, value: [0.1, 0.0, 0.0]}
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence

import numpy as np
from pydantic import Field, RootModel, model_validator

from wbc.core.declaration import Declaration

__all__ = ["Schedule", "ScheduleKey", "ScheduleSpec", "check_schedule_dim"]


class ScheduleKey(Declaration):
    """One keyframe of a schedule."""

    t: float = Field(description="Time of the key [s].")
    value: float | list[float] = Field(
        description="Value at the key: a scalar or a vector; unit of the scheduled quantity."
    )


class ScheduleSpec(RootModel[list[ScheduleKey]]):
    """A keyframe schedule: a list of ``{t: [s], value: scalar | vector}``.

    Validated: at least one key, times strictly increasing, every value of the same shape, all
    values finite.
    """

    @model_validator(mode="after")
    def _check_keys(self) -> ScheduleSpec:
        keys = self.root
        if not keys:
            raise ValueError("a schedule needs at least one key {t: [s], value: ...}")
        for i in range(1, len(keys)):
            if not keys[i].t > keys[i - 1].t:
                raise ValueError(
                    f"schedule times must be strictly increasing: key {i} has t={keys[i].t} s "
                    f"after t={keys[i - 1].t} s"
                )
        first_shape = _shape_of(keys[0].value)
        for i, key in enumerate(keys):
            shape = _shape_of(key.value)
            if shape != first_shape:
                raise ValueError(
                    f"all schedule values must have the same shape: key 0 is "
                    f"{_describe_shape(first_shape)}, key {i} is {_describe_shape(shape)}"
                )
            if not all(math.isfinite(x) for x in np.ravel(key.value)):
                raise ValueError(f"schedule value of key {i} is not finite: {key.value}")
            if not math.isfinite(key.t):
                raise ValueError(f"schedule time of key {i} is not finite: {key.t}")
        if first_shape == (0,):
            raise ValueError("schedule vector values must not be empty")
        return self

    @property
    def dim(self) -> int | None:
        """Length of the vector values, or None for a scalar schedule."""
        shape = _shape_of(self.root[0].value)
        return None if shape == () else shape[0]


def check_schedule_dim(spec: ScheduleSpec | None, dim: int | None, what: str) -> None:
    """Raise ValueError unless ``spec`` (if given) holds scalars (``dim=None``) or ``dim``-vectors.

    Args:
        spec: The schedule spec, or None (always accepted).
        dim: Required vector length, or None for a scalar schedule.
        what: Name of the field, for the message.
    """
    if spec is None:
        return
    if spec.dim != dim:
        want = "scalars" if dim is None else f"vectors of length {dim}"
        got = "scalars" if spec.dim is None else f"vectors of length {spec.dim}"
        raise ValueError(f"{what} must hold {want}, got {got}")


def _shape_of(value: float | Sequence[float]) -> tuple[int, ...]:
    return () if isinstance(value, (int, float)) else (len(value),)


def _describe_shape(shape: tuple[int, ...]) -> str:
    return "a scalar" if shape == () else f"a vector of length {shape[0]}"


class Schedule:
    """Piecewise-linear keyframe schedule, constant outside its keys.

    Args:
        times: Key times [s], strictly increasing, at least one.
        values: Key values, shape ``(n,)`` for a scalar schedule or ``(n, dim)`` for a vector one.

    Raises:
        ValueError: If the times are not strictly increasing or the shapes do not match.
    """

    __slots__ = (
        "_n",
        "_scalar",
        "_slopes",
        "_slopes_list",
        "_times",
        "_times_list",
        "_values",
        "_values_list",
        "_zero_list",
        "_zero_rate",
    )

    def __init__(
        self, times: Sequence[float], values: Sequence[float | Sequence[float]] | np.ndarray
    ) -> None:
        times_arr = np.asarray(times, dtype=float).reshape(-1)
        values_arr = np.asarray(values, dtype=float)
        if times_arr.size == 0:
            raise ValueError("a schedule needs at least one key")
        if values_arr.shape[0] != times_arr.size or values_arr.ndim not in (1, 2):
            raise ValueError(
                f"schedule values must have shape (n,) or (n, dim) with n={times_arr.size} "
                f"times, got {values_arr.shape}"
            )
        if np.any(np.diff(times_arr) <= 0.0):
            raise ValueError(f"schedule times must be strictly increasing, got {times_arr}")
        self._scalar = values_arr.ndim == 1
        self._times = times_arr
        self._times_list = times_arr.tolist()
        self._values = values_arr.reshape(times_arr.size, -1).copy()
        self._n = times_arr.size
        if self._n > 1:
            dt = np.diff(times_arr)[:, None]
            self._slopes = np.diff(self._values, axis=0) / dt
        else:
            self._slopes = np.zeros((0, self._values.shape[1]))
        self._zero_rate = np.zeros(self._values.shape[1])
        self._values_list = self._values.tolist()
        self._slopes_list = self._slopes.tolist()
        self._zero_list = [0.0] * self._values.shape[1]

    @classmethod
    def from_spec(cls, spec: ScheduleSpec | Sequence[dict]) -> Schedule:
        """Build a schedule from its validated spec (or a raw list of ``{t, value}`` dicts)."""
        if not isinstance(spec, ScheduleSpec):
            spec = ScheduleSpec.model_validate(spec)
        keys = spec.root
        return cls([k.t for k in keys], [k.value for k in keys])

    @classmethod
    def constant(cls, value: float | Sequence[float]) -> Schedule:
        """A schedule that always returns ``value``."""
        return cls([0.0], [value])

    def compiled(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times (n,), values (n, dim), slopes (n - 1, dim))`` for the compiled plant (copies).

        The compiled schedule (``src/schedule.hpp``) interpolates with these slopes, so it gives
        the values of :meth:`value_and_rate` bit for bit.
        """
        return (
            np.ascontiguousarray(self._times),
            np.ascontiguousarray(self._values),
            np.ascontiguousarray(self._slopes.reshape(-1, self._values.shape[1])),
        )

    @property
    def times(self) -> np.ndarray:
        """Key times [s] (copy)."""
        return self._times.copy()

    @property
    def values(self) -> np.ndarray:
        """Key values, ``(n,)`` or ``(n, dim)`` (copy)."""
        return self._values[:, 0].copy() if self._scalar else self._values.copy()

    @property
    def is_scalar(self) -> bool:
        """True for a scalar schedule."""
        return self._scalar

    @property
    def dim(self) -> int | None:
        """Vector length, or None for a scalar schedule."""
        return None if self._scalar else self._values.shape[1]

    @property
    def is_constant(self) -> bool:
        """True if the value never changes."""
        return self._n == 1 or bool(np.all(self._slopes == 0.0))

    def _segment(self, t: float) -> int:
        """Index ``i`` of the segment ``[t_i, t_{i+1})`` containing t; -1 before, n-1 after."""
        return bisect_right(self._times_list, t) - 1

    def value(self, t: float) -> float | np.ndarray:
        """Value at time t [s]: a float for a scalar schedule, a new array for a vector one."""
        i = self._segment(t)
        if i < 0:
            out = self._values[0]
        elif i >= self._n - 1:
            out = self._values[-1]
        else:
            out = self._values[i] + (t - self._times_list[i]) * self._slopes[i]
        return float(out[0]) if self._scalar else out.copy()

    __call__ = value

    def value_and_rate(self, t: float) -> tuple[list[float], list[float]]:
        """Value and rate at t as plain lists of floats (length 1 for a scalar schedule).

        The fast path used by the plant each step (the lists may be shared: do not modify them);
        :meth:`value` and :meth:`rate` return arrays.
        """
        i = bisect_right(self._times_list, t) - 1
        if i < 0:
            return self._values_list[0], self._zero_list
        if i >= self._n - 1:
            return self._values_list[-1], self._zero_list
        s = t - self._times_list[i]
        slope = self._slopes_list[i]
        return [v + s * k for v, k in zip(self._values_list[i], slope, strict=True)], slope

    def rate(self, t: float) -> float | np.ndarray:
        """Time derivative at t [unit/s]: slope of the segment containing t, 0 outside the keys."""
        i = self._segment(t)
        out = self._zero_rate if i < 0 or i >= self._n - 1 else self._slopes[i]
        return float(out[0]) if self._scalar else out.copy()

    def __repr__(self) -> str:
        return f"Schedule(times={self._times.tolist()}, values={self.values.tolist()})"
