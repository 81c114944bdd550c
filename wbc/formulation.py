r"""Decision variables of the control problem.

- ``acceleration``: :math:`x = \ddot q` (Solanes et al.: the robot's own joint controller tracks
  the commanded acceleration, eq. 5).
- ``torque``: :math:`x = [\ddot q; \tau]` with the rigid-body dynamics
  :math:`M \ddot q + h = \tau + J_n^T F_{meas}` as a hard equality and torque limits as bounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.errors import UnknownName
from wbc.state import Snapshot

FORMULATIONS = ("acceleration", "torque")


@dataclass(frozen=True)
class Formulation:
    """Layout of the decision vector.

    Attributes:
        name: ``acceleration`` or ``torque``.
        nv: number of joint velocities.
    """

    name: str
    nv: int

    def __post_init__(self) -> None:
        if self.name not in FORMULATIONS:
            raise UnknownName("formulation", self.name, FORMULATIONS)

    @property
    def n(self) -> int:
        """Size of the decision vector."""
        return self.nv if self.name == "acceleration" else 2 * self.nv

    @property
    def qdd(self) -> slice:
        """Columns of the joint accelerations [rad/s^2]."""
        return slice(0, self.nv)

    @property
    def tau(self) -> slice:
        """Columns of the joint torques [N m] (torque formulation only)."""
        if self.name != "torque":
            raise ValueError("the acceleration formulation has no torque variables")
        return slice(self.nv, 2 * self.nv)

    @property
    def n_dynamics_rows(self) -> int:
        """Number of hard equality rows the formulation adds (the dynamics)."""
        return self.nv if self.name == "torque" else 0

    def dynamics_rows(self, snap: Snapshot, A: np.ndarray, b: np.ndarray) -> None:
        r"""Write :math:`[M, -I] x = -h + J_n^T F_{meas}` into ``A`` (nv, n) and ``b`` (nv,)."""
        nv = self.nv
        A[:, :nv] = snap.mass_matrix
        A[:, nv:] = -np.eye(nv)
        b[:] = snap.jacobian_tool_local.T @ snap.wrench_in_tool - snap.nonlinear_effects

    def joint_acceleration(self, x: np.ndarray) -> np.ndarray:
        """The commanded joint accelerations [rad/s^2] in ``x``."""
        return x[: self.nv]

    def joint_torque(self, x: np.ndarray) -> np.ndarray:
        """The commanded joint torques [N m] in ``x`` (torque formulation)."""
        return x[self.tau]
