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

import numpy as np
from pydantic import Field

from wbc._core import AdmittanceCore
from wbc.control.references import PoseReference
from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable
from wbc.model.state import Snapshot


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
    """Eq. (44): one 6-row equality in the tool frame.

    The rows are compiled (``src/admittance_task.cpp``, ``wbc._core.AdmittanceCore``), with the
    gains ``M_d``, ``C_d``, ``K_d`` given once; ``force_z`` and ``use_lateral_forces`` are read
    every tick.
    """

    Params = AdmittanceParams
    params: AdmittanceParams
    error_unit = "m | rad"
    tracked_position_axes = ("x", "y")  # K_d > 0: position control (40)

    def __init__(self, params: AdmittanceParams, ctx: TaskContext):
        super().__init__(params, ctx)
        ref = ctx.references.get(params.reference)
        if not isinstance(ref, PoseReference):
            from wbc.core.errors import UnknownName

            raise UnknownName("pose reference", params.reference, ctx.references)
        if any(v < 0 for v in (*params.mass, *params.damping, *params.stiffness)):
            raise ValueError("mass, damping and stiffness must be >= 0")
        self.reference = ref
        self.row_names = ["x", "y", "z", "alpha", "beta", "gamma"]
        self.error = np.zeros(6)
        self._core = AdmittanceCore(  # M_d, C_d, K_d: fixed for the run
            np.array(params.mass, float),
            np.array(params.damping, float),
            np.array(params.stiffness, float),
        )
        self._A_qdd = None

    def bind(self, A, b, lower=None, upper=None) -> None:
        """Keep the view of the joint-acceleration columns the compiled rows write into."""
        super().bind(A, b, lower, upper)
        self._A_qdd = A[:, self.ctx.formulation.qdd]

    def compute(self, snap: Snapshot) -> None:
        """Eq. (39)-(44), with the reference acceleration of the text under eq. (43).

        The reference is evaluated here, the rows in the compiled core.
        """
        p = self.params
        ref, ref_d, ref_dd = self.reference.evaluate(snap.t)
        self._core.rows(
            ref,
            ref_d,
            ref_dd,
            snap.transform_tool_to_world,
            snap.pose_tool,
            snap.pose_rate_tool,
            snap.wrench_in_tool,
            snap.drift_tool_local,
            snap.jacobian_tool_local,
            snap.v,
            p.force_z,
            p.use_lateral_forces,
            self._A_qdd,
            self.b,
            self.error,
        )

    @property
    def desired_normal_force(self) -> float | None:
        """``-F_z,ref`` [N]."""
        return float(-self.params.force_z)
