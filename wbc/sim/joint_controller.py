r"""The arm's own joint controller for the acceleration formulation (Solanes eq. 5).

Like a real arm's velocity/position interface, it integrates the commanded acceleration into a
reference velocity and position and tracks them at the plant rate with computed torque on the
plant's own model:

.. math::
    \tau = \mathrm{RNEA}\big(q, \dot q,\;
        \ddot q_c + K_d(\dot q_r - \dot q) + K_p (q_r \ominus q)\big),
    \qquad \dot q_r \mathrel{+}= \ddot q_c \Delta t,\; q_r \leftarrow q_r \oplus \dot q_r \Delta t,

so that :math:`\ddot q \approx \ddot q_c + d_c`, with :math:`d_c` due to friction, contact and
torque saturation.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


class JointController:
    """Computed-torque tracking of the integrated acceleration command.

    Args:
        model: the plant's Pinocchio model.
        kp: position gain [1/s^2].
        kd: velocity gain [1/s].
        dt: plant step [s].
    """

    def __init__(self, model: pin.Model, kp: float, kd: float, dt: float):
        self.model = model
        self.data = model.createData()
        self.kp, self.kd, self.dt = kp, kd, dt
        self.q_ref = pin.neutral(model)
        self.v_ref = np.zeros(model.nv)

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Start the references at the measured state."""
        self.q_ref = np.array(q, float)
        self.v_ref = np.array(v, float)

    def torque(self, q: np.ndarray, v: np.ndarray, qdd_command: np.ndarray) -> np.ndarray:
        """Joint torques [N m] for this plant step; advances the references by one step."""
        e_q = pin.difference(self.model, q, self.q_ref)
        a = qdd_command + self.kd * (self.v_ref - v) + self.kp * e_q
        tau = pin.rnea(self.model, self.data, q, v, a)
        self.v_ref = self.v_ref + qdd_command * self.dt
        self.q_ref = pin.integrate(self.model, self.q_ref, self.v_ref * self.dt)
        return tau
