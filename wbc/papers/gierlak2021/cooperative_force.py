r"""Cooperative position/force control with adaptive compensation (Gierlak 2021, (5)-(39)).

The law of Gierlak's Section 4 for the 3-DOF arm of :mod:`wbc.papers.gierlak2021.model`, in the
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
:math:`r_n = -K_n \tanh(s_n / \epsilon_n)` (34)-(35) smoothed as Remark 1 suggests (widths of 0
give the signum the proof uses: :math:`s_\tau / \|s_\tau\|` and :math:`\mathrm{sign}(s_n)`,
0 at 0, in the compiled law). The sign of
the :math:`\Lambda` term of (14) is the one that makes (12) and (13) hold (``theta' = v - s``);
the extracted text of (14) shows a minus, which contradicts (12).

The regressors come from :mod:`wbc.papers.gierlak2021.regressor` (x, y, z axes); in the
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

The per-tick numerics (measurements, errors, filters, kinematics, the regressors, the friction
columns, the rows and the step of (38)-(39)) are compiled (``wbc._core.CooperativeForceCore``,
src/gierlak_tasks.cpp); the signals, the estimates and the parts of ``U`` are NumPy views of its
arrays, and the references are evaluated here. The compiled regressors are (A1)-(A10) written
out; :mod:`wbc.papers.gierlak2021.regressor` derives the same ones symbolically (the tests
compare the two).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from wbc._core import CooperativeForceCore, StateVariableFilterCore
from wbc.control.references import PoseReference, ScalarReference
from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams, tunable
from wbc.core.errors import UnknownName
from wbc.core.timeseries import Column
from wbc.model.state import Snapshot
from wbc.papers.gierlak2021 import model as gk
from wbc.papers.gierlak2021 import regressor as gr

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
        1.0e-4,
        ge=0,
        description="epsilon_tau [m/s]: width of the smoothed signum (Remark 1; 0: the signum "
        "s_tau / ||s_tau|| of (34) as written)",
    )
    robust_width_normal: float = Field(
        0.05,
        ge=0,
        description="epsilon_n [N/s]: width of tanh(s_n / epsilon_n) (Remark 1; 0: sign(s_n) "
        "of (35) as written)",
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
        self._filter = StateVariableFilterCore(cutoff_hz, dt)

    def reset(self) -> None:
        """Forget the state; the next input initialises it at rest."""
        self._filter.reset()

    def step(self, u: float) -> tuple[float, float]:
        """Feed one sample; returns ``(y, y')`` [unit of u, unit/s] after it."""
        return self._filter.step(u)


class CooperativeSignals:
    """The quantities of the last tick (all in task coordinates ``(x, y, -z)``).

    The arrays are views of the compiled task's, overwritten by the next tick.

    Attributes:
        q, qd: paper coordinates [rad, rad/s].
        c, c_dot: point D [m, m/s].
        lam: Lambda, measured force on the robot [N].
        e_tau, e_tau_dot: tangential errors (5) [m, m/s].
        s: filtered errors (9)-(10) [m/s, m/s, N/s].
        v, v_dot: (14) and its rate [m/s, m/s, N/s; m/s^2, m/s^2, N/s^2].
        y_tau, y_n: regressors (23)-(24) in these coordinates, 2 x 19 and 1 x 13.
        jacobian: dc/dq (paper coordinates) [m/rad].
    """

    def __init__(self, core: CooperativeForceCore):
        self.core = core
        self.q, self.qd, self.c, self.c_dot = core.q, core.qd, core.c, core.c_dot
        self.jacobian, self.lam, self.s = core.jacobian, core.lam, core.s
        self.e_tau, self.e_tau_dot = core.e_tau, core.e_tau_dot
        self.v, self.v_dot = core.v, core.v_dot
        self.y_tau = core.y_tau.T  # the compiled array holds Y_tau column-major
        self.y_n = core.y_n.reshape(1, -1)

    @property
    def force(self) -> float:
        """Measured pressing force F_en [N]."""
        return float(self.core.force[0])

    @property
    def force_dot(self) -> float:
        """F_en' [N/s], filtered."""
        return float(self.core.force[1])

    @property
    def force_ref(self) -> tuple[float, float, float]:
        """(F_end, F_end', F_end'') [N, N/s, N/s^2]."""
        f = self.core.force_ref
        return float(f[0]), float(f[1]), float(f[2])

    @property
    def delta(self) -> float:
        """Deformation error (7) [m]."""
        return float(self.core.delta[0])

    @property
    def delta_dot(self) -> float:
        """Its rate [m/s]."""
        return float(self.core.delta[1])

    @property
    def delta_ddot(self) -> float:
        """Its second rate [m/s^2]."""
        return float(self.core.delta[2])


@TASKS.register("cooperative_force")
class CooperativeForce(Task):
    """Gierlak's cooperative position/force law (17) on the 3-DOF arm, torque formulation.

    Errors (logged): tangential position errors [m] and the normal combination
    ``F~_en - w_delta delta`` [N].
    """

    Params = CooperativeForceParams
    error_unit = "m, m, N"
    tracked_position_axes = ("x", "y")  # the tangential directions
    params: CooperativeForceParams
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
        self.row_names = ["tau1", "tau2", "tau3"]
        m = self.model
        p_hat_tau0, p_hat_n0 = self.initial_estimates(params)
        self.core = CooperativeForceCore(
            geometry=[m.d1, m.l1, m.l2, m.l3, m.d5, m.gravity],
            stiffness=params.stiffness,
            lambda_tangential=params.lambda_tangential,
            lambda_normal=params.lambda_normal,
            kd=[*params.kd_tangential, params.kd_normal],
            robust=[
                params.robust_tangential,
                params.robust_normal,
                params.robust_width_tangential,
                params.robust_width_normal,
            ],
            coulomb_smoothing=params.coulomb_smoothing,
            joint_friction=params.friction_coordinates == "joints",
            dt=ctx.dt,
            force_filter_hz=params.force_filter_hz,
            acceleration_filter_hz=params.acceleration_filter_hz,
            p_hat_tau0=p_hat_tau0,
            p_hat_n0=p_hat_n0,
        )
        core = self.core
        self.error = core.error
        self.p_hat_tau0, self.p_hat_n0 = core.p_hat_tau0, core.p_hat_n0
        self.p_hat_tau, self.p_hat_n = core.p_hat_tau, core.p_hat_n  # (A28)-(A29), in place
        self.u_pd, self.u_comp, self.u_force = core.u_pd, core.u_comp, core.u_force
        self.u_robust, self.torque = core.u_robust, core.torque
        self._sg = CooperativeSignals(core)
        self._signals: CooperativeSignals | None = None
        self._signals_of: Snapshot | None = None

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
        self.core.reset()
        self._signals = None
        self._signals_of = None

    # -- measurements and errors --------------------------------------------------------
    def signals(self, snap: Snapshot) -> CooperativeSignals:
        """Errors, filtered errors and regressors of this snapshot (computed once per tick).

        The updater calls this before :meth:`compute`; the filters advance once per snapshot.
        """
        if self._signals_of is snap and self._signals is not None:
            return self._signals
        ref, ref_d, ref_dd = self.path.evaluate(snap.t)
        f_end, f_end_d, f_end_dd = self.force.evaluate(snap.t)
        try:
            self.core.measure(
                snap.q,
                snap.v,
                snap.rotation_tool_to_world,
                snap.wrench_in_tool,
                ref,
                ref_d,
                ref_dd,
                f_end,
                f_end_d,
                f_end_dd,
                self.params.w_delta,
            )  # signals of the tick, regressors in task axes
        except ValueError as err:
            raise np.linalg.LinAlgError(str(err).split(": ", 1)[1]) from None
        self._signals, self._signals_of = self._sg, snap
        return self._sg

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Point D and its Jacobian in task axes, (A2)-(A3) with rows (x, y, -z) [m, m/rad]."""
        return self.core.kinematics(np.asarray(q, dtype=float))

    # -- the law ------------------------------------------------------------------------
    def compute(self, snap: Snapshot) -> None:
        """(17) realised as joint torques: rows ``tau = T^T J^T U``."""
        self.signals(snap)
        self.core.compute(self.params.w_delta, self.A[:, self.ctx.formulation.tau], self.b)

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
