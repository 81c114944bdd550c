r"""Lateral force limits :math:`|F_{x,y}| \le F_{max}` (Solanes et al. 2018, eq. 31-33).

With :math:`\sigma_i = |F_i| - F_{i,max}` and :math:`\phi_i = \sigma_i + K_{in,i}\dot\sigma_i`
(eq. 19), two modes:

``smc`` (the paper, eq. 14, 33-34): an *equality* task whose row for axis :math:`i` exists only
while :math:`\phi_i > 0`,

.. math::
    K_{in,i}\,\mathrm{sign}(F_i)\,(J_n \ddot q)_i = -s\,\overline W_{in,i}\, u^+,

(:math:`s = -1` in wbc's restoring-force convention, see
:mod:`wbc.control.tasks.force_equality`); it works with every solver, the pseudoinverse included.

``qp``: a true *inequality* that keeps :math:`\phi_i \le 0` as a control barrier,
:math:`\dot\phi_i \le -\gamma\,\phi_i`. With the stiffness estimate :math:`\hat K_s` and
:math:`\dot F_i \approx -\hat K_s (J_n \dot q)_i`,
:math:`\ddot\sigma_i \approx -\hat K_s\,\mathrm{sign}(F_i)\,((J_n\ddot q)_i + (\dot J_n\dot q)_i)`,
so the row is

.. math::
    -K_{in}\hat K_s\,\mathrm{sign}(F_i)\,(J_n \ddot q)_i \;\le\;
    -\gamma\phi_i - \dot\sigma_i + K_{in}\hat K_s\,\mathrm{sign}(F_i)\,(\dot J_n \dot q)_i ,

written divided by :math:`K_{in}\hat K_s` so that it is in m/s^2 like the other rows.

Far from the limit (:math:`\phi_i \ll 0`) it only bounds how fast the boundary is approached
(:math:`\dot\phi \le \gamma|\phi|`); at the boundary it stops the approach. Beyond it
(:math:`\phi_i > 0`, after a lag of the arm or the sensor) a faster rate ``recovery_rate``
drives it back (:math:`\gamma T_s < 1` keeps the discrete loop stable, hence below 50 1/s at
50 Hz). Only the QP solvers (``hqp``, ``weighted``) can use it; ``nullspace`` ignores inequality
rows.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from wbc._core import ForceLimitCore
from wbc.control.tasks.force_equality import (
    SLIDING_GAINS,
    SLIDING_K,
    SlidingWrenchParams,
    SlidingWrenchTask,
)
from wbc.control.tasks.task import TASKS, TaskContext, tunable
from wbc.core.timeseries import Column
from wbc.model.state import Snapshot


class ForceLimitParams(SlidingWrenchParams):
    """Parameters of Solanes section 6.1 v) by default."""

    mode: Literal["smc", "qp"] = Field("smc", description="paper's sliding mode, or QP barrier")
    axes: list[str] = Field(["x", "y"], min_length=1, description="wrench axes")
    f_max: float = Field(
        20.0, gt=0, description="F_max [N]", json_schema_extra=tunable("N", 1.0, 60.0)
    )
    k: float = Field(0.15, gt=0, description="K_in of eq. 19 [s]", json_schema_extra=SLIDING_K)
    gains: list[float] = Field(
        [2.3], min_length=1, description="W_in per axis (smc) [-]", json_schema_extra=SLIDING_GAINS
    )
    stiffness_estimate: float = Field(2000.0, gt=0, description="K_s estimate (qp mode) [N/m]")
    barrier_rate: float = Field(
        5.0, gt=0, description="gamma while phi <= 0: how fast the limit is approached (qp) [1/s]"
    )
    recovery_rate: float = Field(
        40.0, gt=0, lt=50.0, description="gamma while phi > 0: how fast it is left (qp) [1/s]"
    )


@TASKS.register("force_limit")
class ForceLimit(SlidingWrenchTask):
    """Level-1 obstacle inequalities (eq. 31-34), as sliding mode or as a QP barrier."""

    Params = ForceLimitParams
    params: ForceLimitParams
    error_unit = "N"

    def __init__(self, params: ForceLimitParams, ctx: TaskContext):
        super().__init__(params, ctx)
        self.kind = "equality" if params.mode == "smc" else "inequality"
        self.active = self._core.active
        """phi_i > 0 per axis (a view of the compiled task's array)."""

    def build_core(self, axes: list[int]) -> ForceLimitCore:
        """The compiled rows; the reset clears the active rows too."""
        return ForceLimitCore(axes, float(self.ctx.dt), self.ctx.robot.nv)

    def compute(self, snap: Snapshot) -> None:
        r"""Eq. (19), (31)-(34), or the barrier row of the ``qp`` mode (compiled).

        :math:`\sigma_i = |F_i| - F_{max}`, :math:`\dot\sigma_i = \mathrm{sign}(F_i)\dot F_i`;
        ``smc``: the rows :math:`K_{in}\,\mathrm{sign}(F_i) J_{n,i}`,
        :math:`b_i = -s\,\overline W_{in,i} u^+` while :math:`\phi_i > 0`, zero rows
        otherwise; ``qp``: the rows :math:`-\mathrm{sign}(F_i) J_{n,i}` and their upper bound
        (module docstring), divided by :math:`K_{in}\hat K_s` so that they are in m/s^2 like
        the other rows (QP conditioning). Both in ``src/force_tasks.cpp``.
        """
        p = self.params
        wrench, jacobian = snap.wrench_in_tool, snap.jacobian_tool_local
        if p.mode == "smc":
            self._core.compute_smc(
                wrench,
                jacobian,
                self._A_qdd,
                self.b,
                p.k,
                p.switching_gain,
                p.stiffness_sign,
                p.f_max,
            )
        else:
            self._core.compute_qp(
                wrench,
                jacobian,
                snap.drift_tool_local,
                self._A_qdd,
                self.upper,
                p.k,
                p.f_max,
                p.stiffness_estimate,
                p.barrier_rate,
                p.recovery_rate,
            )

    @property
    def lateral_force_limit(self) -> float | None:
        """``F_max`` [N]."""
        return self.params.f_max

    def columns(self) -> list[Column]:
        """Gains, phi and sigma per axis (:meth:`row_columns`), and whether each row is active."""
        active = [
            Column(f"active_in_{a}", "-", f"1 while the row of axis {a} is active (phi > 0)")
            for a in self.params.axes
        ]
        return self.row_columns("in") + active

    def write_columns(self, row: np.ndarray) -> None:
        """Gains, phi and sigma per axis, then the active flags."""
        m = 3 * len(self.params.axes)
        self.write_row_columns(row[:m])
        row[m:] = self.active
