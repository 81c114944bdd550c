r"""Decision variables of the control problem, registered by name in :data:`FORMULATIONS`.

- ``acceleration``: :math:`x = \ddot q` (Solanes et al.: the robot's own joint controller tracks
  the commanded acceleration, eq. 5).
- ``torque``: :math:`x = [\ddot q; \tau]` with the rigid-body dynamics
  :math:`M \ddot q + h = \tau + J_n^T F_{meas}` as a hard equality and torque limits as bounds.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from wbc.core.registry import Registry
from wbc.model.state import Snapshot

FORMULATIONS: Registry[type[Formulation]] = Registry("formulation")
"""YAML name (a stack's ``formulation``) -> formulation class."""


class Formulation:
    """Layout of the decision vector ``x`` and the command it gives the arm.

    Args:
        nv: number of joint velocities.

    Attributes:
        name: the registered name.
        command_unit: unit of the command sent to the arm.
    """

    name: ClassVar[str] = ""
    command_unit: ClassVar[str] = ""

    def __init__(self, nv: int):
        self.nv = int(nv)

    @property
    def n(self) -> int:
        """Size of the decision vector."""
        return self.nv

    @property
    def qdd(self) -> slice:
        """Columns of the joint accelerations [rad/s^2]."""
        return slice(0, self.nv)

    @property
    def tau(self) -> slice:
        """Columns of the joint torques [N m] (torque formulation only)."""
        raise ValueError(f"the {self.name} formulation has no torque variables")

    @property
    def n_dynamics_rows(self) -> int:
        """Number of hard equality rows the formulation adds (the dynamics)."""
        return 0

    def dynamics_rows(self, snap: Snapshot, A: np.ndarray, b: np.ndarray) -> None:
        """Write the formulation's hard equality rows (none by default)."""

    def command(self, x: np.ndarray) -> np.ndarray:
        """The command sent to the arm, from the solution ``x``."""
        raise NotImplementedError


@FORMULATIONS.register("acceleration")
class AccelerationFormulation(Formulation):
    r""":math:`x = \ddot q`; the command is the joint acceleration [rad/s^2] (Solanes eq. 5)."""

    name = "acceleration"
    command_unit = "rad/s^2"

    def command(self, x: np.ndarray) -> np.ndarray:
        """The commanded joint accelerations [rad/s^2]."""
        return x[: self.nv]


@FORMULATIONS.register("torque")
class TorqueFormulation(Formulation):
    r""":math:`x = [\ddot q; \tau]` with the dynamics as hard rows; the command is :math:`\tau`."""

    name = "torque"
    command_unit = "N m"

    @property
    def n(self) -> int:
        """Size of the decision vector ``[q''; tau]``."""
        return 2 * self.nv

    @property
    def tau(self) -> slice:
        """Columns of the joint torques [N m]."""
        return slice(self.nv, 2 * self.nv)

    @property
    def n_dynamics_rows(self) -> int:
        """The rigid-body dynamics: one row per joint."""
        return self.nv

    def dynamics_rows(self, snap: Snapshot, A: np.ndarray, b: np.ndarray) -> None:
        r"""Write :math:`[M, -I] x = -h + J_n^T F_{meas}` into ``A`` (nv, n) and ``b`` (nv,)."""
        nv = self.nv
        A[:, :nv] = snap.mass_matrix
        A[:, nv:] = -np.eye(nv)
        b[:] = snap.jacobian_tool_local.T @ snap.wrench_in_tool - snap.nonlinear_effects

    def command(self, x: np.ndarray) -> np.ndarray:
        """The commanded joint torques [N m]."""
        return x[self.tau]


def build_formulation(name: str, nv: int) -> Formulation:
    """The formulation registered as ``name`` for an arm of ``nv`` joints.

    Raises:
        UnknownName: no such formulation (with "did you mean").
    """
    return FORMULATIONS.get(name)(nv)
