r"""Parameter adaptation with sigma-modification (Gierlak 2021, (38)-(39), gains (A30)-(A31)).

.. math::
    \dot{\hat p}_\tau = \Gamma_\tau Y_\tau^T s_\tau - k_\tau \|s_\tau\| \Gamma_\tau \hat p_\tau
    \;(38), \qquad
    \dot{\hat p}_n = \Gamma_n Y_n^T s_n - k_n |s_n| \Gamma_n \hat p_n \;(39),

integrated with explicit Euler at the control period on the estimates held by a
``cooperative_force`` task (vectors ordered as (A28) and (A29), see
:data:`wbc.papers.gierlak2021.regressor.TAU_PARAMETER_NAMES` and ``N_PARAMETER_NAMES``). The
updater runs before the task's rows are computed, so the tick's compensation already uses the
updated estimates; ``Y`` and ``s`` are those of the current measurements. The step runs in the
task's compiled core (``wbc._core.CooperativeForceCore.adapt``), in place on its estimates.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from wbc.control.updaters.base import UPDATERS, Updater, UpdaterParams
from wbc.core.timeseries import Column
from wbc.model.state import Snapshot
from wbc.papers.gierlak2021.cooperative_force import CooperativeForce
from wbc.papers.gierlak2021.regressor import N_PARAMETER_NAMES, TAU_PARAMETER_NAMES

GAMMA_TAU_A30 = (
    6.5e-5, 6.5e-9, 1.8e-4, 1.8e-8, 1.13, 1.13e-9, 0.64, 6.4e-10, 11.4,
    0.113, 1.13e-9, 1.3, 6.5e-10, 5.3e3, 5.2e2, 5.2e2, 1.9e2, 18.2, 18.3,
)  # fmt: skip
"""Diagonal of Gamma_tau (A30), units [unit(p_i)^2 / (N m)]. The last ten entries are the
paper's; the first nine are unreadable in the text and chosen by analogy with Gamma_n (A31) (same
gain for the same base parameter) and with the readable tail (a P_e entry about 1e-4 to 1e-9 of
its base parameter's gain). With these, the gravity entries p1, p2 of p_tau adapt far slower than
the friction entries p8..p13: from zero estimates the tangential gravity load is taken by the
Coulomb columns, and the run diverges once joints 2-3 reverse (README, Fidelity)."""

GAMMA_N_A31 = (
    6.5e-5, 1.8e-4, 1.8e-8, 1.13, 0.64, 0.113, 1.13e-9, 6.5e-2, 6.5e-8, 0.52, 0.52, 1.8e-2, 1.8e-2,
)  # fmt: skip
"""Diagonal of Gamma_n (A31), units [unit(p_i)^2 / N^2]."""


class ParameterAdaptationParams(UpdaterParams):
    """Gains of (38)-(39): (A30), (A31) and Table A3 by default."""

    gamma_tau: list[float] = Field(
        list(GAMMA_TAU_A30),
        description="diagonal of Gamma_tau (19 entries, order of (A28)); see GAMMA_TAU_A30",
    )
    gamma_n: list[float] = Field(
        list(GAMMA_N_A31), description="diagonal of Gamma_n (13 entries, order of (A29))"
    )
    k_tau: float = Field(0.01, ge=0, description="sigma-modification k_tau of (38) [-]")
    k_n: float = Field(0.01, ge=0, description="sigma-modification k_n of (39) [-]")

    @field_validator("gamma_tau")
    @classmethod
    def _tau_size(cls, values: list[float]) -> list[float]:
        return _check_gains(values, len(TAU_PARAMETER_NAMES), "gamma_tau", "(A28)")

    @field_validator("gamma_n")
    @classmethod
    def _n_size(cls, values: list[float]) -> list[float]:
        return _check_gains(values, len(N_PARAMETER_NAMES), "gamma_n", "(A29)")


def _check_gains(values: list[float], n: int, name: str, where: str) -> list[float]:
    if len(values) != n:
        raise ValueError(
            f"{name} needs {n} entries (one per parameter of {where}), got {len(values)}"
        )
    if min(values) <= 0.0:
        raise ValueError(f"{name} must be > 0 (Gamma = Gamma^T > 0), got {min(values)}")
    return values


@UPDATERS.register("parameter_adaptation")
class ParameterAdaptation(Updater):
    """(38)-(39) on the estimates of a ``cooperative_force`` task."""

    Params = ParameterAdaptationParams
    task_type = CooperativeForce
    params: ParameterAdaptationParams
    task: CooperativeForce
    adapts = "parameter estimates"

    def __init__(self, params: ParameterAdaptationParams, task: CooperativeForce, dt: float):
        super().__init__(params, task, dt)
        self.gamma_tau = np.array(params.gamma_tau)
        self.gamma_n = np.array(params.gamma_n)
        self.rate_tau = np.zeros(self.gamma_tau.size)
        self.rate_n = np.zeros(self.gamma_n.size)

    def reset(self) -> None:
        """The estimates themselves are reset by the task."""
        self.rate_tau[:] = 0.0
        self.rate_n[:] = 0.0

    def update(self, snap: Snapshot, last_solution: np.ndarray | None) -> None:
        """One Euler step of (38)-(39) from the current ``Y`` and ``s`` (compiled)."""
        t, p = self.task, self.params
        t.signals(snap)
        t.core.adapt(
            self.gamma_tau, self.gamma_n, p.k_tau, p.k_n, self.dt, self.rate_tau, self.rate_n
        )

    def columns(self) -> list[Column]:
        """Norms of the estimate rates (mixed units of (A28)-(A29), per second)."""
        return [
            Column("p_hat_tau_rate_norm", "(A28)/s", "norm of p_hat_tau' (38)"),
            Column("p_hat_n_rate_norm", "(A29)/s", "norm of p_hat_n' (39)"),
        ]

    def write_columns(self, row: np.ndarray) -> None:
        """The two norms."""
        row[0] = np.linalg.norm(self.rate_tau)
        row[1] = np.linalg.norm(self.rate_n)
