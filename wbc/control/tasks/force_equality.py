r"""Force equalities by conventional sliding mode (Solanes et al. 2018, eq. 18, 21, 27-30, 34-35).

Each selected wrench axis :math:`i` of the measured wrench in the tool frame (``z``: the normal
force :math:`F_z`; ``alpha``, ``beta``: the torques :math:`F_\alpha, F_\beta` about the tool X
and Y axes) has the constraint :math:`\sigma_i = F_i - F_{i,ref} = 0` (eq. 27-29), augmented
with its rate :math:`\phi_i = \sigma_i + K_{eq,i}\dot\sigma_i` (eq. 18), and the row

.. math::
    K_{eq,i}\, (J_n \ddot q)_i = -s\, \overline W_{eq,i}\, \mathrm{sign}(\phi_i)\, u^+
    \qquad \text{(eq. 30, 34)}.

Sign convention: wbc's wrench is the one the environment exerts on the tool, so every contact
stiffness is restoring, :math:`\partial F / \partial p = -K_s` (pressing deeper along the tool's
Z makes :math:`F_z` more negative). The paper folds a positive :math:`K_s` into
:math:`\overline W`; here ``stiffness_sign = -1`` (default) makes :math:`s = -1`, so the law
drives :math:`\phi \to 0` in wbc's convention.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from wbc._core import ForceEqualityCore
from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable
from wbc.core.timeseries import Column
from wbc.model.state import Snapshot

WRENCH_AXES = {"x": 0, "y": 1, "z": 2, "alpha": 3, "beta": 4, "gamma": 5}
UNITS = {"x": "N", "y": "N", "z": "N", "alpha": "N m", "beta": "N m", "gamma": "N m"}
SLIDING_K = tunable("s", 0.02, 0.5)
"""Tuning range of K in phi = sigma + K sigma' [s]."""
SLIDING_GAINS = tunable("-", 0.0, 40.0)
"""Tuning range of the per-axis gain weights W [-]."""
SWITCHING_GAIN = tunable("m/s^2", 0.005, 0.2)
"""Tuning range of the switching gain u+ [m/s^2]."""


class SlidingWrenchParams(TaskParams):
    """What every sliding-mode task on the measured wrench shares."""

    axes: list[str] = Field(min_length=1, description="wrench axes: x y z alpha beta gamma")
    k: float = Field(
        0.15,
        gt=0,
        description="K of phi = sigma + K sigma' (eq. 18-19) [s]",
        json_schema_extra=SLIDING_K,
    )
    gains: list[float] = Field(
        min_length=1, description="W per axis, or one for all [-]", json_schema_extra=SLIDING_GAINS
    )
    switching_gain: float = Field(
        0.06, gt=0, description="u+ [m/s^2]", json_schema_extra=SWITCHING_GAIN
    )
    stiffness_sign: float = Field(-1.0, description="sign of dF/dp in wbc's convention (-1)")

    @field_validator("axes")
    @classmethod
    def _known(cls, axes: list[str]) -> list[str]:
        bad = [a for a in axes if a not in WRENCH_AXES]
        if bad:
            raise ValueError(f"unknown wrench axes {bad}; choose from {list(WRENCH_AXES)}")
        return axes

    @field_validator("gains")
    @classmethod
    def _positive(cls, gains: list[float]) -> list[float]:
        if any(g < 0 for g in gains):
            raise ValueError("gains must be >= 0")
        return gains


class SlidingWrenchTask(Task):
    r"""Rows on selected axes of the measured wrench with :math:`\phi = \sigma + K\dot\sigma`.

    Holds the per-axis gains :math:`\overline W_i` (changed by the switching-gain updaters),
    :math:`\phi(k)` and :math:`\phi(k-1)`, and the backward difference of the (already
    low-passed) sensor signal over the control period, as in the paper's pseudo-code. The rows
    and this state are compiled (``src/force_tasks.cpp``): ``gains``, ``phi``, ``phi_prev`` and
    ``error`` are NumPy views of the compiled task's arrays, changed in place.
    """

    params: SlidingWrenchParams
    gains: np.ndarray
    phi: np.ndarray
    phi_prev: np.ndarray

    def __init__(self, params: SlidingWrenchParams, ctx: TaskContext):
        super().__init__(params, ctx)
        n = len(params.axes)
        if len(params.gains) not in (1, n):
            raise ValueError(f"gains needs 1 or {n} values (one per axis)")
        self.rows = np.array([WRENCH_AXES[a] for a in params.axes])
        self.row_names = list(params.axes)
        self.initial_gains = np.broadcast_to(np.array(params.gains, float), (n,))
        self._core = self.build_core(self.rows.tolist())
        self.gains = self._core.gains
        self.gains[:] = self.initial_gains
        self.phi = self._core.phi
        self.phi_prev = self._core.phi_prev
        self.error = self._core.error
        self._A_qdd: np.ndarray | None = None

    def build_core(self, axes: list[int]):
        """The compiled task holding the state, for the wrench indices ``axes`` (0..5)."""
        raise NotImplementedError

    def bind(self, A, b, lower=None, upper=None) -> None:
        """Receive the views to write into, and name the joint-acceleration columns of ``A``."""
        super().bind(A, b, lower, upper)
        self._A_qdd = A[:, self.ctx.formulation.qdd]

    def reset(self) -> None:
        """Gains back to their initial values, derivative memory cleared."""
        self.gains[:] = self.initial_gains
        self._core.reset()

    def row_columns(self, tag: str) -> list[Column]:
        """Per axis: ``u_<axis>_plus`` = W u+ [m/s^2], ``phi_<tag>_<axis>``, ``sigma_<tag>_<a>``."""
        cols = []
        for a in self.params.axes:
            unit = UNITS[a]
            cols += [
                Column(f"u_{a}_plus", "m/s^2", f"switching gain W u+ of axis {a} (eq. 21-22)"),
                Column(f"phi_{tag}_{a}", unit, f"phi = sigma + K sigma' of axis {a} (eq. 18-19)"),
                Column(f"sigma_{tag}_{a}", unit, f"constraint sigma of axis {a} (eq. 27-33)"),
            ]
        return cols

    def write_row_columns(self, row: np.ndarray) -> None:
        """The values of :meth:`row_columns`, axis by axis."""
        row[0::3] = self.gains * self.params.switching_gain
        row[1::3] = self.phi
        row[2::3] = self.error


class ForceEqualityParams(SlidingWrenchParams):
    """Parameters of Solanes section 6.1 v) by default."""

    axes: list[str] = Field(["z", "alpha", "beta"], min_length=1, description="wrench axes")
    targets: dict[str, float] = Field(
        default_factory=lambda: {"z": -15.0},
        description="F_i,ref per axis [N or N m]; axes not listed target 0",
        json_schema_extra=tunable(None, {"N": [-40.0, 40.0], "N m": [-2.0, 2.0]}),
    )
    k: float = Field(0.15, gt=0, description="K_eq of eq. 18 [s]", json_schema_extra=SLIDING_K)
    gains: list[float] = Field(
        [0.33, 16.0, 16.0],
        min_length=1,
        description="W_eq per axis (eq. 35) [-]",
        json_schema_extra=SLIDING_GAINS,
    )


@TASKS.register("force_equality")
class ForceEquality(SlidingWrenchTask):
    """Level-1 force equalities (eq. 27-30, 34): contact pressure and a perpendicular tool."""

    Params = ForceEqualityParams
    params: ForceEqualityParams
    error_unit = "N | N m"

    def __init__(self, params: ForceEqualityParams, ctx: TaskContext):
        unknown = [a for a in params.targets if a not in params.axes]
        if unknown:
            raise ValueError(f"targets for axes not in 'axes': {unknown}")
        super().__init__(params, ctx)
        self.reference = self._core.reference
        """F_i,ref per axis [N or N m] (a view of the compiled task's array)."""

    def build_core(self, axes: list[int]) -> ForceEqualityCore:
        """The compiled rows, with the declared references."""
        p = self.params
        reference = [float(p.targets.get(a, 0.0)) for a in p.axes]
        return ForceEqualityCore(axes, float(self.ctx.dt), self.ctx.robot.nv, reference)

    def compute(self, snap: Snapshot) -> None:
        r"""Eq. (18), (27)-(30), (34) (compiled: ``src/force_tasks.cpp``).

        :math:`\sigma_i = F_i - F_{i,ref}`, :math:`\phi_i = \sigma_i + K_{eq}\dot F_i`, the
        rows :math:`K_{eq} J_{n,i}` and :math:`b_i = -s\,\overline W_{eq,i}\,
        \mathrm{sign}(\phi_i)\,u^+`.
        """
        p = self.params
        self._core.compute(
            snap.wrench_in_tool,
            snap.jacobian_tool_local,
            self._A_qdd,
            self.b,
            p.k,
            p.switching_gain,
            p.stiffness_sign,
        )

    @property
    def desired_normal_force(self) -> float | None:
        """``-F_z,ref`` [N] when the normal force is one of the axes."""
        if "z" not in self.params.axes:
            return None
        return float(-self.reference[self.params.axes.index("z")])

    def columns(self) -> list[Column]:
        """Gains, phi and sigma per axis (:meth:`row_columns`)."""
        return self.row_columns("eq")

    def write_columns(self, row: np.ndarray) -> None:
        """Gains, phi and sigma per axis."""
        self.write_row_columns(row)
