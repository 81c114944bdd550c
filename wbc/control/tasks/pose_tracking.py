"""Pose tracking of the tool (Solanes et al. 2018, eq. 37), on selectable axes."""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from wbc._core import PoseTrackingCore
from wbc.control.references import PoseReference
from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable
from wbc.model.state import Snapshot

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


class PoseTrackingParams(TaskParams):
    """Gains of eq. (37)."""

    reference: str = Field("path", description="name of a pose reference of the scenario")
    axes: list[str] = Field(list(AXES), min_length=1, description="subset of x y z roll pitch yaw")
    kp: float = Field(
        3.0, ge=0, description="K_Tp [1/s^2]", json_schema_extra=tunable("1/s^2", 0.0, 50.0)
    )
    kv: float = Field(
        5.0, gt=0, description="K_Tv [1/s]", json_schema_extra=tunable("1/s", 0.5, 30.0)
    )
    switching_gain: float = Field(
        0.0,
        ge=0,
        description="u_T+ [m/s^2 or rad/s^2] of the switching term; 0 disables it",
        json_schema_extra=tunable("m/s^2 or rad/s^2", 0.0, 0.1),
    )
    drift_compensation: bool = Field(
        True, description="subtract J'q' (eq. 3); the paper instead relies on the switching term"
    )
    position_tolerance: float = Field(
        0.05,
        gt=0,
        description="position error a run may keep [m]; beyond it at the end the run is "
        "degraded (the bundled contact scenarios track within 25 mm)",
    )
    angle_tolerance: float = Field(
        0.2, gt=0, description="angle error a run may keep [rad] (about 11 deg), likewise"
    )

    @field_validator("axes")
    @classmethod
    def _known_axes(cls, axes: list[str]) -> list[str]:
        bad = [a for a in axes if a not in AXES]
        if bad:
            raise ValueError(f"unknown axes {bad}; choose from {list(AXES)}")
        if len(set(axes)) != len(axes):
            raise ValueError("axes repeated")
        return axes


@TASKS.register("pose_tracking")
class PoseTracking(Task):
    r"""Level-2 tracking (eq. 37) on the selected rows of the analytic Jacobian.

    .. math::
        J \ddot q = \ddot p_{ref} + K_{Tv}\dot e + K_{Tp} e
                    + \mathrm{sign}(\dot e + K_{Tp} K_{Tv}^{-1} e)\,u_T^+ \;[- \dot J \dot q],

    with :math:`e = p_{ref} - p` (angles wrapped to :math:`[-\pi, \pi)`, as
    :func:`wbc.model.rpy.wrap_angle`). The error is logged in [m] for positions and [rad] for
    angles.
    The rows are compiled (``src/pose_tracking.cpp``); the reference is evaluated here.
    """

    Params = PoseTrackingParams
    params: PoseTrackingParams
    error_unit = "m | rad"

    def __init__(self, params: PoseTrackingParams, ctx: TaskContext):
        super().__init__(params, ctx)
        if params.reference not in ctx.references:
            from wbc.core.errors import UnknownName

            raise UnknownName("reference", params.reference, ctx.references)
        ref = ctx.references[params.reference]
        if not isinstance(ref, PoseReference):
            raise ValueError(f"reference {params.reference!r} is not a pose reference")
        self.reference = ref
        self.rows = np.array([AXES.index(a) for a in params.axes])
        self.angular = self.rows >= 3
        self.uses_angle_rates = bool(self.angular.any())  # rows of E^-1 (eq. 4)
        self.row_names = list(params.axes)
        self.tracked_position_axes = [a for a in params.axes if a in ("x", "y", "z")]
        self.error = np.zeros(len(self.rows))
        self.error_rate = np.zeros(len(self.rows))
        self.pose_ref = np.zeros(6)
        self._core = PoseTrackingCore([int(k) for k in self.rows])
        self._A_qdd = None

    def bind(self, A, b, lower=None, upper=None) -> None:
        """Keep the view of the joint-acceleration columns the compiled rows write into."""
        super().bind(A, b, lower, upper)
        self._A_qdd = A[:, self.ctx.formulation.qdd]

    @property
    def error_tolerance(self) -> np.ndarray:
        """``position_tolerance`` [m] on position rows, ``angle_tolerance`` [rad] on angles."""
        p = self.params
        return np.where(self.angular, p.angle_tolerance, p.position_tolerance)

    def compute(self, snap: Snapshot) -> None:
        """Eq. (37) (compiled: ``src/pose_tracking.cpp``)."""
        p = self.params
        ref, ref_d, ref_dd = self.reference.evaluate(snap.t)
        self.pose_ref = ref
        self._core.rows(
            ref,
            ref_d,
            ref_dd,
            snap.pose_tool,
            snap.pose_rate_tool,
            snap.drift_analytic,
            snap.jacobian_analytic,
            p.kp,
            p.kv,
            p.switching_gain,
            p.drift_compensation,
            self._A_qdd,
            self.b,
            self.error,
            self.error_rate,
        )
