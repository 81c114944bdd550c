r"""Adaptive switching gains (Solanes et al. 2018, eq. 21 and 22; pseudo-code lines 9-10).

Both act on the per-row gain weights :math:`\overline W_i` of a sliding-mode task
(``force_equality`` or ``force_limit`` in ``smc`` mode), the switching gain :math:`u^+` being
shared, so the logged gains are :math:`u_i^+ = \overline W_i u^+`.

The paper gives the step twice, and the two readings differ by the factor :math:`u^+`; the
parameter ``step`` chooses one:

``gain`` (the default): the effective gain :math:`u_i^+` moves by :math:`T_s\mu` per tick, as
eq. (21)-(22) are written (on :math:`u^+`), i.e. :math:`\overline W_i` by :math:`T_s\mu/u^+`;

``weight``: the weight :math:`\overline W_i` moves by :math:`T_s\mu` per tick, as the paper's
pseudo-code (section 4.7, lines 9-10) writes it, i.e. :math:`u_i^+` by :math:`T_s\mu u^+`:
with :math:`u^+ = 0.06` m/s^2, 1/u+ = 17 times slower. The inequality gain of Fig. 3 would then
need about 70 s of violated constraint to go from 0.225 to 0.138 m/s^2, far longer than the
contact phases of the experiments.

:math:`\mu` is in 1/s with either reading (the paper's 0.02); with ``gain`` the step
:math:`T_s\mu` is in m/s^2 (the unit of :math:`u_i^+`, :math:`\mu` read as m/s^3), with
``weight`` it is dimensionless (the unit of :math:`\overline W_i`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from wbc._core import equality_switching_step, inequality_switching_step
from wbc.control.tasks.force_equality import ForceEquality
from wbc.control.tasks.force_limit import ForceLimit
from wbc.control.updaters.base import UPDATERS, Updater, UpdaterParams
from wbc.model.state import Snapshot

StepReading = Literal["gain", "weight"]
"""Which quantity moves by :math:`T_s\\mu` per tick: the gain :math:`u_i^+` or the weight."""

STEP_FIELD: StepReading = Field(  # pydantic types a field as its default
    "gain",
    description="'gain': u_i+ moves by T_s mu per tick (eq. 21-22 as written); 'weight': W_i "
    "moves by T_s mu (the pseudo-code, lines 9-10), u+ times slower",
)


def weight_step(dt: float, mu: float, switching_gain: float, reading: StepReading) -> float:
    r"""The step of the weights :math:`\overline W_i` for one tick of eq. (21) or (22) [-].

    Args:
        dt: control period :math:`T_s` [s].
        mu: adaptation speed :math:`\mu` [1/s].
        switching_gain: the shared gain :math:`u^+` [m/s^2].
        reading: ``gain`` (:math:`T_s\mu/u^+`, so that :math:`u_i^+` moves by :math:`T_s\mu`)
            or ``weight`` (:math:`T_s\mu`).
    """
    return dt * mu / switching_gain if reading == "gain" else dt * mu


class SwitchingGainParams(UpdaterParams):
    """Adaptation speed of eq. (21)."""

    mu: float = Field(0.02, gt=0, description="mu_eq [1/s]")
    relaxation: int = Field(
        1, ge=1, le=10, description="steps allowed to cross the sliding surface before increasing"
    )
    step: StepReading = STEP_FIELD


@UPDATERS.register("switching_gain")
class SwitchingGain(Updater):
    r"""Eq. (21) on the equality rows.

    :math:`u_i^+(k) = |u_i^+(k-1) + T_s\,\mu\,\mathrm{sign}\,\phi_i(k)\,
    \mathrm{sign}\,\phi_i(k-1)|`.

    The gain grows while :math:`\phi` keeps its sign (the sliding surface is not reached) and
    shrinks while it alternates (chattering around it). Updaters run before the tasks of the
    tick, so the law reads :math:`\phi(k-1), \phi(k-2)`: one tick behind the paper's
    pseudo-code, negligible for an adaptation step of :math:`T_s\mu = 4\cdot10^{-4}`.

    With ``relaxation`` :math:`r > 1` (the paper's remark after eq. 22, which names the sliding
    surface as well as the constraint boundary) the gain increases only once :math:`\phi` has
    kept its sign for :math:`r + 1` consecutive samples (the surface not crossed within
    :math:`r` steps, as ``relaxation`` of eq. 22); it still decreases at every change of sign.
    A loop with a delay of :math:`d` samples cannot switch faster than every :math:`d + 1`
    steps, so with :math:`r = 1` its chattering itself makes the gain grow.
    """

    Params = SwitchingGainParams
    params: SwitchingGainParams
    task_type = ForceEquality
    task: ForceEquality
    adapts = "equality switching gains"

    def __init__(self, params, task: ForceEquality, dt):
        super().__init__(params, task, dt)
        self._seen = 0
        self._same_run = np.zeros(len(task.rows), dtype=np.int64)

    def reset(self) -> None:
        """Start again from the task's initial gains."""
        self._seen = 0
        self._same_run[:] = 0

    def update(self, snap: Snapshot, last_solution: np.ndarray | None) -> None:
        """Adapt from the last two values of phi."""
        t = self.task
        self._seen += 1
        if self._seen < 3:  # phi(k-1) needs two computed ticks
            return
        p = self.params
        step = weight_step(self.dt, p.mu, t.params.switching_gain, p.step)  # module docstring
        # eq. 21, in place on the task's gains (compiled: src/switching_gains.cpp)
        equality_switching_step(t.phi, t.phi_prev, t.gains, self._same_run, p.relaxation, step)


class InequalitySwitchingGainParams(UpdaterParams):
    """Adaptation speed of eq. (22) and the optional relaxation."""

    mu: float = Field(0.02, gt=0, description="mu_in [1/s]")
    relaxation: int = Field(
        1, ge=1, le=10, description="steps allowed to cross the boundary before increasing"
    )
    step: StepReading = STEP_FIELD


@UPDATERS.register("inequality_switching_gain")
class InequalitySwitchingGain(Updater):
    r"""Eq. (22): :math:`u_i^+(k) = |u_i^+(k-1) + T_s\,\mu\,f_{ASG}|`.

    :math:`f_{ASG} = 1` if the constraint was violated at :math:`k-1` and still is at :math:`k`,
    :math:`-1` if it was violated at :math:`k-1` and is fulfilled at :math:`k`, else 0. With
    ``relaxation`` :math:`r > 1` (the paper's remark after eq. 22) the gain only increases once
    the constraint has stayed violated for :math:`r` consecutive steps.
    """

    Params = InequalitySwitchingGainParams
    params: InequalitySwitchingGainParams
    task_type = ForceLimit
    task: ForceLimit
    adapts = "inequality switching gains"

    @classmethod
    def accepts(cls, task) -> str | None:
        """A ``force_limit`` in ``smc`` mode only (the ``qp`` mode has no switching gain)."""
        why = super().accepts(task)
        if why is None and task.params.mode != "smc":
            return f"task {task.name!r} is a force_limit in {task.params.mode!r} mode, not 'smc'"
        return why

    def __init__(self, params, task: ForceLimit, dt):
        super().__init__(params, task, dt)
        if task.params.mode != "smc":
            raise ValueError(f"task {task.name!r} is not a force_limit in smc mode")
        self._violated_run = np.zeros(len(task.rows), dtype=np.int64)
        self._seen = 0

    def reset(self) -> None:
        """Start again."""
        self._violated_run[:] = 0
        self._seen = 0

    def update(self, snap: Snapshot, last_solution: np.ndarray | None) -> None:
        """Adapt from phi(k-1) and phi(k)."""
        t, p = self.task, self.params
        self._seen += 1
        step = weight_step(self.dt, p.mu, t.params.switching_gain, p.step)  # module docstring
        # eq. 22, in place; the violations are counted from the first tick, the gains adapt
        # once phi(k-1) exists (compiled: src/switching_gains.cpp)
        inequality_switching_step(
            t.phi, t.phi_prev, t.gains, self._violated_run, p.relaxation, step, self._seen >= 3
        )
