r"""The 3-DOF test arm of Gierlak (2021): Table A1, its paper-form dynamics and a Pinocchio model.

Reference: P. Gierlak, "Adaptive Position/Force Control of a Robotic Manipulator in Contact with a
Flexible and Uncertain Environment", *Robotics* 10(1):32, 2021, Appendix A.

Two coordinate systems
----------------------
**Paper coordinates** ``q = (q1, q2, q3)`` [rad], used by (A2)-(A13): ``q1`` turns the arm about
the vertical base axis, ``q2`` is the elevation of link 2 above the horizontal plane, and ``q3`` is
the *absolute* elevation of link 3 (its drive sits in the base and reaches the elbow through a drive
train, so the drive's angle is measured against the base, not against link 2).

**Pinocchio coordinates** ``q_pin`` [rad] of :func:`build_model`: a serial chain of three revolute
joints, ``joint1`` about the base's Z, ``joint2`` and ``joint3`` about the horizontal pitch axis,
``joint3`` relative to link 2. Both are zero with the arm stretched horizontally along base X, and

.. math::

    q = T q_{pin} + q_0,\qquad \dot q = T \dot q_{pin},\qquad
    \tau_{pin} = T^T \tau,\qquad
    T = \begin{bmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 \\ 0 & 1 & 1 \end{bmatrix},\quad q_0 = 0,

so that power is the same in both (``tau_pin . qd_pin = tau . qd``). Joint-space matrices map as
``M = T^{-T} M_pin T^{-1}`` (likewise ``C``) and Jacobians as ``J = J_pin T^{-1}``.

The equivalent, lowered arm
---------------------------
In the paper the tool ``CD`` (length ``d5``) hangs vertically from the end ``C`` of link 3 and keeps
that orientation whatever the arm does (its drives are in the base too). A kinematic tree with three
revolute joints cannot carry such a body, and with the tool on link 3 point ``D`` would swing with
the link. The model therefore uses the exactly equivalent arm whose links 2 and 3 are translated by
``-d5`` along the base's vertical axis: the shoulder sits at height ``d1 - d5`` and ``D`` is the
end of link 3. Because that translation is constant in the frame of link 1 and parallel to its
rotation axis, every point of links 2 and 3 keeps its velocity, so kinetic energy, (A2)-(A3) and
(A4)-(A10) are unchanged; potential energy changes by a constant only.

The end-effector mass ``m_D`` of (A13) is a ball of radius :data:`TIP_RADIUS` centred on ``D``
(frame ``tip``); frame ``flange`` marks the end of link 3, at the same point.

Inertial parameters
-------------------
Table A1 gives only the base parameters ``p1..p7``; :func:`fit_inertial_parameters` finds link
masses, centres of mass and inertia tensors that are physically consistent and reproduce them
(:func:`fit_report` gives the relative deviation of each ``p_i``). Friction (A9) acts on the paper
coordinates; in Pinocchio coordinates it is ``T^T F(T qd_pin)``, which couples joints 2 and 3, so it
is not written into the URDF (its per-joint ``<dynamics>`` cannot express it).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

TIP_RADIUS = 0.005
"""Radius of the ball tip centred on point D [m] (enters only through the ball's own inertia)."""

JOINT_POSITION_LIMIT = np.pi
"""Position limit of each Pinocchio joint, symmetric [rad]."""

JOINT_VELOCITY_LIMIT = 3.0
"""Velocity limit of each Pinocchio joint [rad/s]."""

JOINT_EFFORT_LIMIT = 100.0
"""Effort limit of each Pinocchio joint [N m]."""

JOINT_NAMES = ("joint1", "joint2", "joint3")
"""Names of the Pinocchio joints, base to tip."""


@dataclass(frozen=True)
class GierlakParameters:
    """Robot and environment parameters of Table A1 (defaults are the paper's values).

    The base parameters ``p1..p13`` are defined in (A13) from the link masses ``m_i``, the
    end-effector mass ``m_D``, the distances ``l_ci`` of the centres of mass from the previous
    joint, the central moments of inertia ``I_i`` and the joint friction coefficients. Table A1's
    formula for ``p6`` has a typo: its ``l2^2 m2`` reads ``l2^2 m3`` (derivation of ``M22``).

    Attributes:
        d1: height of the shoulder axis above the base, ``O0 E`` [m].
        l1: horizontal offset of the shoulder axis from the base axis, ``E A`` [m].
        l2: length of link 2, ``A B`` [m].
        l3: length of link 3, ``B C`` [m].
        d5: length of the vertical tool, ``C D`` [m].
        p1: ``l_c2 m2 + l2 m3 + l2 m_D`` [kg m].
        p2: ``l_c3 m3 + l3 m_D`` [kg m].
        p3: ``l_c2^2 m2 + l2^2 m3 + l2^2 m_D - I2xx + I2yy`` [kg m^2].
        p4: ``l_c3^2 m3 + l3^2 m_D - I3xx + I3yy`` [kg m^2].
        p5: constant part of ``M11``, see (A13) [kg m^2].
        p6: ``l_c2^2 m2 + l2^2 m3 + l2^2 m_D + I2zz`` [kg m^2].
        p7: ``l_c3^2 m3 + l3^2 m_D + I3zz`` [kg m^2].
        p8: viscous friction of joint 1, ``F_v1`` [N m s/rad].
        p9: viscous friction of joint 2, ``F_v2`` [N m s/rad].
        p10: viscous friction of joint 3, ``F_v3`` [N m s/rad].
        p11: Coulomb friction torque of joint 1, ``F_c1`` [N m].
        p12: Coulomb friction torque of joint 2, ``F_c2`` [N m].
        p13: Coulomb friction torque of joint 3, ``F_c3`` [N m].
        k_e: environment stiffness ``K_e`` [N/m].
        mu: coefficient of dry friction between tool and surface [-].
        gravity: gravitational acceleration, along -Z of the base [m/s^2] (not in Table A1).
    """

    d1: float = 0.35
    l1: float = 0.026
    l2: float = 0.22
    l3: float = 0.22
    d5: float = 0.16
    p1: float = 0.390
    p2: float = 0.108
    p3: float = 0.678
    p4: float = 0.384
    p5: float = 0.684
    p6: float = 0.678
    p7: float = 0.390
    p8: float = 31.65
    p9: float = 31.39
    p10: float = 31.41
    p11: float = 1.170
    p12: float = 1.092
    p13: float = 1.098
    k_e: float = 10000.0
    mu: float = 0.04
    gravity: float = 9.81

    @property
    def base_parameters(self) -> np.ndarray:
        """``(p1, ..., p13)`` in the units listed above."""
        return np.array([getattr(self, f"p{i}") for i in range(1, 14)])

    @property
    def compliance(self) -> float:
        """Environment compliance ``P_e = 1 / K_e`` [m/N], the lower-right block of E in (4)."""
        return 1.0 / self.k_e


TABLE_A1 = GierlakParameters()
"""The parameters of Table A1 (an immutable instance)."""


# --------------------------------------------------------------------------------------------
# Kinematics of point D, (A2)-(A3), paper coordinates
# --------------------------------------------------------------------------------------------


def tip_position(q: np.ndarray, params: GierlakParameters = TABLE_A1) -> np.ndarray:
    """Position of point D in the base frame, (A2).

    Args:
        q: paper coordinates (q1, q2, q3) [rad].
        params: geometry (d1, l1, l2, l3, d5) [m].

    Returns:
        ``(x_D, y_D, z_D)`` [m].
    """
    q1, q2, q3 = np.asarray(q, dtype=float)
    reach = params.l1 + params.l2 * np.cos(q2) + params.l3 * np.cos(q3)
    height = params.d1 + params.l2 * np.sin(q2) + params.l3 * np.sin(q3) - params.d5
    return np.array([reach * np.cos(q1), reach * np.sin(q1), height])


def tip_jacobian(q: np.ndarray, params: GierlakParameters = TABLE_A1) -> np.ndarray:
    """Analytic Jacobian of point D, ``dc/dq`` of (A2), as written in (A3).

    Args:
        q: paper coordinates [rad].
        params: geometry [m].

    Returns:
        3x3 matrix [m/rad], rows x, y, z of the base frame.
    """
    q1, q2, q3 = np.asarray(q, dtype=float)
    l1, l2, l3 = params.l1, params.l2, params.l3
    reach = l1 + l2 * np.cos(q2) + l3 * np.cos(q3)
    s1, c1 = np.sin(q1), np.cos(q1)
    return np.array(
        [
            [-reach * s1, -l2 * np.sin(q2) * c1, -l3 * np.sin(q3) * c1],
            [reach * c1, -l2 * np.sin(q2) * s1, -l3 * np.sin(q3) * s1],
            [0.0, l2 * np.cos(q2), l3 * np.cos(q3)],
        ]
    )


def tip_jacobian_dot(
    q: np.ndarray, qd: np.ndarray, params: GierlakParameters = TABLE_A1
) -> np.ndarray:
    """Time derivative of the Jacobian (A3) along the motion, needed by ``H`` in (A1).

    Args:
        q: paper coordinates [rad].
        qd: paper joint velocities [rad/s].
        params: geometry [m].

    Returns:
        3x3 matrix ``dJ/dt`` [m/(rad s)].
    """
    q1, q2, q3 = np.asarray(q, dtype=float)
    qd1, qd2, qd3 = np.asarray(qd, dtype=float)
    l1, l2, l3 = params.l1, params.l2, params.l3
    s1, c1 = np.sin(q1), np.cos(q1)
    s2, c2 = np.sin(q2), np.cos(q2)
    s3, c3 = np.sin(q3), np.cos(q3)
    reach = l1 + l2 * c2 + l3 * c3
    reach_dot = -l2 * s2 * qd2 - l3 * s3 * qd3
    return np.array(
        [
            [
                -reach_dot * s1 - reach * c1 * qd1,
                -l2 * (c2 * qd2 * c1 - s2 * s1 * qd1),
                -l3 * (c3 * qd3 * c1 - s3 * s1 * qd1),
            ],
            [
                reach_dot * c1 - reach * s1 * qd1,
                -l2 * (c2 * qd2 * s1 + s2 * c1 * qd1),
                -l3 * (c3 * qd3 * s1 + s3 * c1 * qd1),
            ],
            [0.0, -l2 * s2 * qd2, -l3 * s3 * qd3],
        ]
    )


# --------------------------------------------------------------------------------------------
# Joint-space dynamics (A4)-(A10), paper coordinates: M qdd + C qd + F + G = u
# --------------------------------------------------------------------------------------------


def mass_matrix(q: np.ndarray, params: GierlakParameters = TABLE_A1) -> np.ndarray:
    """Inertia matrix ``M(q)`` of (A4)-(A5).

    Args:
        q: paper coordinates [rad].
        params: base parameters p1..p7 and lengths l1, l2.

    Returns:
        3x3 symmetric matrix [kg m^2].
    """
    _, q2, q3 = np.asarray(q, dtype=float)
    p, l1, l2 = params, params.l1, params.l2
    m11 = (
        2.0 * p.p1 * l1 * np.cos(q2)
        + 2.0 * p.p2 * (l1 + l2 * np.cos(q2)) * np.cos(q3)
        + 0.5 * p.p3 * np.cos(2.0 * q2)
        + 0.5 * p.p4 * np.cos(2.0 * q3)
        + p.p5
    )
    m23 = p.p2 * l2 * np.cos(q3 - q2)
    return np.array([[m11, 0.0, 0.0], [0.0, p.p6, m23], [0.0, m23, p.p7]])


def coriolis_matrix(
    q: np.ndarray, qd: np.ndarray, params: GierlakParameters = TABLE_A1
) -> np.ndarray:
    """Matrix of Coriolis and centrifugal terms ``C(q, qd)`` of (A6)-(A8) (Christoffel form).

    Args:
        q: paper coordinates [rad].
        qd: paper joint velocities [rad/s].
        params: base parameters p1..p4 and lengths l1, l2.

    Returns:
        3x3 matrix [kg m^2/s]; ``C qd`` is in [N m].
    """
    _, q2, q3 = np.asarray(q, dtype=float)
    qd1, qd2, qd3 = np.asarray(qd, dtype=float)
    p, l1, l2 = params, params.l1, params.l2
    b = p.p1 * l1 * np.sin(q2) + p.p2 * l2 * np.sin(q2) * np.cos(q3) + 0.5 * p.p3 * np.sin(2 * q2)
    c = p.p2 * (l1 + l2 * np.cos(q2)) * np.sin(q3) + 0.5 * p.p4 * np.sin(2.0 * q3)
    k = p.p2 * l2 * np.sin(q3 - q2)
    return np.array(
        [
            [-b * qd2 - c * qd3, -b * qd1, -c * qd1],
            [b * qd1, 0.0, -k * qd3],
            [c * qd1, k * qd2, 0.0],
        ]
    )


def friction(
    qd: np.ndarray, params: GierlakParameters = TABLE_A1, smoothing: float = 0.0
) -> np.ndarray:
    """Joint friction ``F(qd)`` of (A9): viscous plus Coulomb, on the paper coordinates.

    Args:
        qd: paper joint velocities [rad/s].
        params: p8..p10 [N m s/rad] and p11..p13 [N m].
        smoothing: ``v_s`` [rad/s]; > 0 replaces ``sign(qd)`` by ``tanh(qd / v_s)`` (Remark 1's
            smooth signum, as a practical controller uses it); 0 is the paper's ``sign``.

    Returns:
        Friction torques [N m] (``sign(0) = 0``).
    """
    qd = np.asarray(qd, dtype=float)
    p = params
    viscous = np.array([p.p8, p.p9, p.p10])
    coulomb = np.array([p.p11, p.p12, p.p13])
    switch = np.tanh(qd / smoothing) if smoothing > 0.0 else np.sign(qd)
    return viscous * qd + coulomb * switch  # (A9)


def gravity(q: np.ndarray, params: GierlakParameters = TABLE_A1) -> np.ndarray:
    """Gravity torques ``G(q)`` of (A10).

    Args:
        q: paper coordinates [rad].
        params: p1, p2 [kg m] and the gravitational acceleration [m/s^2].

    Returns:
        Torques [N m].
    """
    _, q2, q3 = np.asarray(q, dtype=float)
    g = params.gravity
    return np.array([0.0, params.p1 * g * np.cos(q2), params.p2 * g * np.cos(q3)])


class TaskSpaceDynamics(NamedTuple):
    """The matrices of (1) for the task space ``c = (x_D, y_D, z_D)``, from (A1).

    Attributes:
        A: task-space inertia ``(J M^-1 J^T)^-1`` [kg].
        H: task-space Coriolis matrix ``J^-T C J^-1 - A J' J^-1`` [kg/s].
        B: task-space friction and gravity ``J^-T (F + G)`` [N].
    """

    A: np.ndarray
    H: np.ndarray
    B: np.ndarray


def task_space_dynamics(
    q: np.ndarray, qd: np.ndarray, params: GierlakParameters = TABLE_A1, smoothing: float = 0.0
) -> TaskSpaceDynamics:
    """Task-space matrices ``A, H, B`` of (A1) for point D (J square and invertible).

    Args:
        q: paper coordinates [rad] (away from singularities of (A3)).
        qd: paper joint velocities [rad/s].
        params: robot parameters.
        smoothing: Coulomb smoothing velocity of :func:`friction` [rad/s] (0: ``sign``).

    Returns:
        The matrices; with them (1) reads ``A c'' + H c' + B = U + Lambda`` for ``E theta = c``.
    """
    J = tip_jacobian(q, params)
    J_dot = tip_jacobian_dot(q, qd, params)
    J_inv = np.linalg.inv(J)
    A = J_inv.T @ mass_matrix(q, params) @ J_inv
    H = J_inv.T @ coriolis_matrix(q, qd, params) @ J_inv - A @ J_dot @ J_inv
    B = J_inv.T @ (friction(qd, params, smoothing) + gravity(q, params))
    return TaskSpaceDynamics(A, H, B)


# --------------------------------------------------------------------------------------------
# Maps between Pinocchio and paper coordinates
# --------------------------------------------------------------------------------------------

_T = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 1.0))
_Q_OFFSET = (0.0, 0.0, 0.0)


def paper_from_pin_matrix() -> np.ndarray:
    """The constant matrix ``T`` with ``q = T q_pin + q_0`` (see the module docstring) [-]."""
    return np.array(_T)


def joint_offsets() -> np.ndarray:
    """The offsets ``q_0`` of ``q = T q_pin + q_0`` [rad] (zero: both vanish arm stretched)."""
    return np.array(_Q_OFFSET)


def paper_from_pin_q(q_pin: np.ndarray) -> np.ndarray:
    """Paper coordinates ``q = T q_pin + q_0`` [rad] from Pinocchio ones [rad]."""
    return paper_from_pin_matrix() @ np.asarray(q_pin, dtype=float) + joint_offsets()


def pin_from_paper_q(q: np.ndarray) -> np.ndarray:
    """Pinocchio coordinates ``q_pin = T^-1 (q - q_0)`` [rad] from paper ones [rad]."""
    return np.linalg.solve(paper_from_pin_matrix(), np.asarray(q, dtype=float) - joint_offsets())


def paper_from_pin_v(v_pin: np.ndarray) -> np.ndarray:
    """Paper joint velocities ``qd = T v_pin`` [rad/s] (accelerations likewise, [rad/s^2])."""
    return paper_from_pin_matrix() @ np.asarray(v_pin, dtype=float)


def pin_from_paper_v(qd: np.ndarray) -> np.ndarray:
    """Pinocchio joint velocities ``v_pin = T^-1 qd`` [rad/s] (accelerations likewise)."""
    return np.linalg.solve(paper_from_pin_matrix(), np.asarray(qd, dtype=float))


def pin_from_paper_tau(tau: np.ndarray) -> np.ndarray:
    """Pinocchio joint torques ``tau_pin = T^T tau`` [N m] from the paper's drive torques [N m]."""
    return paper_from_pin_matrix().T @ np.asarray(tau, dtype=float)


def paper_from_pin_tau(tau_pin: np.ndarray) -> np.ndarray:
    """Paper drive torques ``tau = T^-T tau_pin`` [N m] from Pinocchio joint torques [N m]."""
    return np.linalg.solve(paper_from_pin_matrix().T, np.asarray(tau_pin, dtype=float))


def paper_from_pin_joint_matrix(matrix_pin: np.ndarray) -> np.ndarray:
    """A joint-space matrix mapping velocity to torque (M, C, damping) in paper coordinates.

    Args:
        matrix_pin: 3x3 matrix in Pinocchio coordinates, e.g. [kg m^2] for M.

    Returns:
        ``T^-T matrix_pin T^-1``, same unit.
    """
    T_inv = np.linalg.inv(paper_from_pin_matrix())
    return T_inv.T @ np.asarray(matrix_pin, dtype=float) @ T_inv


def paper_from_pin_jacobian(jacobian_pin: np.ndarray) -> np.ndarray:
    """A Jacobian w.r.t. Pinocchio velocities turned into one w.r.t. paper velocities.

    Args:
        jacobian_pin: k x 3 matrix, e.g. [m/rad] for a point's linear velocity.

    Returns:
        ``jacobian_pin T^-1``, same unit.
    """
    return np.asarray(jacobian_pin, dtype=float) @ np.linalg.inv(paper_from_pin_matrix())


# --------------------------------------------------------------------------------------------
# Inertial parameters: a physically consistent set reproducing p1..p7
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BodyInertial:
    """Mass, centre of mass and central inertia of one body, in its Pinocchio body frame.

    Link frames: X along the link (centre of mass at ``(l_ci, 0, 0)``), Z along the pitch axis
    (the paper's ``I_ixx, I_iyy, I_izz`` are these diagonal entries); link 1: Z vertical.

    Attributes:
        mass: [kg].
        com: centre of mass in the body frame [m].
        inertia: diagonal ``(Ixx, Iyy, Izz)`` of the inertia about the centre of mass [kg m^2]
            (the axes are principal).
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]

    def to_pinocchio(self) -> pin.Inertia:
        """The spatial inertia (mass [kg], lever [m], rotational inertia [kg m^2])."""
        return pin.Inertia(self.mass, np.array(self.com), np.diag(self.inertia))

    def is_physically_consistent(self, rtol: float = 1e-12) -> bool:
        """Mass > 0, inertia positive definite and satisfying the triangle inequalities.

        Args:
            rtol: tolerance on the triangle inequalities, relative to the trace [-].
        """
        ixx, iyy, izz = self.inertia
        slack = rtol * (ixx + iyy + izz)
        return (
            self.mass > 0.0
            and min(self.inertia) > 0.0
            and ixx + iyy >= izz - slack
            and iyy + izz >= ixx - slack
            and izz + ixx >= iyy - slack
        )


@dataclass(frozen=True)
class InertialParameters:
    """The inertial parameters of the Pinocchio model's bodies.

    Attributes:
        link1: the column turning about the base axis (only its vertical inertia matters).
        link2: link A-B.
        link3: link B-C (in the lowered model: B-D).
        tip: the end-effector mass ``m_D``, a solid ball centred on D.
    """

    link1: BodyInertial
    link2: BodyInertial
    link3: BodyInertial
    tip: BodyInertial


class InertialFit(NamedTuple):
    """Result of :func:`fit_inertial_parameters`.

    Attributes:
        inertial: the chosen inertial parameters.
        base_parameters: ``p1..p7`` they give [kg m, kg m, kg m^2 x 5].
        relative_deviation: ``(p_i(fit) - p_i) / p_i`` for i = 1..7 [-].
        exact: True if the table is reproduced to rounding.
        method: ``"completion"`` (closed form from nominal choices) or ``"least squares"``.
    """

    inertial: InertialParameters
    base_parameters: np.ndarray
    relative_deviation: np.ndarray
    exact: bool
    method: str


# Decision vector of the fit: masses [kg], centre-of-mass distances [m], central second moments
# of the mass distribution s = (int x^2, int y^2, int z^2) dm [kg m^2] of links 2 and 3 (so that
# Ixx = sy + sz, Iyy = sx + sz, Izz = sx + sy, and s >= 0 is exactly the triangle inequalities),
# and the vertical inertia of link 1 [kg m^2].
_FIT_NAMES = ("m2", "m3", "mD", "lc2", "lc3", "s2x", "s2y", "s2z", "s3x", "s3y", "s3z", "I1")
_MIN_MASS = 1e-3  # [kg]
_MIN_MOMENT = 1e-6  # [kg m^2] lower bound on sx, sz (keeps every inertia positive definite)
_LINK1_MASS = 3.0  # [kg] mass of the column; it does not enter the dynamics (CoM on its axis)
_NOMINAL_TIP_MASS = 0.2  # [kg] a small tool with a ball tip
_NOMINAL_WIDTH_MOMENT = 1e-4  # [kg m^2] int z^2 dm across a ~4 cm wide link of about 1 kg


def _base_parameters_from_vector(x, params: GierlakParameters):
    """``p1..p7`` of (A13) from the fit vector; plain arithmetic, so it also takes CasADi SX."""
    m2, m3, mD, lc2, lc3, s2x, s2y, s2z, s3x, s3y, s3z, I1 = (x[i] for i in range(12))
    l1, l2, l3 = params.l1, params.l2, params.l3
    i2xx, i2yy, i2zz = s2y + s2z, s2x + s2z, s2x + s2y
    i3xx, i3yy, i3zz = s3y + s3z, s3x + s3z, s3x + s3y
    j_ball = 0.4 * mD * TIP_RADIUS**2  # the ball turns with link 3: adds to M33 and to M11
    k2 = lc2**2 * m2 + l2**2 * (m3 + mD)
    k3 = lc3**2 * m3 + l3**2 * mD
    p1 = lc2 * m2 + l2 * (m3 + mD)
    p2 = lc3 * m3 + l3 * mD
    p3 = k2 - i2xx + i2yy
    p4 = k3 - i3xx + i3yy
    p5 = (
        0.5 * (i2xx + i2yy + i3xx + i3yy)
        + I1
        + (l1**2 + 0.5 * lc2**2) * m2
        + (l1**2 + 0.5 * l2**2 + 0.5 * lc3**2) * m3
        + (l1**2 + 0.5 * l2**2 + 0.5 * l3**2) * mD
        + j_ball
    )
    p6 = k2 + i2zz
    p7 = k3 + i3zz + j_ball
    return [p1, p2, p3, p4, p5, p6, p7]


def _fit_bounds(params: GierlakParameters) -> tuple[np.ndarray, np.ndarray]:
    lower = np.array(
        [_MIN_MASS] * 3
        + [0.05 * params.l2, 0.05 * params.l3]
        + [_MIN_MOMENT, 0.0, _MIN_MOMENT] * 2
        + [_MIN_MOMENT]
    )
    upper = np.array([np.inf] * 3 + [params.l2, params.l3] + [np.inf] * 7)
    return lower, upper


def _complete(free: dict[str, float], params: GierlakParameters) -> np.ndarray:
    """Solve (A13) for the remaining unknowns given mD, lc2, lc3, s2z, s3z (clipped to bounds).

    (A13) is triangular in this order: p2 -> m3, p1 -> m2, (p3, p6) -> (s2x, s2y),
    (p4, p7) -> (s3x, s3y), p5 -> I1.
    """
    lower, _ = _fit_bounds(params)
    lo = dict(zip(_FIT_NAMES, lower, strict=True))
    p, l2, l3 = params, params.l2, params.l3
    mD, lc2, lc3, s2z, s3z = (free[k] for k in ("mD", "lc2", "lc3", "s2z", "s3z"))
    j_ball = 0.4 * mD * TIP_RADIUS**2
    m3 = max((p.p2 - l3 * mD) / lc3, lo["m3"])
    m2 = max((p.p1 - l2 * (m3 + mD)) / lc2, lo["m2"])
    k2 = lc2**2 * m2 + l2**2 * (m3 + mD)
    s2y = max(0.5 * (p.p6 - p.p3), lo["s2y"])
    s2x = max(p.p6 - k2 - s2y, lo["s2x"])
    k3 = lc3**2 * m3 + l3**2 * mD
    s3y = max(0.5 * (p.p7 - j_ball - p.p4), lo["s3y"])
    s3x = max(p.p7 - j_ball - k3 - s3y, lo["s3x"])
    x = np.array([m2, m3, mD, lc2, lc3, s2x, s2y, s2z, s3x, s3y, s3z, 0.0])
    i1 = p.p5 - _base_parameters_from_vector(x, params)[4]
    x[11] = max(i1, lo["I1"])
    return x


def _least_squares(x_start: np.ndarray, params: GierlakParameters) -> np.ndarray:
    """Closest valid vector: min sum(((p_i(x) - p_i) / p_i)^2) within the bounds, from x_start.

    The problem is underdetermined; IPOPT's path from ``x_start`` (the clipped completion of the
    nominal choices) picks the solution, deterministically.
    """
    import casadi as ca  # only here: 0.15 s to import

    target = params.base_parameters[:7]
    scale = np.maximum(np.abs(x_start), 1e-3)
    y = ca.SX.sym("y", 12)
    x = y * scale
    p_fit = ca.vertcat(*_base_parameters_from_vector(x, params))
    residual = (p_fit - target) / np.abs(target)
    objective = ca.sumsqr(residual)
    options: dict[str, Any] = {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-14,
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.max_iter": 3000,
        "print_time": False,
    }
    solver = ca.nlpsol("gierlak_inertial_fit", "ipopt", {"x": y, "f": objective}, options)
    lower, upper = _fit_bounds(params)
    solution = solver(x0=x_start / scale, lbx=lower / scale, ubx=upper / scale)
    return np.clip(np.asarray(solution["x"]).ravel() * scale, lower, upper)


def _inertial_from_vector(x: np.ndarray, params: GierlakParameters) -> InertialParameters:
    m2, m3, mD, lc2, lc3, s2x, s2y, s2z, s3x, s3y, s3z, I1 = (float(v) for v in x)
    column = params.d1 - params.d5
    link1_tilt = 0.5 * I1 + _LINK1_MASS * column**2 / 12.0
    j_ball = 0.4 * mD * TIP_RADIUS**2
    return InertialParameters(
        link1=BodyInertial(_LINK1_MASS, (0.0, 0.0, 0.5 * column), (link1_tilt, link1_tilt, I1)),
        link2=BodyInertial(m2, (lc2, 0.0, 0.0), (s2y + s2z, s2x + s2z, s2x + s2y)),
        link3=BodyInertial(m3, (lc3, 0.0, 0.0), (s3y + s3z, s3x + s3z, s3x + s3y)),
        tip=BodyInertial(mD, (0.0, 0.0, 0.0), (j_ball, j_ball, j_ball)),
    )


@functools.lru_cache(maxsize=16)
def fit_inertial_parameters(params: GierlakParameters = TABLE_A1) -> InertialFit:
    """Physically consistent inertial parameters reproducing ``p1..p7`` of (A13).

    (A13) leaves the split between links free; the fit fixes it with nominal choices (a 0.2 kg
    tip, centres of mass mid-link, small moments across the links' width) and solves (A13)
    for the remaining unknowns in closed form. If that violates a bound (masses > 0, centre of
    mass on the link, inertia triangle inequalities), it solves the bounded least-squares problem
    on the relative deviations of ``p1..p7`` with IPOPT and keeps the better of its solution and
    its closed-form completion.

    Table A1 has ``p3 = p6``, i.e. ``I2yy = I2xx + I2zz``: link 2 is exactly on the triangle
    inequality (its mass lies in its x-z plane, a plate), which is physically valid.

    Args:
        params: the table to reproduce.

    Returns:
        The fit, with the relative deviation of each ``p_i``.
    """
    target = params.base_parameters[:7]
    nominal = {
        "mD": _NOMINAL_TIP_MASS,
        "lc2": 0.5 * params.l2,
        "lc3": 0.5 * params.l3,
        "s2z": _NOMINAL_WIDTH_MOMENT,
        "s3z": _NOMINAL_WIDTH_MOMENT,
    }
    x = _complete(nominal, params)
    method = "completion"

    def deviation(vector: np.ndarray) -> np.ndarray:
        return (np.array(_base_parameters_from_vector(vector, params)) - target) / target

    if np.max(np.abs(deviation(x))) > 1e-12:
        method = "least squares"
        x_ls = _least_squares(x, params)
        x_completed = _complete(dict(zip(_FIT_NAMES, x_ls, strict=True)), params)
        x = min((x_ls, x_completed), key=lambda v: float(np.sum(deviation(v) ** 2)))
    dev = deviation(x)
    fitted = np.array(_base_parameters_from_vector(x, params))
    for array in (dev, fitted):
        array.flags.writeable = False  # the result is cached and shared
    return InertialFit(
        inertial=_inertial_from_vector(x, params),
        base_parameters=fitted,
        relative_deviation=dev,
        exact=bool(np.max(np.abs(dev)) <= 1e-12),
        method=method,
    )


def fit_report(params: GierlakParameters = TABLE_A1) -> dict[str, float]:
    """Relative deviation ``(p_i(model) - p_i) / p_i`` [-] of the model from the table.

    Args:
        params: the table.

    Returns:
        ``{"p1": ..., ..., "p7": ...}``; p8..p13 (friction) are not part of the rigid-body model.
    """
    dev = fit_inertial_parameters(params).relative_deviation
    return {f"p{i + 1}": float(d) for i, d in enumerate(dev)}


# --------------------------------------------------------------------------------------------
# Pinocchio model and URDF
# --------------------------------------------------------------------------------------------

_PITCH_FRAME = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))
"""Joint-2 frame in link 1: X along the stretched arm, Z = -Y of link 1 (pitch axis), Y up, so
that positive rotations raise the arm (rpy = (pi/2, 0, 0))."""


class _Layout(NamedTuple):
    shoulder: np.ndarray  # joint 2 in link 1 [m]
    elbow: np.ndarray  # joint 3 in link 2 [m]
    link_end: np.ndarray  # flange and tip (point D) in link 3 [m]


def _layout(params: GierlakParameters) -> _Layout:
    return _Layout(
        shoulder=np.array([params.l1, 0.0, params.d1 - params.d5]),
        elbow=np.array([params.l2, 0.0, 0.0]),
        link_end=np.array([params.l3, 0.0, 0.0]),
    )


def build_model(params: GierlakParameters = TABLE_A1) -> pin.Model:
    """The arm as a Pinocchio model (the lowered equivalent arm of the module docstring).

    Joints ``joint1`` (RZ at the base), ``joint2`` (pitch at the shoulder), ``joint3`` (pitch at
    the elbow, relative to link 2), limits +-pi [rad], 3 [rad/s], 100 [N m]. Frames mirror what
    :func:`pinocchio.buildModelFromUrdf` makes of :func:`urdf_string`: bodies ``base``,
    ``link1..3``, ``flange`` (end of link 3, axes of link 3) and ``tip`` (point D, ball centre,
    axes of link 3). Gravity is ``-params.gravity`` [m/s^2] along Z of the base.

    Args:
        params: geometry and base parameters; inertias from :func:`fit_inertial_parameters`.

    Returns:
        A new model; its generalized coordinates are ``q_pin`` (see :func:`paper_from_pin_q`).
    """
    inertial = fit_inertial_parameters(params).inertial
    layout = _layout(params)
    model = pin.Model()
    model.name = "gierlak3dof"
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    limits = (
        np.array([JOINT_EFFORT_LIMIT]),
        np.array([JOINT_VELOCITY_LIMIT]),
        np.array([-JOINT_POSITION_LIMIT]),
        np.array([JOINT_POSITION_LIMIT]),
    )
    parent_frame = model.addBodyFrame("base", 0, pin.SE3.Identity(), 0)
    parent_joint = 0
    joints = zip(
        JOINT_NAMES,
        ("link1", "link2", "link3"),
        (
            pin.SE3.Identity(),
            pin.SE3(np.array(_PITCH_FRAME), layout.shoulder),
            pin.SE3(np.eye(3), layout.elbow),
        ),
        (inertial.link1, inertial.link2, inertial.link3),
        strict=True,
    )
    for joint_name, link_name, placement, body in joints:
        parent_joint = model.addJoint(
            parent_joint, pin.JointModelRZ(), placement, joint_name, *limits
        )
        joint_frame = model.addJointFrame(parent_joint, parent_frame)
        model.appendBodyToJoint(parent_joint, body.to_pinocchio(), pin.SE3.Identity())
        parent_frame = model.addBodyFrame(link_name, parent_joint, pin.SE3.Identity(), joint_frame)
    end = pin.SE3(np.eye(3), layout.link_end)
    for fixed_joint, link_name in (("flange_joint", "flange"), ("tip_joint", "tip")):
        frame = pin.Frame(fixed_joint, parent_joint, parent_frame, end, pin.FrameType.FIXED_JOINT)
        joint_frame = model.addFrame(frame)
        parent_frame = model.addBodyFrame(link_name, parent_joint, end, joint_frame)
    model.appendBodyToJoint(parent_joint, inertial.tip.to_pinocchio(), end)
    return model


def _num(value: float) -> str:
    """A float written so that it reads back exactly (shortest round-trip form)."""
    return repr(float(value))


def _vec(values) -> str:
    return " ".join(_num(v) for v in values)


def _inertial_xml(body: BodyInertial) -> str:
    ixx, iyy, izz = body.inertia
    return (
        f"    <inertial>\n"
        f'      <origin xyz="{_vec(body.com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_num(body.mass)}"/>\n'
        f'      <inertia ixx="{_num(ixx)}" ixy="0" ixz="0" iyy="{_num(iyy)}" iyz="0"'
        f' izz="{_num(izz)}"/>\n'
        f"    </inertial>\n"
    )


def _cylinder_xml(length: float, radius: float, along_x: bool, material: str) -> str:
    if along_x:
        origin = f'<origin xyz="{_num(0.5 * length)} 0 0" rpy="0 {_num(0.5 * np.pi)} 0"/>'
    else:
        origin = f'<origin xyz="0 0 {_num(0.5 * length)}" rpy="0 0 0"/>'
    return (
        f"    <visual>\n"
        f"      {origin}\n"
        f'      <geometry><cylinder length="{_num(length)}" radius="{_num(radius)}"/></geometry>\n'
        f'      <material name="{material}"/>\n'
        f"    </visual>\n"
    )


def _revolute_xml(name: str, parent: str, child: str, xyz: np.ndarray, rpy: str) -> str:
    limit = (
        f'<limit lower="{_num(-JOINT_POSITION_LIMIT)}" upper="{_num(JOINT_POSITION_LIMIT)}"'
        f' effort="{_num(JOINT_EFFORT_LIMIT)}" velocity="{_num(JOINT_VELOCITY_LIMIT)}"/>'
    )
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{child}"/>\n'
        f'    <origin xyz="{_vec(xyz)}" rpy="{rpy}"/>\n'
        f'    <axis xyz="0 0 1"/>\n'
        f"    {limit}\n"
        f"  </joint>\n"
    )


def _fixed_xml(name: str, parent: str, child: str, xyz: np.ndarray) -> str:
    return (
        f'  <joint name="{name}" type="fixed">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{child}"/>\n'
        f'    <origin xyz="{_vec(xyz)}" rpy="0 0 0"/>\n'
        f"  </joint>\n"
    )


def urdf_string(params: GierlakParameters = TABLE_A1) -> str:
    """The URDF text of :func:`build_model`'s arm (same joints, inertias and frames).

    Args:
        params: geometry and base parameters.

    Returns:
        URDF (XML) with simple visuals: cylinders for the column and links, a sphere for the tip.
    """
    inertial = fit_inertial_parameters(params).inertial
    layout = _layout(params)
    column = float(layout.shoulder[2])
    pitch_rpy = f"{_num(0.5 * np.pi)} 0 0"
    worst = max(abs(v) for v in fit_report(params).values())
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Gierlak (2021), Robotics 10(1):32, Appendix A: the 3-DOF test arm.\n"
        "     Generated by wbc.papers.gierlak2021.model.write_urdf; do not edit by hand.\n"
        "     Lowered equivalent arm: links 2 and 3 are moved down by d5, so that point D (frame\n"
        "     tip) is the end of link 3; dynamics and the kinematics of D are the paper's.\n"
        "     joint3 is relative to link 2 (paper q3 = joint2 + joint3). Friction (A9) acts on\n"
        "     the paper coordinates and is not written here.\n"
        f"     Largest relative deviation of p1..p7 from the table: {worst:.1e}. -->\n"
        '<robot name="gierlak3dof">\n'
        '  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>\n'
        '  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>\n'
        '  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>\n'
        '  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>\n'
        '  <link name="base">\n'
        "    <visual>\n"
        '      <origin xyz="0 0 0.01" rpy="0 0 0"/>\n'
        '      <geometry><cylinder length="0.02" radius="0.06"/></geometry>\n'
        '      <material name="black"/>\n'
        "    </visual>\n"
        "  </link>\n"
        f"{_revolute_xml('joint1', 'base', 'link1', np.zeros(3), '0 0 0')}"
        '  <link name="link1">\n'
        f"{_inertial_xml(inertial.link1)}"
        f"{_cylinder_xml(column, 0.03, False, 'grey')}"
        "  </link>\n"
        f"{_revolute_xml('joint2', 'link1', 'link2', layout.shoulder, pitch_rpy)}"
        '  <link name="link2">\n'
        f"{_inertial_xml(inertial.link2)}"
        f"{_cylinder_xml(params.l2, 0.02, True, 'orange')}"
        "  </link>\n"
        f"{_revolute_xml('joint3', 'link2', 'link3', layout.elbow, '0 0 0')}"
        '  <link name="link3">\n'
        f"{_inertial_xml(inertial.link3)}"
        f"{_cylinder_xml(params.l3, 0.015, True, 'blue')}"
        "  </link>\n"
        f"{_fixed_xml('flange_joint', 'link3', 'flange', layout.link_end)}"
        '  <link name="flange"/>\n'
        f"{_fixed_xml('tip_joint', 'flange', 'tip', np.zeros(3))}"
        '  <link name="tip">\n'
        f"{_inertial_xml(inertial.tip)}"
        "    <visual>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><sphere radius="{_num(TIP_RADIUS)}"/></geometry>\n'
        '      <material name="black"/>\n'
        "    </visual>\n"
        "  </link>\n"
        "</robot>\n"
    )


def write_urdf(path: str | Path, params: GierlakParameters = TABLE_A1) -> Path:
    """Write :func:`urdf_string` to a file (``robots/gierlak3dof.urdf`` in the repository).

    Args:
        path: destination file; its folder must exist.
        params: geometry and base parameters.

    Returns:
        The path written.
    """
    path = Path(path)
    path.write_text(urdf_string(params), encoding="utf-8")
    return path
