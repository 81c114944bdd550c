r"""Reference trajectories: position, velocity and acceleration consistent with each other.

A pose reference returns ``(p, p', p'')`` with ``p = [x, y, z, roll, pitch, yaw]`` [m, rad]
(angles of :mod:`wbc.rpy`). A scalar reference (a force profile) returns ``(f, f', f'')``.
References are declared in the scenario under ``references:`` and looked up by name by tasks.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from wbc.spec import Spec


def smoothstep_integral(t: float, duration: float) -> tuple[float, float, float]:
    r"""A 0 -> 1 speed ramp :math:`\sigma(x) = 3x^2 - 2x^3`, :math:`x = t/T`, and its integral.

    Returns:
        ``(integral of sigma [s], sigma [-], d sigma / dt [1/s])`` at time ``t`` [s].
    """
    if duration <= 0.0 or t >= duration:
        return max(t, 0.0) - (0.5 * duration if duration > 0 else 0.0), 1.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    x = t / duration
    return duration * (x**3 - 0.5 * x**4), 3 * x**2 - 2 * x**3, (6 * x - 6 * x**2) / duration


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


PoseReferenceSpec = Annotated[FixedPoseSpec | CircleSpec, Field(discriminator="type")]

ReferenceSpec = PoseReferenceSpec
"""Every reference type a scenario may declare under ``references:`` (a tagged union)."""


class PoseReference:
    """Base of pose references."""

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, p', p'')`` at time ``t`` [s]."""
        raise NotImplementedError


class FixedPose(PoseReference):
    """A constant pose."""

    def __init__(self, pose: np.ndarray):
        self.pose = np.array(pose, dtype=float)
        self._zero = np.zeros(6)

    def evaluate(self, t: float):
        """Constant pose, zero rates."""
        return self.pose, self._zero, self._zero


class Circle(PoseReference):
    r"""Circle :math:`c + r[\cos\theta, \sin\theta, 0]` with a smoothly ramped phase.

    Args:
        center: [m]; radius: [m]; period: [s]; rpy: constant orientation [rad];
        start_time: [s]; ramp_time: [s]; clockwise: direction seen from above.
        start_angle: phase at the start [rad].
    """

    def __init__(self, center, radius, period, rpy, start_time=0.0, ramp_time=1.0,
                 clockwise=False, start_angle=0.0):  # fmt: skip
        self.center = np.array(center, float)
        self.radius = float(radius)
        self.omega = (-1.0 if clockwise else 1.0) * 2.0 * np.pi / period
        self.rpy = np.array(rpy, float)
        self.start_time = start_time
        self.ramp_time = ramp_time
        self.start_angle = start_angle

    def evaluate(self, t: float):
        """Position on the circle and its first two derivatives."""
        s, ds, dds = smoothstep_integral(t - self.start_time, self.ramp_time)
        th = self.start_angle + self.omega * s
        w, dw = self.omega * ds, self.omega * dds
        c, si, r = np.cos(th), np.sin(th), self.radius
        p = np.concatenate([self.center + r * np.array([c, si, 0.0]), self.rpy])
        pd = np.zeros(6)
        pd[:2] = r * w * np.array([-si, c])
        pdd = np.zeros(6)
        pdd[:2] = r * dw * np.array([-si, c]) - r * w * w * np.array([c, si])
        return p, pd, pdd


def build_reference(spec, home_pose: np.ndarray):
    """Build any declared reference (see :data:`ReferenceSpec`)."""
    return build_pose_reference(spec, home_pose)


def build_pose_reference(spec, home_pose: np.ndarray) -> PoseReference:
    """Build a pose reference from its spec; missing positions/angles come from ``home_pose``."""
    rpy = home_pose[3:] if spec.rpy is None else np.array(spec.rpy, float)
    if isinstance(spec, FixedPoseSpec):
        pos = home_pose[:3] if spec.position is None else np.array(spec.position, float)
        return FixedPose(np.concatenate([pos, rpy]))
    if isinstance(spec, CircleSpec):
        center = (
            home_pose[:3] - np.array([spec.radius, 0.0, 0.0])
            if spec.center is None
            else np.array(spec.center, float)
        )
        return Circle(center, spec.radius, spec.period, rpy, spec.start_time, spec.ramp_time,
                      spec.clockwise)  # fmt: skip
    raise TypeError(f"no pose reference for {type(spec).__name__}")
