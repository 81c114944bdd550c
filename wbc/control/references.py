r"""Reference trajectories: position, velocity and acceleration consistent with each other.

A pose reference returns ``(p, p', p'')`` with ``p = [x, y, z, roll, pitch, yaw]`` [m, rad]
(angles of :mod:`wbc.model.rpy`). A scalar reference (a force profile) returns ``(f, f', f'')``.
References are declared in the scenario under ``references:`` and looked up by name by tasks.

Types (the ``type:`` key): ``fixed`` and ``circle`` (poses, Solanes 6.1), ``sigmoid_circle``
(Gierlak (A20)-(A27): a circle travelled with a sigmoid speed profile) and ``sigmoid_force``
(Gierlak (A18): a force that rises and falls along two logistic sigmoids).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, TypeAlias, Union

import numpy as np
from pydantic import Field, model_validator

import wbc._core as _core
from wbc.core.registry import Registry
from wbc.core.spec import Spec


def smoothstep_integral(t: float, duration: float) -> tuple[float, float, float]:
    r"""A 0 -> 1 speed ramp :math:`\sigma(x) = 3x^2 - 2x^3`, :math:`x = t/T`, and its integral.

    Compiled (``src/references.cpp``).

    Returns:
        ``(integral of sigma [s], sigma [-], d sigma / dt [1/s])`` at time ``t`` [s].
    """
    return _core.smoothstep_integral(float(t), float(duration))


class FixedPoseSpec(Spec):
    """A constant pose; defaults to the robot's home tool pose."""

    type: Literal["fixed"] = "fixed"
    position: list[float] | None = Field(None, min_length=3, max_length=3, description="[m]")
    rpy: list[float] | None = Field(None, min_length=3, max_length=3, description="[rad]")


class CircleSpec(Spec):
    """A circle in a horizontal plane at constant orientation (Solanes 6.1 vi).

    Without ``center``, the circle is placed so that it starts at the home tool position.
    """

    type: Literal["circle"] = "circle"
    radius: float = Field(0.08, gt=0, description="[m]")
    period: float = Field(10.0, gt=0, description="[s] one revolution")
    center: list[float] | None = Field(None, min_length=3, max_length=3, description="[m]")
    rpy: list[float] | None = Field(None, min_length=3, max_length=3, description="[rad]")
    start_time: float = Field(0.0, ge=0, description="[s] the circle starts moving then")
    ramp_time: float = Field(1.0, ge=0, description="[s] smooth speed ramp at the start")
    clockwise: bool = False


class SigmoidCircleSpec(Spec):
    """Gierlak (A20)-(A27): a circle in the plane ``z = w`` with the sigmoid speed (A27).

    Table A2's values are the defaults: ``x_O = 0.3371 m``, ``R = 0.1 m``, ``w = 0.19 m``,
    ``c(0) = (0.3371, -0.1) m``, ``c'_dmax = 0.01 m/s``, ``w_tau = 5 1/s``, ``t_tau_s = 5 s``,
    ``t_tau_k = 67 s``.
    """

    type: Literal["sigmoid_circle"] = "sigmoid_circle"
    center: list[float] = Field(
        [0.3371, 0.0], min_length=2, max_length=2, description="(x_O, y) of the centre [m]"
    )
    radius: float = Field(0.1, gt=0, description="R [m]")
    height: float = Field(0.19, description="w: height of the plane of the circle [m]")
    start: list[float] = Field(
        [0.3371, -0.1], min_length=2, max_length=2, description="c_tau(0) on the circle [m]"
    )
    max_speed: float = Field(0.01, gt=0, description="c'_dmax [m/s]")
    rate: float = Field(5.0, gt=0, description="w_tau [1/s]")
    start_time: float = Field(5.0, description="t_tau_s: centre of the acceleration [s]")
    stop_time: float = Field(67.0, description="t_tau_k: centre of the deceleration [s]")
    clockwise: bool = Field(False, description="direction seen from above (+z)")
    rpy: list[float] | None = Field(None, min_length=3, max_length=3, description="[rad]")

    @model_validator(mode="after")
    def _check(self) -> SigmoidCircleSpec:
        if not self.stop_time > self.start_time:
            raise ValueError(
                f"stop_time ({self.stop_time} s) must be after start_time ({self.start_time} s)"
            )
        off = np.hypot(self.start[0] - self.center[0], self.start[1] - self.center[1])
        if abs(off - self.radius) > 1e-6 * max(1.0, self.radius):
            raise ValueError(
                f"start {self.start} is {off:.6g} m from the centre {self.center}, not on the "
                f"circle of radius {self.radius} m"
            )
        return self


class SigmoidForceSpec(Spec):
    """Gierlak (A18): ``F = F_max (sigma(w_n (t - t_ns)) - sigma(w_n (t - t_nk)))``.

    Table A2's values are the defaults: ``F_end max = 10 N``, ``w_n = 5 1/s``, ``t_ns = 5 s``,
    ``t_nk = 67 s``.
    """

    type: Literal["sigmoid_force"] = "sigmoid_force"
    peak: float = Field(10.0, description="F_end max [N]")
    rate: float = Field(5.0, gt=0, description="w_n [1/s]")
    rise_time: float = Field(5.0, description="t_ns: centre of the rise [s]")
    fall_time: float = Field(67.0, description="t_nk: centre of the fall [s]")

    @model_validator(mode="after")
    def _check(self) -> SigmoidForceSpec:
        if not self.fall_time > self.rise_time:
            raise ValueError(
                f"fall_time ({self.fall_time} s) must be after rise_time ({self.rise_time} s)"
            )
        return self


REFERENCES: Registry[type[Reference]] = Registry("reference")
"""YAML ``type`` of a reference -> reference class (each with its ``Spec``)."""


class Reference:
    """Base of every reference: built from its validated ``Spec`` and the robot's home pose.

    Attributes:
        Spec: the pydantic model of its declaration (its ``type`` is the registered name).
    """

    Spec: ClassVar[type[Spec]]

    @classmethod
    def from_spec(cls, spec: Any, home_pose: np.ndarray) -> Reference:
        """Build from the validated ``spec``; ``home_pose`` [m, rad] fills what it leaves out."""
        raise NotImplementedError


class PoseReference(Reference):
    """Base of pose references."""

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, p', p'')`` at time ``t`` [s]."""
        raise NotImplementedError


class ScalarReference(Reference):
    """Base of scalar references (force profiles)."""

    unit: str = ""

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """``(f, f', f'')`` at time ``t`` [s], in ``unit``, ``unit/s``, ``unit/s^2``."""
        raise NotImplementedError


def sigmoid_pulse(
    t: float, peak: float, rate: float, t_on: float, t_off: float
) -> tuple[float, float, float, float]:
    r"""The two-sigmoid pulse of Gierlak (A18) and (A27), its two derivatives and its integral.

    .. math::
        y(t) = y_{max}\,[\sigma(w (t - t_s)) - \sigma(w (t - t_k))], \qquad
        \sigma(x) = \frac{1}{1 + e^{-x}},

    with :math:`\sigma' = \sigma (1 - \sigma)`, :math:`\sigma'' = \sigma' (1 - 2\sigma)` and
    :math:`\int \sigma = \ln(1 + e^x)` (the logistic and its integral without overflow).
    Compiled (``src/references.cpp``).

    Args:
        t: time [s].
        peak: y_max, in the unit u of the pulse.
        rate: w [1/s].
        t_on: t_s [s].
        t_off: t_k [s].

    Returns:
        ``(y [u], y' [u/s], y'' [u/s^2], integral of y from 0 to t [u s])``.
    """
    return _core.sigmoid_pulse(float(t), float(peak), float(rate), float(t_on), float(t_off))


@REFERENCES.register("sigmoid_force")
class SigmoidForce(ScalarReference):
    """The desired normal force of Gierlak (A18) [N].

    Args:
        peak: F_end max [N]; rate: w_n [1/s]; rise_time: t_ns [s]; fall_time: t_nk [s].
    """

    unit = "N"
    Spec = SigmoidForceSpec

    @classmethod
    def from_spec(cls, spec: SigmoidForceSpec, home_pose: np.ndarray) -> SigmoidForce:
        """From (A18)'s parameters."""
        return cls(spec.peak, spec.rate, spec.rise_time, spec.fall_time)

    def __init__(self, peak: float, rate: float, rise_time: float, fall_time: float):
        self.peak, self.rate = float(peak), float(rate)
        self.rise_time, self.fall_time = float(rise_time), float(fall_time)

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """``(F_end [N], F_end' [N/s], F_end'' [N/s^2])`` at ``t`` [s], (A18)."""
        f, fd, fdd, _ = sigmoid_pulse(t, self.peak, self.rate, self.rise_time, self.fall_time)
        return f, fd, fdd


@REFERENCES.register("fixed")
class FixedPose(PoseReference):
    """A constant pose."""

    Spec = FixedPoseSpec

    @classmethod
    def from_spec(cls, spec: FixedPoseSpec, home_pose: np.ndarray) -> FixedPose:
        """The declared pose; missing position or angles are the home pose's."""
        rpy = home_pose[3:] if spec.rpy is None else np.array(spec.rpy, float)
        pos = home_pose[:3] if spec.position is None else np.array(spec.position, float)
        return cls(np.concatenate([pos, rpy]))

    def __init__(self, pose: np.ndarray):
        self.pose = np.array(pose, dtype=float)
        self._zero = np.zeros(6)

    def evaluate(self, t: float):
        """Constant pose, zero rates."""
        return self.pose, self._zero, self._zero


@REFERENCES.register("circle")
class Circle(PoseReference):
    r"""Circle :math:`c + r[\cos\theta, \sin\theta, 0]` with a smoothly ramped phase.

    Args:
        center: [m]; radius: [m]; period: [s]; rpy: constant orientation [rad];
        start_time: [s]; ramp_time: [s]; clockwise: direction seen from above.
        start_angle: phase at the start [rad].
    """

    Spec = CircleSpec

    @classmethod
    def from_spec(cls, spec: CircleSpec, home_pose: np.ndarray) -> Circle:
        """Without ``center``, the circle starts at the home tool position."""
        rpy = home_pose[3:] if spec.rpy is None else np.array(spec.rpy, float)
        center = (
            home_pose[:3] - np.array([spec.radius, 0.0, 0.0])
            if spec.center is None
            else np.array(spec.center, float)
        )
        return cls(center, spec.radius, spec.period, rpy, spec.start_time, spec.ramp_time,
                   spec.clockwise)  # fmt: skip

    def __init__(self, center, radius, period, rpy, start_time=0.0, ramp_time=1.0,
                 clockwise=False, start_angle=0.0):  # fmt: skip
        self.center = np.array(center, float)
        self.radius = float(radius)
        self.omega = (-1.0 if clockwise else 1.0) * 2.0 * np.pi / period
        self.rpy = np.array(rpy, float)
        self.start_time = start_time
        self.ramp_time = ramp_time
        self.start_angle = start_angle
        self._core = None  # the compiled time law, at the first evaluate

    def __getstate__(self) -> dict:
        """For pickling, without the compiled time law (rebuilt at the next evaluate)."""
        return {**self.__dict__, "_core": None}

    def evaluate(self, t: float):
        """Position on the circle and its first two derivatives (compiled)."""
        if self._core is None:
            self._core = _core.CircleCore(
                self.center, self.radius, self.omega, self.rpy, float(self.start_time),
                float(self.ramp_time), float(self.start_angle),
            )  # fmt: skip
        block = self._core.evaluate(float(t))
        return block[:6], block[6:12], block[12:]


@REFERENCES.register("sigmoid_circle")
class SigmoidCircle(PoseReference):
    r"""Gierlak (A20)-(A27): point D on a circle of the plane ``z = w`` at the speed (A27).

    The velocity (A26) is tangent to the circle (A24) with magnitude :math:`\dot c_d` of (A27);
    its exact solution is the arc length :math:`s(t) = \int_0^t \dot c_d`, in closed form
    (:func:`sigmoid_pulse`), so that with the phase :math:`\phi = \phi_0 \pm s / R`

    .. math::
        c_\tau = c_O + R\,[\cos\phi, \sin\phi], \quad
        \dot c_\tau = \pm\dot s\,[-\sin\phi, \cos\phi], \quad
        \ddot c_\tau = \pm\ddot s\,[-\sin\phi, \cos\phi]
                       - \frac{\dot s^2}{R}\,[\cos\phi, \sin\phi],

    and :math:`c_n = w` with zero rates (A21), (A24). The orientation is constant.

    Args:
        center: (x_O, y_O) [m]; radius: R [m]; height: w [m]; start_angle: phi_0 [rad];
        max_speed: c'_dmax [m/s]; rate: w_tau [1/s]; start_time, stop_time: t_tau_s, t_tau_k
        [s]; clockwise: direction seen from above; rpy: orientation [rad].
    """

    def __init__(self, center, radius, height, start_angle, max_speed, rate, start_time,
                 stop_time, clockwise=False, rpy=(0.0, 0.0, 0.0)):  # fmt: skip
        self.center = np.array(center, float)
        self.radius = float(radius)
        self.height = float(height)
        self.start_angle = float(start_angle)
        self.max_speed, self.rate = float(max_speed), float(rate)
        self.start_time, self.stop_time = float(start_time), float(stop_time)
        self.direction = -1.0 if clockwise else 1.0
        self.rpy = np.array(rpy, float)
        self._core = None  # the compiled time law, at the first evaluate

    def __getstate__(self) -> dict:
        """For pickling, without the compiled time law (rebuilt at the next evaluate)."""
        return {**self.__dict__, "_core": None}

    Spec = SigmoidCircleSpec

    @classmethod
    def from_spec(cls, spec: SigmoidCircleSpec, home_pose: np.ndarray) -> SigmoidCircle:
        """The start angle from ``start`` and ``center``; the orientation defaults to home's."""
        rpy = home_pose[3:] if spec.rpy is None else np.array(spec.rpy, float)
        angle = math.atan2(spec.start[1] - spec.center[1], spec.start[0] - spec.center[0])
        return cls(spec.center, spec.radius, spec.height, angle, spec.max_speed, spec.rate,
                   spec.start_time, spec.stop_time, spec.clockwise, rpy)  # fmt: skip

    def speed(self, t: float) -> tuple[float, float, float]:
        """``(s [m], s' [m/s], s'' [m/s^2])``: arc length from t = 0 and its rates, (A27)."""
        v, a, _, s = sigmoid_pulse(t, self.max_speed, self.rate, self.start_time, self.stop_time)
        return s, v, a

    def evaluate(self, t: float):
        """Pose of D on the circle and its first two derivatives at ``t`` [s] (compiled)."""
        if self._core is None:
            self._core = _core.SigmoidCircleCore(
                self.center, self.radius, self.height, self.start_angle, self.max_speed,
                self.rate, self.start_time, self.stop_time, self.direction, self.rpy,
            )  # fmt: skip
        block = self._core.evaluate(float(t))
        return block[:6], block[6:12], block[12:]


def build_reference(spec: Any, home_pose: np.ndarray) -> Reference:
    """Build any declared reference from its validated spec (see :data:`REFERENCES`)."""
    return REFERENCES.get(spec.type).from_spec(spec, home_pose)


def _spec_union() -> Any:
    specs = tuple(cls.Spec for _, cls in REFERENCES.items())
    return Annotated[Union[specs], Field(discriminator="type")]  # noqa: UP007


if TYPE_CHECKING:  # a type checker sees the members' base class, pydantic the union
    ReferenceSpec: TypeAlias = Spec
else:
    ReferenceSpec = _spec_union()
"""Every registered reference type a scenario may declare under ``references:`` (a tagged
union on ``type``)."""
