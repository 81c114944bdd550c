r"""Cooperative position/force control with adaptive compensation (Gierlak 2021, (5)-(39)).

The law of Gierlak's Section 4 for the 3-DOF arm of :mod:`wbc.models.gierlak2021`, in the
torque formulation: the task computes the task-space force ``U`` of (17) and asks the actuation
to realise it, ``tau_pin = T^T J^T U`` (the paper's (A1) ``U = J^-T u`` and the drive-train map of
the model), as three rows ``tau = tau_cmd`` on the decision vector ``[q''; tau]``.

Task space and signs
--------------------
``c = (c_tau1, c_tau2, c_n) = (x_D, y_D, -z_D)`` [m]: the two tangential directions of the
horizontal contact plane and the normal direction pointing **into** the surface, so that the
pressing force grows with ``c_n`` as ``E theta`` of (3)-(4) requires (``c_n = P_e F_en + const``).
``F_en`` [N] is the pressing force (>= 0); ``Lambda`` of (1), (2) is the measured force exerted
by the environment on the tool at point D, in these coordinates: ``Lambda = (F_x, F_y, -F_z)``
with ``F`` in world axes, i.e. ``Lambda_n = -F_en`` and the tangential part the friction of (A17).

Errors and the law
------------------
.. math::
    \tilde c_\tau = c_{\tau d} - c_\tau \;(5), \quad \tilde F_{en} = F_{end} - F_{en} \;(6),
    \quad \delta = c_n - c_{n\,nom} - F_{end}/K_e \;(7),

    s_\tau = \dot{\tilde c}_\tau + \Lambda_\tau \tilde c_\tau \;(9), \quad
    s_n = \dot{\tilde F}_{en} - w_\delta\dot\delta
          + \Lambda_n(\tilde F_{en} - w_\delta \delta) \;(10),

    v = \begin{bmatrix} \dot c_{\tau d} + \Lambda_\tau \tilde c_\tau \\
        \dot F_{end} - w_\delta \dot\delta + \Lambda_n(\tilde F_{en} - w_\delta\delta)
        \end{bmatrix} \;(14), \qquad
    U = K_D s + \hat f - \Lambda - r \;(17), \quad \hat f = [Y_\tau \hat p_\tau; Y_n \hat p_n]
    \;(25)-(27),

with the robust term :math:`r_\tau = -K_\tau s_\tau / \sqrt{\|s_\tau\|^2 + \epsilon_\tau^2}`,
:math:`r_n = -K_n \tanh(s_n / \epsilon_n)` (34)-(35) smoothed as Remark 1 suggests. The sign of
the :math:`\Lambda` term of (14) is the one that makes (12) and (13) hold (``theta' = v - s``);
the extracted text of (14) shows a minus, which contradicts (12).

The regressors come from :mod:`wbc.models.gierlak2021_regressor` (x, y, z axes); in the
coordinates above ``f_c = S f_xyz(S v, S v')`` with ``S = diag(1, 1, -1)``.

Measured quantities (never the plant's internals)
-------------------------------------------------
- ``q, q'`` [rad, rad/s] from the joint measurements, mapped to the paper's coordinates.
- ``c, c'`` from the paper's kinematics (A2)-(A3) at the measured ``q, q'``.
- ``F_en`` from the force/torque sensor (``wrench_in_tool`` rotated into world axes).
- ``F_en'`` [N/s]: a critically damped second-order state-variable filter of ``F_en`` (cut-off
  ``force_filter_hz``), discretised exactly (zero-order hold) at the control period.
- ``c_n''`` [m/s^2] (for ``delta''`` in ``v'``): the same filter on ``c_n'`` (cut-off
  ``acceleration_filter_hz``), as the paper's conclusion suggests.

Friction in the model
---------------------
(A9) acts on the paper's drive coordinates (``friction_coordinates: paper``). The plant of
``robots/gierlak3dof.yaml`` applies its joint friction per Pinocchio joint (the elbow's relative
angle), so the Gierlak stacks set ``friction_coordinates: joints``: the same parameters
``p8..p13`` multiply the Pinocchio joint velocities, ``F = T^-T F_pin(q'_pin)``, and the
regressor's friction columns change accordingly. Coulomb terms use ``tanh(q' / v_s)``.

The estimates :math:`\hat p_\tau` (A28), :math:`\hat p_n` (A29) live in this task; without an
updater they stay at their initial values (fixed compensation); the ``parameter_adaptation``
updater integrates (38)-(39).
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, field_validator

from wbc.errors import UnknownName
from wbc.models import gierlak2021 as gk
from wbc.models import gierlak2021_regressor as gr
from wbc.references import PoseReference, ScalarReference
from wbc.state import Snapshot
from wbc.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable
from wbc.timeseries import Column

_S = np.array([1.0, 1.0, -1.0])
"""Task axes from world axes: (x, y, -z) [-]."""


def _columns(names: tuple[str, ...], first: int, last: int) -> slice:
    """The consecutive columns of ``p_first..p_last`` in a parameter vector."""
    start = names.index(f"p{first}")
    stop = names.index(f"p{last}") + 1
    if names[start:stop] != tuple(f"p{i}" for i in range(first, last + 1)):
        raise AssertionError(f"p{first}..p{last} are not consecutive in {names}")
    return slice(start, stop)


_TAU_VISCOUS = _columns(gr.TAU_PARAMETER_NAMES, 8, 10)
_TAU_COULOMB = _columns(gr.TAU_PARAMETER_NAMES, 11, 13)
_N_VISCOUS = _columns(gr.N_PARAMETER_NAMES, 9, 10)
_N_COULOMB = _columns(gr.N_PARAMETER_NAMES, 12, 13)
_PART_KEYS = [f"{n}_{i}" for n in ("u_pd", "u_comp", "u_force", "u_robust") for i in (1, 2, 3)]
_TAU_KEYS = [f"p_hat_tau_{i + 1}" for i in range(len(gr.TAU_PARAMETER_NAMES))]
_N_KEYS = [f"p_hat_n_{i + 1}" for i in range(len(gr.N_PARAMETER_NAMES))]


class CooperativeForceParams(TaskParams):
    """Gains of Table A3 (defaults) and the measurement filters."""

    path: str = Field("path", description="pose reference of point D: c_tau_d = (x, y), w = z")
    force: str = Field("force", description="scalar reference F_end [N]")
    stiffness: float = Field(
        1.0e4, gt=0, description="K_e [N/m] of the predicted deformation delta_0 = F_end / K_e (7)"
    )
    w_delta: float = Field(
        1.0e4,
        ge=0,
        description="co-operation gain w_delta [N/m] (10)",
        json_schema_extra=tunable("N/m", 0.0, 2.0e4),
    )
    kd_tangential: list[float] = Field(
        [1.0, 1.0], min_length=2, max_length=2, description="K_Dtau1, K_Dtau2 [kg/s]"
    )
    kd_normal: float = Field(0.002, gt=0, description="K_Dn [s]")
    lambda_tangential: list[float] = Field(
        [3.0, 3.0], min_length=2, max_length=2, description="Lambda_tau1, Lambda_tau2 [1/s]"
    )
    lambda_normal: float = Field(3.5, gt=0, description="Lambda_n [1/s]")
    robust_tangential: float = Field(1.0e-4, ge=0, description="K_tau [N] of (34)")
    robust_normal: float = Field(1.0e-5, ge=0, description="K_n [N] of (35)")
    robust_width_tangential: float = Field(
        1.0e-4, gt=0, description="epsilon_tau [m/s]: width of the smoothed signum (Remark 1)"
    )
    robust_width_normal: float = Field(
        0.05, gt=0, description="epsilon_n [N/s]: width of tanh(s_n / epsilon_n) (Remark 1)"
    )
    coulomb_smoothing: float = Field(
        0.01, ge=0, description="v_s [rad/s]: tanh(q'/v_s) for sign(q') in Y (0: sign)"
    )
    friction_coordinates: Literal["paper", "joints"] = Field(
        "paper",
        description="velocities the friction (A9) of the model acts on: the paper's drive "
        "coordinates (q3 absolute) or the Pinocchio joints (q3 relative, as the plant's friction)",
    )
    force_filter_hz: float = Field(
        20.0, gt=0, description="cut-off of the differentiator giving F_en' [Hz]"
    )
    acceleration_filter_hz: float = Field(
        20.0, gt=0, description="cut-off of the differentiator giving c_n'' [Hz]"
    )
    estimate_scale: float = Field(
        1.0, ge=0, description="p_hat(0) = scale x Table A1's p1..p13 [-] (0: start from zero)"
    )
    estimate_stiffness: float | None = Field(
        None,
        gt=0,
        description="K_e guess [N/m] for the P_e entries of p_hat(0); None: they start at 0 "
        "(nothing known of the environment)",
    )

    @field_validator("kd_tangential", "lambda_tangential")
    @classmethod
    def _positive(cls, values: list[float]) -> list[float]:
        if min(values) <= 0.0:
            raise ValueError(f"gains must be > 0, got {values}")
        return values


def _inverse3(a: np.ndarray) -> list[list[float]]:
    """Inverse of a 3x3 matrix by cofactors (no LAPACK call for one small matrix)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
    c00, c01, c02 = a11 * a22 - a12 * a21, a12 * a20 - a10 * a22, a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    if det == 0.0:
        raise np.linalg.LinAlgError("singular configuration: the Jacobian (A3) is not invertible")
    k = 1.0 / det
    return [
        [c00 * k, (a02 * a21 - a01 * a22) * k, (a01 * a12 - a02 * a11) * k],
        [c01 * k, (a00 * a22 - a02 * a20) * k, (a02 * a10 - a00 * a12) * k],
        [c02 * k, (a01 * a20 - a00 * a21) * k, (a00 * a11 - a01 * a10) * k],
    ]


class StateVariableDifferentiator:
    r"""Critically damped second-order filter giving a smoothed signal and its derivative.

    .. math::  \ddot y = \omega^2 (u - y) - 2\omega\dot y, \qquad \omega = 2\pi f_c,

    discretised exactly for ``u`` held over each period (zero-order hold). Its outputs lag the
    input by about ``2 / omega`` [s] at low frequencies.

    Args:
        cutoff_hz: f_c [Hz].
        dt: sample period [s].
    """

    def __init__(self, cutoff_hz: float, dt: float):
        w = 2.0 * math.pi * cutoff_hz
        e = math.exp(-w * dt)
        # exp(A dt) of A = [[0, 1], [-w^2, -2w]] (a double eigenvalue -w) and the input column.
        self._ad = np.array([[(1.0 + w * dt) * e, dt * e], [-w * w * dt * e, (1.0 - w * dt) * e]])
        self._bd = np.array([1.0 - (1.0 + w * dt) * e, w * w * dt * e])
        self._x = np.zeros(2)
        self._started = False

    def reset(self) -> None:
        """Forget the state; the next input initialises it at rest."""
        self._x[:] = 0.0
        self._started = False

    def step(self, u: float) -> tuple[float, float]:
        """Feed one sample; returns ``(y, y')`` [unit of u, unit/s] after it."""
        if not self._started:
            self._x[:] = (u, 0.0)
            self._started = True
        else:
            self._x = self._ad @ self._x + self._bd * u
        return float(self._x[0]), float(self._x[1])


class CooperativeSignals:
    """The quantities of one tick (all in task coordinates ``(x, y, -z)``).

    Attributes:
        q, qd: paper coordinates [rad, rad/s].
        c, c_dot: point D [m, m/s].
        force: measured pressing force F_en [N]; force_dot: F_en' [N/s].
        force_ref: (F_end, F_end', F_end'') [N, N/s, N/s^2].
        lam: Lambda, measured force on the robot [N].
        e_tau, e_tau_dot: tangential errors (5) [m, m/s].
        delta, delta_dot, delta_ddot: (7) and its rates [m, m/s, m/s^2].
        s: filtered errors (9)-(10) [m/s, m/s, N/s].
        v, v_dot: (14) and its rate [m/s, m/s, N/s; m/s^2, m/s^2, N/s^2].
        y_tau, y_n: regressors (23)-(24) in these coordinates, 2 x 19 and 1 x 13.
        jacobian: dc/dq (paper coordinates) [m/rad].
    """

    __slots__ = (
        "c",
        "c_dot",
        "delta",
        "delta_ddot",
        "delta_dot",
        "e_tau",
        "e_tau_dot",
        "force",
        "force_dot",
        "force_ref",
        "jacobian",
        "lam",
        "q",
        "qd",
        "s",
        "v",
        "v_dot",
        "y_n",
        "y_tau",
    )  # fmt: skip


@TASKS.register("cooperative_force")
class CooperativeForce(Task):
    """Gierlak's cooperative position/force law (17) on the 3-DOF arm, torque formulation.

    Errors (logged): tangential position errors [m] and the normal combination
    ``F~_en - w_delta delta`` [N].
    """

    Params = CooperativeForceParams
    error_unit = "m, m, N"
    tracked_position_axes: ClassVar[list[str]] = ["x", "y"]  # the tangential directions
    check_robot = "gierlak3dof"
    check_formulation = "torque"

    def __init__(self, params: CooperativeForceParams, ctx: TaskContext):
        super().__init__(params, ctx)
        if ctx.formulation.name != "torque":
            raise ValueError("cooperative_force needs the torque formulation (stack formulation)")
        if ctx.robot.nv != 3:
            raise ValueError(
                f"cooperative_force is written for Gierlak's 3-DOF arm (robot gierlak3dof); "
                f"robot {ctx.robot.name!r} has {ctx.robot.nv} joints"
            )
        self.path = self._reference(ctx, params.path, PoseReference, "pose")
        self.force = self._reference(ctx, params.force, ScalarReference, "scalar (force)")
        self.model = gk.TABLE_A1  # known geometry and gravity; its p_i are not used by the law
        self.T = gk.paper_from_pin_matrix()
        self._T_inv = np.linalg.inv(self.T)
        self._eye = np.eye(3)
        self._regressors = gr.RegressorEvaluator(self.model, params.coulomb_smoothing)
        self.row_names = ["tau1", "tau2", "tau3"]
        self.error = np.zeros(3)
        self.kd = np.array([*params.kd_tangential, params.kd_normal])
        self.lam_tau = np.array(params.lambda_tangential)
        dt = ctx.dt
        self._force_filter = StateVariableDifferentiator(params.force_filter_hz, dt)
        self._accel_filter = StateVariableDifferentiator(params.acceleration_filter_hz, dt)
        self.p_hat_tau0, self.p_hat_n0 = self.initial_estimates(params)
        self.p_hat_tau = self.p_hat_tau0.copy()
        self.p_hat_n = self.p_hat_n0.copy()
        self._signals: CooperativeSignals | None = None
        self._signals_of: Snapshot | None = None
        self.u_pd = np.zeros(3)
        self.u_comp = np.zeros(3)
        self.u_force = np.zeros(3)
        self.u_robust = np.zeros(3)
        self.torque = np.zeros(3)

    @staticmethod
    def _reference(ctx: TaskContext, name: str, kind: type, what: str):
        if name not in ctx.references:
            raise UnknownName(f"{what} reference", name, ctx.references)
        ref = ctx.references[name]
        if not isinstance(ref, kind):
            raise ValueError(f"reference {name!r} is not a {what} reference")
        return ref

    @staticmethod
    def initial_estimates(params: CooperativeForceParams) -> tuple[np.ndarray, np.ndarray]:
        """``p_hat(0)``: Table A1 scaled, P_e entries from a stiffness guess (or 0), (A28)-(A29).

        Returns:
            ``(p_hat_tau (19,), p_hat_n (13,))`` in the units of each entry.
        """
        base = gk.TABLE_A1
        stiffness = params.estimate_stiffness
        guess = gk.GierlakParameters(
            **{f"p{i}": params.estimate_scale * getattr(base, f"p{i}") for i in range(1, 14)},
            k_e=math.inf if stiffness is None else stiffness,  # P_e = 1 / K_e = 0 if unknown
        )
        return gr.parameters_tau(guess), gr.parameters_n(guess)

    def reset(self) -> None:
        """Filters at rest, estimates back to p_hat(0)."""
        self._force_filter.reset()
        self._accel_filter.reset()
        self.p_hat_tau[:] = self.p_hat_tau0
        self.p_hat_n[:] = self.p_hat_n0
        self._signals = None
        self._signals_of = None

    # -- measurements and errors --------------------------------------------------------
    def signals(self, snap: Snapshot) -> CooperativeSignals:
        """Errors, filtered errors and regressors of this snapshot (computed once per tick).

        The updater calls this before :meth:`compute`; the filters advance once per snapshot.
        """
        if self._signals_of is snap and self._signals is not None:
            return self._signals
        p = self.params
        sg = CooperativeSignals()
        q_pin, v_pin = snap.q, snap.v
        q = np.array([q_pin[0], q_pin[1], q_pin[1] + q_pin[2]])  # q = T q_pin
        qd = np.array([v_pin[0], v_pin[1], v_pin[1] + v_pin[2]])
        c, J = self._kinematics(q)  # (A2)-(A3), task axes
        c_dot = J @ qd
        force_world = snap.rotation_tool_to_world @ snap.wrench_in_tool[:3]
        lam = _S * force_world  # (2): force on the robot at D
        f_en = -float(lam[2])
        _, f_en_dot = self._force_filter.step(f_en)
        _, c_n_ddot = self._accel_filter.step(float(c_dot[2]))
        ref, ref_d, ref_dd = self.path.evaluate(snap.t)
        f_end, f_end_d, f_end_dd = self.force.evaluate(snap.t)
        e_tau = ref[:2] - c[:2]  # (5)
        e_tau_dot = ref_d[:2] - c_dot[:2]
        e_tau_ddot_ref = ref_dd[:2]
        k_e = p.stiffness
        delta = c[2] + ref[2] - f_end / k_e  # (7): c_n_nom = -w in these axes
        delta_dot = c_dot[2] + ref_d[2] - f_end_d / k_e
        delta_ddot = c_n_ddot + ref_dd[2] - f_end_dd / k_e
        e_f = f_end - f_en  # (6)
        e_f_dot = f_end_d - f_en_dot
        w, lam_n = p.w_delta, p.lambda_normal
        s = np.empty(3)
        s[:2] = e_tau_dot + self.lam_tau * e_tau  # (9)
        s[2] = e_f_dot - w * delta_dot + lam_n * (e_f - w * delta)  # (10)
        v = np.empty(3)
        v[:2] = ref_d[:2] + self.lam_tau * e_tau  # (14), tangential
        v[2] = f_end_d - w * delta_dot + lam_n * (e_f - w * delta)  # (14), normal
        v_dot = np.empty(3)
        v_dot[:2] = e_tau_ddot_ref + self.lam_tau * e_tau_dot
        v_dot[2] = f_end_dd - w * delta_ddot + lam_n * (e_f_dot - w * delta_dot)
        y_tau, y_n = self._regressors(q, qd, _S * v, _S * v_dot)
        y_n = -y_n  # f_c = S f_xyz: the normal row changes sign
        if p.friction_coordinates == "joints":
            self._joint_friction_columns(J, v_pin, y_tau, y_n)
        sg.q, sg.qd, sg.c, sg.c_dot, sg.jacobian = q, qd, c, c_dot, J
        sg.force, sg.force_dot, sg.force_ref, sg.lam = (
            f_en,
            f_en_dot,
            (f_end, f_end_d, f_end_dd),
            lam,
        )
        sg.e_tau, sg.e_tau_dot = e_tau, e_tau_dot
        sg.delta, sg.delta_dot, sg.delta_ddot = delta, delta_dot, delta_ddot
        sg.s, sg.v, sg.v_dot = s, v, v_dot
        sg.y_tau, sg.y_n = y_tau, y_n
        self._signals, self._signals_of = sg, snap
        return sg

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Point D and its Jacobian in task axes, (A2)-(A3) with rows (x, y, -z) [m, m/rad]."""
        m = self.model
        s1, c1 = math.sin(q[0]), math.cos(q[0])
        s2, c2 = math.sin(q[1]), math.cos(q[1])
        s3, c3 = math.sin(q[2]), math.cos(q[2])
        reach = m.l1 + m.l2 * c2 + m.l3 * c3
        c = np.array([reach * c1, reach * s1, -(m.d1 + m.l2 * s2 + m.l3 * s3 - m.d5)])
        a2, a3 = m.l2 * s2, m.l3 * s3
        J = np.array(
            [
                [-reach * s1, -a2 * c1, -a3 * c1],
                [reach * c1, -a2 * s1, -a3 * s1],
                [0.0, -m.l2 * c2, -m.l3 * c3],
            ]
        )
        return c, J

    def _joint_friction_columns(
        self, J: np.ndarray, v_pin: np.ndarray, y_tau: np.ndarray, y_n: np.ndarray
    ) -> None:
        """Replace the friction columns of Y by friction acting on the Pinocchio joints.

        With ``F_pin = diag(p8..p10) v_pin + diag(p11..p13) tanh(v_pin / v_s)`` the paper-frame
        torque is ``T^-T F_pin`` and its task-space force ``J^-T T^-T F_pin`` ((A1)'s ``B``), so
        the columns of ``p8..p13`` become ``J^-T T^-T e_i v_pin_i`` and ``... tanh(...)``.
        """
        vs = self.params.coulomb_smoothing
        switch = [math.tanh(x / vs) if vs > 0.0 else math.copysign(x != 0.0, x) for x in v_pin]
        j_inv = _inverse3(J)
        # rows of T^-1 J^-1 with T^-1 = [[1, 0, 0], [0, 1, 0], [0, -1, 1]]; its transpose is
        # J^-T T^-T, whose column i maps drive i's torque to a task-space force
        m = [j_inv[0], j_inv[1], [a - b for a, b in zip(j_inv[2], j_inv[1], strict=True)]]
        viscous = np.array([[m[i][r] * v_pin[i] for i in range(3)] for r in range(3)])
        coulomb = np.array([[m[i][r] * switch[i] for i in range(3)] for r in range(3)])
        y_tau[:, _TAU_VISCOUS] = viscous[:2]  # [N per N m s/rad]
        y_tau[:, _TAU_COULOMB] = coulomb[:2]  # [N per N m]
        y_n[0, _N_VISCOUS] = viscous[2, 1:]
        y_n[0, _N_COULOMB] = coulomb[2, 1:]

    # -- the law ------------------------------------------------------------------------
    def compute(self, snap: Snapshot) -> None:
        """(17) realised as joint torques: rows ``tau = T^T J^T U``."""
        p = self.params
        sg = self.signals(snap)
        s = sg.s
        self.u_pd = self.kd * s  # K_D s, (18)-(20)
        self.u_comp = np.concatenate([sg.y_tau @ self.p_hat_tau, sg.y_n @ self.p_hat_n])  # (25)
        self.u_force = -sg.lam  # -Lambda
        r = np.empty(3)
        norm = math.sqrt(s[0] ** 2 + s[1] ** 2 + p.robust_width_tangential**2)
        r[:2] = -p.robust_tangential * s[:2] / norm  # (34), smoothed
        r[2] = -p.robust_normal * math.tanh(s[2] / p.robust_width_normal)  # (35), Remark 1
        self.u_robust = -r
        U = self.u_pd + self.u_comp + self.u_force + self.u_robust  # (17)
        u = sg.jacobian.T @ U  # (A1): U = J^-T u
        self.torque = self.T.T @ u  # drive torques -> Pinocchio joint torques
        self.A[:, self.ctx.formulation.tau] = self._eye
        self.b[:] = self.torque
        self.error[:2] = sg.e_tau
        self.error[2] = (sg.force_ref[0] - sg.force) - p.w_delta * sg.delta

    @property
    def desired_normal_force(self) -> float | None:
        """``F_end`` [N] of the last tick (None before the first)."""
        return None if self._signals is None else float(self._signals.force_ref[0])

    def columns(self) -> list[Column]:
        """Columns of Fig. 9-13: errors, s, the parts of U and the estimates."""
        cols = [
            Column("c_tau_1", "m", "point D, tangential coordinate 1 (x)"),
            Column("c_tau_2", "m", "point D, tangential coordinate 2 (y)"),
            Column("z_d", "m", "height of point D, z_D"),
            Column("e_tau_1", "m", "tangential error 1 (5)"),
            Column("e_tau_2", "m", "tangential error 2 (5)"),
            Column("force_en", "N", "measured normal force F_en"),
            Column("force_en_dot", "N/s", "its rate, filtered"),
            Column("force_end", "N", "desired normal force F_end (A18)"),
            Column("delta", "m", "deformation error delta (7)"),
            Column("delta_dot", "m/s", "its rate"),
            Column("s_tau_1", "m/s", "filtered tangential error (9)"),
            Column("s_tau_2", "m/s", "filtered tangential error (9)"),
            Column("s_n", "N/s", "filtered normal error (10)"),
        ]
        meaning = {
            "u_pd": "K_D s of (17)",
            "u_comp": "compensation f_hat = Y p_hat of (17)",
            "u_force": "-Lambda of (17)",
            "u_robust": "-r, the robust term (34)-(35)",
        }
        cols += [Column(k, "N", meaning[k.rsplit("_", 1)[0]]) for k in _PART_KEYS]
        cols += [Column(k, "(A28)", "estimate p_hat_tau (units of (A28))") for k in _TAU_KEYS]
        cols += [Column(k, "(A29)", "estimate p_hat_n (units of (A29))") for k in _N_KEYS]
        return cols

    def write_columns(self, row: np.ndarray) -> None:
        """The signals of the last tick, the parts of U and the estimates."""
        sg = self._signals
        if sg is None:
            return
        row[0:13] = (
            sg.c[0],
            sg.c[1],
            -sg.c[2],
            sg.e_tau[0],
            sg.e_tau[1],
            sg.force,
            sg.force_dot,
            sg.force_ref[0],
            sg.delta,
            sg.delta_dot,
            sg.s[0],
            sg.s[1],
            sg.s[2],
        )
        row[13:25] = np.concatenate([self.u_pd, self.u_comp, self.u_force, self.u_robust])
        n_tau = len(_TAU_KEYS)
        row[25 : 25 + n_tau] = self.p_hat_tau
        row[25 + n_tau :] = self.p_hat_n
