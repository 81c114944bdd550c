r"""Six-axis force/torque sensor model and wrench frame transforms.

Signal chain (one :meth:`ForceTorqueSensor.step` per PLANT step ``dt``):

1. First-order low-pass at the plant rate (Solanes 6.1: 73 Hz in the Net F/T electronics),
   discretised exactly for an input held constant over the step (zero-order hold); compiled,
   ``PlantCore.low_pass_step``, which the compiled plant runs at every step of a period:

   .. math::  y_k = y_{k-1} + \alpha (u_k - y_{k-1}), \qquad
              \alpha = 1 - e^{-dt/\tau}, \quad \tau = \frac{1}{2 \pi f_c}.

   ``u_k`` is the wrench passed to the k-th call (held over that step); after the call the state is
   the filter output at the END of the step. A step input of size ``F`` thus gives exactly
   ``F (1 - exp(-k dt / tau))`` after ``k`` steps.
2. Sampling at the controller rate: every ``steps_per_sample`` plant steps the filter output is
   sampled (the controller period must be a whole number of plant steps). A sample is also taken at
   :meth:`~ForceTorqueSensor.reset`.
3. Delay by ``delay_samples`` whole samples (the output before enough samples exist is the initial
   state).
4. Output = delayed sample + ``bias`` + Gaussian noise (one independent draw per output sample,
   standard deviations ``noise_std_force`` on Fx, Fy, Fz and ``noise_std_torque`` on Tx, Ty, Tz),
   from a ``numpy.random.Generator`` seeded at reset: the same seed gives identical outputs.

5. Faults (:class:`SensorFaultsSpec`, all off by default, so that a scenario without them gives
   the same bits as before they existed), applied to the output sample in this order:

   - *spikes*: a Poisson process of rate ``rate`` [1/s], thinned to at most one spike per
     sample (probability ``1 - exp(-rate T_s)`` per sample of period ``T_s``); a spike adds
     ``+-amplitude`` [N] to one force axis (axis and sign drawn uniformly) of that one sample.
     The draws come from a generator of their own, seeded by the reset seed (the scenario's),
     so turning spikes on leaves the noise sequence unchanged and reruns give the same spikes;
   - *stuck*: from the first sample at or after ``start`` [s] (for ``duration`` [s], or to the
     end) the output stays at that sample's value, bit for bit, as a frozen driver or a
     saturated amplifier does;
   - *dropout*: samples in ``[start, start + duration)`` [s] are lost; the driver then reports
     ``nan`` (the default: a reader that checks finiteness sees the loss, and the controller
     stops with a named reason), ``hold`` (the last good output is repeated, as many drivers
     do) or ``zero``.

   :attr:`ForceTorqueSensor.fault_flags` says which faults shaped the current output (bit mask:
   1 dropout, 2 stuck, 4 spike); the simulator records it as the ``sensor_fault`` column when
   faults are declared, and the metrics warn about it (the simulator knows the truth; the
   controller has no stuck detector: a real one needs the sensor's noise statistics).

Wrenches are ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in [N] and [N m], expressed in the sensor frame.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from wbc._core import PlantCore
from wbc.core.declaration import Declaration
from wbc.core.timeseries import Column
from wbc.core.timing import plant_steps_per_period

__all__ = [
    "FAULT_DROPOUT",
    "FAULT_SPIKE",
    "FAULT_STUCK",
    "MAX_WRENCH",
    "DropoutSpec",
    "ForceTorqueSensor",
    "SensorFaultsSpec",
    "SensorSpec",
    "SpikesSpec",
    "StuckSpec",
    "wrench_transform",
    "wrench_transform_matrix",
]

MAX_WRENCH = 1.0e6
"""Largest bias and noise standard deviation of the sensor model [N, N m]: a thousand times the
range of any arm's force/torque sensor; beyond it a value is a typing error, not a sensor."""


FAULT_DROPOUT, FAULT_STUCK, FAULT_SPIKE = 1, 2, 4
"""Bits of :attr:`ForceTorqueSensor.fault_flags` and of the ``sensor_fault`` column."""

_SPIKE_STREAM = 1
"""Second word of the spike generator's seed ``(seed, 1)``: a stream apart from the noise's."""

SENSOR_FAULT_COLUMN = Column(
    "sensor_fault",
    "-",
    "sensor faults in the wrench read at this tick (bit mask: 1 dropout, 2 stuck, 4 spike)",
)


class DropoutSpec(Declaration):
    """Samples lost over a time window."""

    start: float = Field(ge=0, description="first lost sample at or after this time [s]")
    duration: float = Field(gt=0, description="length of the window [s]")
    reading: Literal["nan", "hold", "zero"] = Field(
        "nan",
        description="what the driver reports for a lost sample: nan, the last good output "
        "(hold) or zero",
    )


class StuckSpec(Declaration):
    """The output freezes from a time on."""

    start: float = Field(ge=0, description="the sample at or after this time is kept [s]")
    duration: float | None = Field(
        None, gt=0, description="how long it stays frozen [s]; null: to the end of the run"
    )


class SpikesSpec(Declaration):
    """Random single-sample spikes on the force axes."""

    rate: float = Field(gt=0, le=1.0e6, description="mean number of spikes per second [1/s]")
    amplitude: float = Field(
        gt=0, le=MAX_WRENCH, description="size of a spike on one force axis [N]"
    )
    start: float = Field(0.0, ge=0, description="no spike before this time [s]")


class SensorFaultsSpec(Declaration):
    """Faults of the sensor's output (each off unless declared)."""

    dropout: DropoutSpec | None = Field(None, description="lost samples over a window")
    stuck: StuckSpec | None = Field(None, description="the output frozen from a time on")
    spikes: SpikesSpec | None = Field(None, description="random single-sample spikes")

    @property
    def any(self) -> bool:
        """Whether a fault is declared."""
        return any(f is not None for f in (self.dropout, self.stuck, self.spikes))


class SensorSpec(Declaration):
    """Parameters of the force/torque sensor model."""

    cutoff_hz: float | None = Field(
        73.0,
        gt=0,
        description="Cut-off frequency f_c of the first-order low-pass [Hz] (Solanes: 73 Hz); "
        "null disables the filter.",
    )
    noise_std_force: float = Field(
        0.0,
        ge=0,
        le=MAX_WRENCH,
        description="Standard deviation of the noise on each force axis [N].",
    )
    noise_std_torque: float = Field(
        0.0,
        ge=0,
        le=MAX_WRENCH,
        description="Standard deviation of the noise on each torque axis [N m].",
    )
    bias: list[float] = Field(
        default_factory=lambda: [0.0] * 6,
        description="Constant offset [Fx, Fy, Fz, Tx, Ty, Tz] added to the output [N, N m].",
    )
    delay_samples: int = Field(
        0, ge=0, le=1_000_000, description="Output delay in whole controller samples [-]."
    )
    seed: int | None = Field(
        0, ge=0, description="Seed of the noise generator used when reset() gets no seed [-]."
    )
    faults: SensorFaultsSpec = Field(
        default_factory=SensorFaultsSpec,
        description="Output faults: dropout, stuck value, spikes (none by default).",
    )

    @field_validator("bias")
    @classmethod
    def _six_values(cls, bias: list[float]) -> list[float]:
        if len(bias) != 6:
            raise ValueError(
                f"bias must have 6 values [Fx, Fy, Fz in N, Tx, Ty, Tz in N m], got {len(bias)}"
            )
        if not all(math.isfinite(b) and abs(b) <= MAX_WRENCH for b in bias):
            raise ValueError(f"bias values must be finite and within +-{MAX_WRENCH:g} [N, N m]")
        return bias


class ForceTorqueSensor:
    """Filtered, sampled, delayed, biased and noisy 6-axis wrench measurement.

    Args:
        spec: Sensor parameters (a dict is validated; None uses the defaults).
        plant_dt: Plant step [s]; :meth:`step` is called once per plant step.
        controller_rate_hz: Output sample rate [Hz] (the controller rate); its period must be a
            whole number of plant steps.

    Raises:
        ValueError: If ``plant_dt`` or ``controller_rate_hz`` is not positive, or the controller
            period is not a whole number of plant steps.
    """

    def __init__(
        self,
        spec: SensorSpec | dict | None,
        plant_dt: float,
        controller_rate_hz: float,
    ) -> None:
        if spec is None:
            spec = SensorSpec()
        elif not isinstance(spec, SensorSpec):
            spec = SensorSpec.model_validate(spec)
        steps = plant_steps_per_period(controller_rate_hz, plant_dt)
        self.spec = spec
        self._dt = float(plant_dt)
        self._steps_per_sample = int(steps)
        if spec.cutoff_hz is None:
            self._tau = 0.0
            self._alpha = 1.0
        else:
            self._tau = 1.0 / (2.0 * math.pi * spec.cutoff_hz)
            self._alpha = 1.0 - math.exp(-self._dt / self._tau)
        self._bias = np.array(spec.bias, dtype=float)
        self._noise_std = np.array([spec.noise_std_force] * 3 + [spec.noise_std_torque] * 3)
        self._noisy = bool(np.any(self._noise_std > 0.0))
        self._ready = False
        self._y = np.zeros(6)
        self._u = np.zeros(6)
        self._buffer: deque[np.ndarray] = deque(maxlen=spec.delay_samples + 1)
        self._measurement = np.zeros(6)
        self._countdown = self._steps_per_sample
        self._k = 0
        self._n_samples = 0
        self._rng = np.random.default_rng(spec.seed)
        faults = spec.faults
        self._faults = faults if faults.any else None
        self._spike_p = (
            0.0
            if faults.spikes is None
            else -math.expm1(-faults.spikes.rate * self.sample_period)  # 1 - exp(-rate T_s)
        )
        self._spike_rng = np.random.default_rng((spec.seed or 0, _SPIKE_STREAM))
        self._frozen: np.ndarray | None = None
        self._last_good = np.zeros(6)
        self._flags = 0

    # --- properties --------------------------------------------------------------------------

    @property
    def dt(self) -> float:
        """Plant step [s]."""
        return self._dt

    @property
    def sample_period(self) -> float:
        """Output sample period [s]."""
        return self._dt * self._steps_per_sample

    @property
    def steps_per_sample(self) -> int:
        """Plant steps per output sample [-]."""
        return self._steps_per_sample

    @property
    def tau(self) -> float:
        """Filter time constant [s] (0 without filter)."""
        return self._tau

    @property
    def alpha(self) -> float:
        """Filter gain per plant step ``1 - exp(-dt/tau)`` [-]."""
        return self._alpha

    @property
    def time(self) -> float:
        """Time since reset [s] (plant steps times dt)."""
        return self._k * self._dt

    @property
    def n_samples(self) -> int:
        """Output samples taken since reset, excluding the one taken at reset [-]."""
        return self._n_samples

    @property
    def measurement(self) -> np.ndarray:
        """Latest output sample [N, N m] (copy): what the controller reads."""
        return self._measurement.copy()

    @property
    def filtered(self) -> np.ndarray:
        """Current filter output at the plant rate, no delay/bias/noise [N, N m] (copy)."""
        return self._y.copy()

    @property
    def fault_flags(self) -> int:
        """Faults that shaped the latest output sample, a bit mask [-].

        Bits :data:`FAULT_DROPOUT`, :data:`FAULT_STUCK`, :data:`FAULT_SPIKE`; 0 without faults.
        """
        return self._flags

    @property
    def true_wrench(self) -> np.ndarray:
        """Last wrench passed to :meth:`step` [N, N m] (copy)."""
        return self._u.copy()

    # --- simulation --------------------------------------------------------------------------

    def reset(
        self, seed: int | None = None, initial_wrench: np.ndarray | None = None
    ) -> np.ndarray:
        """Reset the filter, the delay line and the noise generator.

        Args:
            seed: Noise seed; None uses ``spec.seed``.
            initial_wrench: Initial filter state (6,) [N, N m]; zero by default.

        Returns:
            The first output sample (taken at reset) [N, N m].
        """
        seed = self.spec.seed if seed is None else seed
        self._rng = np.random.default_rng(seed)
        self._spike_rng = np.random.default_rng((seed or 0, _SPIKE_STREAM))
        self._frozen = None
        self._last_good[:] = 0.0
        self._flags = 0
        if initial_wrench is None:
            self._y[:] = 0.0
        else:
            self._y[:] = self._check_wrench(initial_wrench)
        self._u[:] = self._y
        self._buffer.clear()
        for _ in range(self._buffer.maxlen):  # type: ignore[arg-type]
            self._buffer.append(self._y.copy())
        self._k = 0
        self._n_samples = 0
        self._countdown = self._steps_per_sample
        self._measurement = self._output(self._buffer[0], 0.0)
        self._ready = True
        return self._measurement.copy()

    def step(self, wrench_in_sensor: np.ndarray) -> bool:
        """Advance one plant step with the true wrench held over it.

        Args:
            wrench_in_sensor: True wrench (6,) in the sensor frame [N, N m].

        Returns:
            True if a new output sample was produced at the end of this step.

        Raises:
            RuntimeError: If called before :meth:`reset`.
        """
        if not self._ready:
            raise RuntimeError("ForceTorqueSensor.step() called before reset()")
        self._u[:] = wrench_in_sensor
        PlantCore.low_pass_step(self._y, self._u, self._alpha)
        return self._count_steps(1)

    def advance_filtered(self, filtered: np.ndarray, last_input: np.ndarray, n_steps: int) -> bool:
        """Take the filter's state after ``n_steps`` plant steps filtered by the compiled plant.

        The compiled plant (:mod:`wbc.sim.plant`) runs the same first-order filter
        (``PlantCore.low_pass_step``) at every step of a control period; the sampling, delay,
        bias, noise and faults of its end stay here.

        Args:
            filtered: The filter's output after the steps (6,) [N, N m].
            last_input: The wrench of the last step (6,) [N, N m].
            n_steps: Plant steps filtered since the last call, at most one sample period [-].

        Returns:
            True if a new output sample was produced at the end of the steps.
        """
        if not self._ready:
            raise RuntimeError("ForceTorqueSensor.advance_filtered() called before reset()")
        self._y[:] = filtered
        self._u[:] = last_input
        return self._count_steps(n_steps)

    def _count_steps(self, n_steps: int) -> bool:
        """Count plant steps; at the end of a sample period take the output sample."""
        if n_steps > self._countdown:
            raise RuntimeError(
                f"{n_steps} plant steps passed in one call cross a sample boundary: at most "
                f"{self._countdown} may"
            )
        self._k += n_steps
        self._countdown -= n_steps
        if self._countdown:
            return False
        self._countdown = self._steps_per_sample
        self._buffer.append(self._y.copy())
        self._measurement = self._output(self._buffer[0], self._k * self._dt)
        self._n_samples += 1
        return True

    def _output(self, sample: np.ndarray, t: float) -> np.ndarray:
        """The output of a sample taken at time ``t`` [s]: bias, noise, then the faults."""
        out = sample + self._bias
        if self._noisy:
            out += self._noise_std * self._rng.standard_normal(6)
        if self._faults is not None:
            out = self._apply_faults(out, t, self._faults)
        return out

    def _apply_faults(self, out: np.ndarray, t: float, faults: SensorFaultsSpec) -> np.ndarray:
        """Spikes, a stuck value and a dropout on the output sample taken at ``t`` [s]."""
        flags = 0
        t_eps = t + 0.5 * self._dt  # "at or after" a declared time, within half a plant step
        if faults.spikes is not None:
            u, axis, sign = self._spike_rng.random(3)  # three draws per sample, spike or not
            if u < self._spike_p and t_eps >= faults.spikes.start:
                size = faults.spikes.amplitude
                out[int(3 * axis)] += size if sign < 0.5 else -size
                flags |= FAULT_SPIKE
        stuck = faults.stuck
        if stuck is not None and _in_window(t_eps, stuck.start, stuck.duration):
            if self._frozen is None:
                self._frozen = out.copy()
            out = self._frozen.copy()
            flags = FAULT_STUCK
        drop = faults.dropout
        if drop is not None and _in_window(t_eps, drop.start, drop.duration):
            if drop.reading == "nan":
                out = np.full(6, np.nan)
            elif drop.reading == "zero":
                out = np.zeros(6)
            else:
                out = self._last_good.copy()
            flags = FAULT_DROPOUT
        else:
            self._last_good[:] = out
        self._flags = flags
        return out

    # -- the column it writes (with faults declared only) ------------------------------------
    def columns(self) -> list[Column]:
        """``sensor_fault`` when faults are declared; none otherwise (the same time series)."""
        return [] if self._faults is None else [SENSOR_FAULT_COLUMN]

    def write_columns(self, row: np.ndarray) -> None:
        """The fault flags of the current output, in the order of :meth:`columns`."""
        if self._faults is not None:
            row[0] = self._flags

    @staticmethod
    def _check_wrench(wrench: np.ndarray) -> np.ndarray:
        arr = np.asarray(wrench, dtype=float)
        if arr.shape != (6,):
            raise ValueError(
                f"a wrench must have shape (6,) [Fx, Fy, Fz, Tx, Ty, Tz], got {arr.shape}"
            )
        return arr


def _in_window(t: float, start: float, duration: float | None) -> bool:
    """Whether ``start <= t < start + duration`` [s] (no end without a duration)."""
    return t >= start and (duration is None or t < start + duration)


def wrench_transform(
    R_a_to_b: np.ndarray, p_a_in_b: np.ndarray, wrench_a: np.ndarray
) -> np.ndarray:
    r"""Express a wrench given in frame ``a`` (about a's origin) in frame ``b`` (about b's origin).

    Conventions: ``wrench = [f; tau]`` (force first); ``R_a_to_b`` maps a-coordinates to
    b-coordinates (its columns are a's axes in b); ``p_a_in_b`` is the origin of ``a`` in ``b``
    [m]. The same physical wrench is then

    .. math::  f_b = R f_a, \qquad \tau_b = R \tau_a + p_{a \in b} \times f_b,

    i.e. the torque about b's origin picks up the moment of the force applied at a's origin. The
    inverse transform is ``wrench_transform(R.T, -R.T @ p, wrench_b)``.

    Example: the contact wrench about the tool origin in tool axes, expressed in the sensor frame,
    is ``wrench_transform(R_tool_to_sensor, p_tool_in_sensor, wrench_tool)``.

    Args:
        R_a_to_b: Rotation (3, 3) from frame a to frame b.
        p_a_in_b: Origin of frame a in frame b (3,) [m].
        wrench_a: Wrench (6,) or a batch (..., 6) in frame a, about a's origin [N, N m].

    Returns:
        The wrench in frame b about b's origin, same shape [N, N m].
    """
    R = np.asarray(R_a_to_b, dtype=float)
    p = np.asarray(p_a_in_b, dtype=float)
    w = np.asarray(wrench_a, dtype=float)
    if w.shape[-1] != 6 or R.shape != (3, 3) or p.shape != (3,):
        raise ValueError(
            f"expected R (3, 3), p (3,), wrench (..., 6); got {R.shape}, {p.shape}, {w.shape}"
        )
    out = np.empty_like(w)
    f_b = w[..., :3] @ R.T
    out[..., :3] = f_b
    out[..., 3:] = w[..., 3:] @ R.T + np.cross(p, f_b)
    return out


def wrench_transform_matrix(R_a_to_b: np.ndarray, p_a_in_b: np.ndarray) -> np.ndarray:
    r"""The (6, 6) matrix of :func:`wrench_transform` for a fixed pair of frames.

    .. math::  \begin{bmatrix} f_b \\ \tau_b \end{bmatrix} =
               \begin{bmatrix} R & 0 \\ [p]_\times R & R \end{bmatrix}
               \begin{bmatrix} f_a \\ \tau_a \end{bmatrix},

    computed once for a transform that never changes (the tool on the sensor), so that each
    plant step carries the wrench with one product.

    Args:
        R_a_to_b: Rotation (3, 3) from frame a to frame b.
        p_a_in_b: Origin of frame a in frame b (3,) [m].

    Returns:
        The matrix (6, 6) [-, m].
    """
    R = np.asarray(R_a_to_b, dtype=float)
    px, py, pz = np.asarray(p_a_in_b, dtype=float)
    skew = np.array([[0.0, -pz, py], [pz, 0.0, -px], [-py, px, 0.0]])
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    out[3:, :3] = skew @ R
    return out
