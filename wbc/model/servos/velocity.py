r"""``velocity``: a joint velocity interface with a declared bandwidth (Solanes 6.1 ii).

Solanes' robot receives the commanded joint velocities, the integral of the commanded
accelerations. This servo integrates the command at the plant step,
:math:`\dot q_c \mathrel{+}= \ddot q_c\,\Delta t` (a robot that interpolates its velocity
set-points), and its velocity loop follows it as a first-order system of bandwidth
:math:`f_b` [Hz], :math:`\omega_b = 2\pi f_b`:

.. math::  \ddot q = \omega_b (\dot q_c - \dot q).

It is realised by computed torque on the plant's own model with the measured external torque
fed forward (a stiff velocity loop whose integral action rejects the load; here exactly),

.. math::  \tau = \mathrm{RNEA}\big(q, \dot q,\; g\,(\dot q_c - \dot q)\big) - J^T F,
           \qquad g = \frac{1 - e^{-\omega_b \Delta t}}{\Delta t},

the gain :math:`g` making the plant's semi-implicit step the exact zero-order-hold
discretisation of the first-order loop: the velocity error decays by :math:`e^{-\omega_b
\Delta t}` per step (the spectral radius, below 1 for any bandwidth). A step of size
:math:`a_0` in the commanded acceleration thus gives :math:`\ddot q(t_k) = a_0 (1 - e^{-\omega_b
t_k})` at the plant steps :math:`t_k = k\,\Delta t`: the acceleration reaches 63 % of the step
after :math:`1/\omega_b`. There is no position loop: a velocity lag integrates into a position
lag :math:`\ddot q_c/\omega_b^2`, as on a velocity-controlled arm.
"""

from __future__ import annotations

import math

import pinocchio as pin

from wbc._core import Servo as CompiledServo
from wbc.model.servos.servo import SERVOS, Servo, ServoSpec

__all__ = ["VelocityServo"]


@SERVOS.register("velocity")
class VelocityServo(Servo):
    """First-order velocity loop on the integrated command."""

    type = "velocity"
    uses_external_torque = True

    def __init__(self, model: pin.Model, spec: ServoSpec, dt: float):
        super().__init__(model, spec, dt)
        self.bandwidth_hz = float(spec.bandwidth_hz)  # type: ignore[arg-type]
        self.omega = 2.0 * math.pi * self.bandwidth_hz
        self.decay = math.exp(-self.omega * dt)
        self.gain = (1.0 - self.decay) / dt

    @staticmethod
    def check(spec: ServoSpec) -> None:
        """``bandwidth_hz`` only."""
        if spec.bandwidth_hz is None:
            raise ValueError(
                "servo velocity needs bandwidth_hz, the bandwidth of its velocity loop [Hz]"
            )
        if spec.given("kp") or spec.given("kd"):
            raise ValueError(
                "servo velocity has no position loop: it takes bandwidth_hz [Hz], not kp / kd"
            )

    def spectral_radius(self) -> float:
        """``exp(-omega_b dt)``: the velocity error's decay per plant step."""
        return self.decay

    def compiled_gains(self) -> tuple[CompiledServo, float, float, float]:
        """The first-order velocity loop's gain ``g`` [1/s], the load fed forward."""
        return CompiledServo.VELOCITY, 0.0, 0.0, float(self.gain)
