r"""``pd``: computed torque on the integrated reference, no load feed-forward (the default).

Like a real arm's position interface, it integrates the commanded acceleration into a reference
velocity and position and tracks them at the plant rate with computed torque on the plant's own
model:

.. math::
    \tau = \mathrm{RNEA}\big(q, \dot q,\;
        \ddot q_c + K_d(\dot q_r - \dot q) + K_p (q_r \ominus q)\big),
    \qquad \dot q_r \mathrel{+}= \ddot q_c \Delta t,\; q_r \leftarrow q_r \oplus \dot q_r \Delta t,

so that :math:`\ddot q \approx \ddot q_c + d_c` (Solanes eq. 5), with :math:`d_c` due to
friction, contact and torque saturation. A contact wrench :math:`F` is resisted by the PD alone:
at rest the joints deflect by :math:`e = -K_p^{-1} M^{-1} J^T F`, so the tool behaves as a spring
of stiffness :math:`K_p (J M^{-1} J^T)^{-1}` in series with the contact.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc._core import Servo as CompiledServo
from wbc.model.servos.servo import SERVOS, Servo, ServoSpec

__all__ = ["PdServo", "servo_spectral_radius"]


def servo_spectral_radius(kp: float, kd: float, dt: float) -> float:
    r"""Spectral radius of the PD error loop discretised as the plant integrates it.

    Computed torque on the plant's own model makes the error obey :math:`\ddot e = -K_p e - K_d
    \dot e` whatever the link inertias (they cancel), and the plant's semi-implicit Euler gives

    .. math::  \begin{bmatrix} e \\ \dot e\end{bmatrix}_{k+1} =
       \begin{bmatrix} 1 - dt^2 K_p & dt (1 - dt K_d) \\ -dt K_p & 1 - dt K_d \end{bmatrix}
       \begin{bmatrix} e \\ \dot e\end{bmatrix}_k ,

    stable when the spectral radius is below 1.

    Args:
        kp: position gain [1/s^2].
        kd: velocity gain [1/s].
        dt: plant step [s].

    Returns:
        The largest eigenvalue modulus [-].
    """
    A = np.array([[1.0 - dt * dt * kp, dt * (1.0 - dt * kd)], [-dt * kp, 1.0 - dt * kd]])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@SERVOS.register("pd")
class PdServo(Servo):
    """Computed-torque PD tracking of the integrated acceleration command."""

    type = "pd"

    def __init__(self, model: pin.Model, spec: ServoSpec, dt: float):
        super().__init__(model, spec, dt)
        self.kp, self.kd = self.gains(spec)

    @staticmethod
    def gains(spec: ServoSpec) -> tuple[float, float]:
        """``(kp [1/s^2], kd [1/s])`` of the position loop."""
        return spec.kp, spec.kd

    @staticmethod
    def check(spec: ServoSpec) -> None:
        """``kp`` and ``kd`` only."""
        if spec.bandwidth_hz is not None:
            raise ValueError(
                f"servo {spec.type} takes kp [1/s^2] and kd [1/s], not bandwidth_hz "
                "(computed_torque and velocity take a bandwidth)"
            )

    def spectral_radius(self) -> float:
        """Of the PD error loop (:func:`servo_spectral_radius`)."""
        return servo_spectral_radius(self.kp, self.kd, self.dt)

    def unstable_message(self, rho: float) -> str:
        """The gains, the step, and the two products that must stay small."""
        return (
            f"joint_controller kp = {self.kp:g} 1/s^2, kd = {self.kd:g} 1/s are unstable at the "
            f"plant step dt = {self.dt:g} s (spectral radius {rho:.3f} >= 1): lower the gains "
            "(kd dt well below 2, kp dt^2 well below 1) or the step"
        )

    def compiled_gains(self) -> tuple[CompiledServo, float, float, float]:
        """The PD on the integrated reference, no load feed-forward."""
        return CompiledServo.PD, float(self.kp), float(self.kd), 0.0
