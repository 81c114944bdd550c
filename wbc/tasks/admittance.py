r"""Classical admittance control adapted to surface conditioning (Solanes et al. 2018, Section 5).

The admittance :math:`M_d \ddot e_n + C_d \dot e_n + K_d e_n = -\Delta F` (eq. 39) in the tool
frame, with :math:`K_d = \mathrm{diag}(K_{d,x}, K_{d,y}, 0, 0, 0, K_{d,\gamma})` (eq. 40), the
reference rates kept only on x, y, gamma (eq. 41-42) and
:math:`\Delta F = F - [0, 0, F_{z,ref}, 0, 0, 0]^T` (eq. 43), gives the acceleration equality

.. math::
    M_d J_n \ddot q = \Delta F + K_d e_n - C_d J_n \dot q - M_d \dot J_n \dot q
                      + C_d \dot p_{n,ref} + M_d \ddot p_{n,ref}  \qquad \text{(eq. 44)},

which replaces levels 1 and 2 of the sliding-mode stack. Here
:math:`e_n = (LR)^{-1}(p_{ref} - p)`, :math:`\dot p_{n,ref} = (LR)^{-1}\dot p_{ref}` and
:math:`\ddot p_{n,ref} = (LR)^{-1}(\ddot p_{ref} - \dot L R J_n \dot q)` (the text under
eq. 43, used in eq. 44), and :math:`\dot J_n \dot q` is the spatial acceleration drift of the tool
frame. :math:`\dot L` is the rate of :math:`L = \mathrm{diag}(I_3, E^{-1})` (eq. 4) along the
*tool's* motion: it depends on the tool's actual roll and pitch and their actual rates
:math:`\dot\rho = E^{-1}\omega` (from the measured :math:`\dot q`), not on the reference's.
With :math:`\tfrac{d}{dt}E^{-1} = -E^{-1}\dot E E^{-1}` and :math:`R J_n \dot q = [v;
\omega]`,

.. math::
    \dot L R J_n \dot q = \begin{bmatrix} 0 \\ -E^{-1}\dot E\,\dot\rho \end{bmatrix},
    \qquad
    \ddot p_{n,ref} = \begin{bmatrix} R^T \ddot p_{ref,lin} \\
        R^T (E\,\ddot\rho_{ref} + \dot E\,\dot\rho) \end{bmatrix},

of which eq. (42) keeps the x, y and gamma rows. The wrench is the
one the environment exerts on the tool, as in the paper (pressing gives :math:`F_z < 0`).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from wbc import rpy
from wbc.references import PoseReference
from wbc.state import Snapshot
from wbc.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable


class AdmittanceParams(TaskParams):
    """Gains of Solanes section 7.1 by default (the 6th damping entry is missing in the text)."""

    reference: str = Field("path", description="name of a pose reference of the scenario")
    mass: list[float] = Field([37, 37, 48, 1, 1, 1], min_length=6, max_length=6,
                              description="M_d [kg, kg m^2]")  # fmt: skip
    damping: list[float] = Field([187, 187, 240, 5, 5, 5], min_length=6, max_length=6,
                                 description="C_d [N s/m, N m s/rad]; 6th chosen = 5")  # fmt: skip
    stiffness: list[float] = Field([250, 250, 0, 0, 0, 0.5], min_length=6, max_length=6,
                                   description="K_d [N/m, N m/rad] (eq. 40)")  # fmt: skip
    force_z: float = Field(
        -15.0, description="F_z,ref [N]", json_schema_extra=tunable("N", -40.0, 40.0)
    )
    use_lateral_forces: bool = Field(
        True, description="feed F_x, F_y back (7.3 leaves them out to keep the tracking)"
    )


@TASKS.register("admittance")
class Admittance(Task):
    """Eq. (44): one 6-row equality in the tool frame."""

    Params = AdmittanceParams
    error_unit = "m | rad"
    tracked_position_axes: ClassVar[list[str]] = ["x", "y"]  # K_d > 0: position control (40)

    def __init__(self, params: AdmittanceParams, ctx: TaskContext):
        super().__init__(params, ctx)
        ref = ctx.references.get(params.reference)
        if not isinstance(ref, PoseReference):
            from wbc.errors import UnknownName

            raise UnknownName("pose reference", params.reference, ctx.references)
        if any(v < 0 for v in (*params.mass, *params.damping, *params.stiffness)):
            raise ValueError("mass, damping and stiffness must be >= 0")
        self.reference = ref
        self.row_names = ["x", "y", "z", "alpha", "beta", "gamma"]
        self.Md = np.array(params.mass, float)
        self.Cd = np.array(params.damping, float)
        self.Kd = np.array(params.stiffness, float)
        self.keep = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 1.0])  # eq. 41-42
        self.error = np.zeros(6)

    def compute(self, snap: Snapshot) -> None:
        """Eq. (39)-(44), with the reference acceleration of the text under eq. (43)."""
        p = self.params
        ref, ref_d, ref_dd = self.reference.evaluate(snap.t)
        R = snap.rotation_tool_to_world
        E = rpy.rates_matrix(snap.pose_tool[3:])
        e = ref - snap.pose_tool
        e[3:] = rpy.wrap_angle(e[3:])

        def to_tool(vec: np.ndarray) -> np.ndarray:  # (LR)^-1 = diag(R^T, R^T E)
            return np.concatenate([R.T @ vec[:3], R.T @ (E @ vec[3:])])

        e_n = to_tool(e)
        pd_n = to_tool(ref_d) * self.keep
        # (LR)^-1 (p''_ref - L' R J_n q'): the L' term at the tool's actual angles and rates
        E_dot = rpy.rates_matrix_dot(snap.pose_tool[3:], snap.pose_rate_tool[3:])
        pdd_n = to_tool(ref_dd)
        pdd_n[3:] += R.T @ (E_dot @ snap.pose_rate_tool[3:])
        pdd_n *= self.keep
        J = snap.jacobian_tool_local
        twist = J @ snap.v
        drift = snap.drift_tool_local.copy()
        drift[:3] -= np.cross(twist[3:], twist[:3])  # classical -> spatial acceleration
        dF = snap.wrench_in_tool.copy()
        dF[2] -= p.force_z
        if not p.use_lateral_forces:
            dF[:2] = 0.0
        self.A[:, self.ctx.formulation.qdd] = self.Md[:, None] * J
        self.b[:] = dF + self.Kd * e_n - self.Cd * (twist - pd_n) - self.Md * (drift - pdd_n)
        self.error[:] = e_n

    @property
    def desired_normal_force(self) -> float | None:
        """``-F_z,ref`` [N]."""
        return float(-self.params.force_z)
