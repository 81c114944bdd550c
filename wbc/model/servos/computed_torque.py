r"""``computed_torque``: the PD servo plus the feed-forward of the measured external torque.

A torque-controlled arm (joint torque sensing) cancels the load it measures: with the contact's
joint torque :math:`\tau_{ext} = J^T F` (the wrench the environment exerts on the tool, mapped
through the tool's Jacobian)

.. math::
    \tau = \mathrm{RNEA}\big(q, \dot q,\;
        \ddot q_c + K_d(\dot q_r - \dot q) + K_p (q_r \ominus q)\big) - \tau_{ext},

so the arm's dynamics :math:`M \ddot q + h = \tau + \tau_{ext}` become the error loop
:math:`\ddot e = -K_p e - K_d \dot e` whatever the load: Solanes' eq. (5) holds in contact, with
:math:`d_c` due to friction and torque saturation only. The reference is integrated as in
:mod:`wbc.model.servos.pd`. The gains are ``kp``, ``kd``, or a ``bandwidth_hz`` :math:`f` giving a
critically damped loop :math:`K_p = (2\pi f)^2`, :math:`K_d = 2 (2\pi f)`.
"""

from __future__ import annotations

import math

from wbc._core import Servo as CompiledServo
from wbc.model.servos.pd import PdServo
from wbc.model.servos.servo import SERVOS, ServoSpec

__all__ = ["ComputedTorqueServo"]


@SERVOS.register("computed_torque")
class ComputedTorqueServo(PdServo):
    """PD on the integrated reference, the measured external torque fed forward."""

    type = "computed_torque"
    uses_external_torque = True

    @staticmethod
    def gains(spec: ServoSpec) -> tuple[float, float]:
        """``kp``, ``kd`` [1/s^2, 1/s], or those of a critically damped ``bandwidth_hz``."""
        if spec.bandwidth_hz is None:
            return spec.kp, spec.kd
        omega = 2.0 * math.pi * spec.bandwidth_hz
        return omega * omega, 2.0 * omega

    @staticmethod
    def check(spec: ServoSpec) -> None:
        """``kp``/``kd`` or ``bandwidth_hz``, not both."""
        if spec.bandwidth_hz is not None and (spec.given("kp") or spec.given("kd")):
            raise ValueError(
                "servo computed_torque takes either kp [1/s^2] and kd [1/s] or bandwidth_hz "
                "[Hz] (a critically damped loop), not both"
            )

    def compiled_gains(self) -> tuple[CompiledServo, float, float, float]:
        """The PD on the integrated reference with the measured ``J^T F`` fed forward."""
        return CompiledServo.COMPUTED_TORQUE, float(self.kp), float(self.kd), 0.0
