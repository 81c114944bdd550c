r"""Rotations from angles: the two roll-pitch-yaw conventions of the project, and the planar one.

Solanes et al. 2018, eq. (4) (tool poses of the tasks, references and logs)
---------------------------------------------------------------------------
The orientation is :math:`R = R_x(\alpha) R_y(\beta) R_z(\gamma)` (roll :math:`\alpha` about X,
then pitch :math:`\beta` about the new Y, then yaw :math:`\gamma` about the new Z). The world
angular velocity is :math:`\omega = E(\alpha, \beta)\,\dot\rho` with

.. math::
    E = \begin{bmatrix} 1 & 0 & \sin\beta \\ 0 & \cos\alpha & -\sin\alpha\cos\beta \\
        0 & \sin\alpha & \cos\alpha\cos\beta \end{bmatrix},

so the matrix ``L`` of eq. (4) is :math:`\mathrm{diag}(I_3, E^{-1})`. This is not Pinocchio's
``rpyToMatrix`` (which is :math:`R_z R_y R_x`). The convention is singular at
:math:`\beta = \pm\pi/2`. Functions: :func:`rotation_from_rpy`, :func:`rpy_from_rotation`,
:func:`rates_matrix`, :func:`rates_matrix_inv`, :func:`rates_matrix_dot`.

Near the singularity the angle rates amplify: :math:`\|E^{-1}\|_2 = \sqrt{1 + |\sin\beta|} /
|\cos\beta|` (:func:`rates_amplification`; the singular values of :math:`E` are 1 and those of
:math:`\begin{bmatrix} 1 & \sin\beta \\ 0 & \cos\beta \end{bmatrix}`, roll drops out), 1 with the
tool upright. What a task asks of the tool's orientation reaches the joints multiplied at least by
it (measured on the way to the singularity, the tool tipping over an edge it is pressed on:
:math:`|\ddot q|` of 4 to 8 times :math:`\|E^{-1}\|_2` rad/s^2, ``tests/test_wrist_edge.py``).
A controller whose tasks use the angle rates (``Task.uses_angle_rates``: pose tracking with
an angular axis) therefore stops (:func:`check_rates_amplification`, :class:`RpySingularity`)
where the amplification exceeds :data:`RATES_AMPLIFICATION_MAX` = K = 10, i.e.
:math:`1 - |\sin\beta| < 1/K^2`, :math:`|\cos\beta| <` :data:`PITCH_STOP_COS`
:math:`= \sqrt{2K^2 - 1}/K^2 = 0.141` (pitch 81.9 deg). Why 10: the commands in contact are 5
to 9 rad/s^2 (Solanes 6.3 runs) and the panda's acceleration limits 7.5 to 20 rad/s^2, so ten
times any of them is beyond every limit: the run ends with a named reason instead of sending
commands no robot carries out to a plant that diverges a few ticks later; a smaller bound
would refuse orientations a task may reach on purpose (1 % of random panda configurations lie
beyond 81.9 deg). The snapshot and the maths
functions below refuse only where :math:`E^{-1}` is undefined in floating point
(:data:`PITCH_SINGULAR_COS`): every configuration short of it has its kinematics. The three
constants are defined once, in the compiled snapshot (``src/snapshot.hpp``).

URDF (surface poses of the scenarios)
-------------------------------------
The orientation is :math:`R = R_z(\psi) R_y(\theta) R_x(\phi)` for ``[roll, pitch, yaw]`` =
:math:`[\phi, \theta, \psi]` (fixed axes X, then Y, then Z), the convention of URDF ``rpy`` and of
Pinocchio's ``rpyToMatrix``. Its world angular velocity is

.. math::
    \omega = \dot\psi\, e_z + \dot\theta\, R_z e_y + \dot\phi\, R_z R_y e_x.

Functions: :func:`rotation_from_urdf_rpy`; the angular velocity of a moving surface is computed
by the compiled surface motion (``src/surface_motion.cpp``). (Robot frame
offsets read from URDF and robot YAML are built by Pinocchio itself, ``pin.rpy.rpyToMatrix``.)

Planar
------
:func:`planar_rotation`: the 2 x 2 rotation by one angle about a plane's normal (obstacle yaw,
defect direction, drawing of both).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from wbc._core import PITCH_SINGULAR_COS, PITCH_STOP_COS, RATES_AMPLIFICATION_MAX


class RpySingularity(ValueError):
    r"""The angles are at the singularity of the convention, :math:`\cos\beta \approx 0`.

    There roll and yaw turn about the same axis, :math:`E` loses rank and the angle rates of an
    angular velocity (the rows of the analytic Jacobian, Solanes eq. 4) are undefined: no
    command computed from them is meaningful. The controller stops with a named reason
    (:attr:`wbc.core.stop.StopKind.SINGULAR`) instead of sending one.

    Raised by :func:`check_rates_amplification` below :data:`PITCH_STOP_COS` (the command
    amplified more than :data:`RATES_AMPLIFICATION_MAX` times), by the snapshot and the maths
    functions below :data:`PITCH_SINGULAR_COS`.

    Attributes:
        pitch: the pitch angle [rad].
        amplification: :func:`rates_amplification` at that pitch [-] (inf at the singularity,
            NaN for a NaN pitch).
    """

    def __init__(self, pitch: float):
        self.pitch = float(pitch)
        self.amplification = rates_amplification(self.pitch)
        super().__init__(
            f"roll-pitch-yaw too near their singularity: at pitch = {self.pitch:.6f} rad the "
            f"angle rates (E^-1, Solanes eq. 4) would amplify the orientation command "
            f"{self.amplification:.3g} times, more than {RATES_AMPLIFICATION_MAX:g} "
            f"(|cos pitch| < {PITCH_STOP_COS:.3f}); keep the tool's orientation away from "
            "pitch = +-90 deg"
        )


def rates_amplification(pitch: float) -> float:
    r"""The amplification :math:`\|E^{-1}\|_2 = \sqrt{1 + |\sin\beta|} / |\cos\beta|` [-].

    At pitch :math:`\beta` [rad]: how much the angle rates amplify an angular velocity or
    acceleration (1 upright, inf at :math:`\beta = \pm\pi/2`); the snapshot stops above
    :data:`RATES_AMPLIFICATION_MAX`.
    """
    c = abs(math.cos(pitch))
    if not c > 0.0:
        return math.inf if c == 0.0 else math.nan
    return math.sqrt(1.0 + abs(math.sin(pitch))) / c


def check_rates_amplification(pitch: float) -> None:
    r"""Raise :class:`RpySingularity` where :math:`E^{-1}` amplifies beyond the bound.

    That is :math:`|\cos\beta| <` :data:`PITCH_STOP_COS` (or a NaN pitch [rad]): the
    controller's stop before the singularity (module docstring).
    """
    if not abs(math.cos(pitch)) >= PITCH_STOP_COS:
        raise RpySingularity(pitch)


def rotation_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix ``R = Rx(roll) Ry(pitch) Rz(yaw)`` from angles [rad]."""
    a, b, c = rpy
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    return np.array(
        [
            [cb * cc, -cb * sc, sb],
            [ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb],
            [sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb],
        ]
    )


def _angles(r: list[list[float]]) -> tuple[float, float, float]:
    """``roll, pitch, yaw`` [rad] of the rows ``r`` of ``R = Rx Ry Rz``."""
    pitch = math.asin(min(1.0, max(-1.0, r[0][2])))
    roll = math.atan2(-r[1][2], r[2][2])
    yaw = math.atan2(-r[0][1], r[0][0])
    return roll, pitch, yaw


def _inv(ca: float, sa: float, cb: float, sb: float, pitch: float) -> np.ndarray:
    """:math:`E^{-1}` from the cosine and sine of roll and pitch; raises at the singularity."""
    if not abs(cb) >= PITCH_SINGULAR_COS:  # NaN angles too
        raise RpySingularity(pitch)
    return np.array([[1.0, sa * sb / cb, -ca * sb / cb], [0.0, ca, sa], [0.0, -sa / cb, ca / cb]])


def _dot(ca: float, sa: float, cb: float, sb: float, da: float, db: float) -> np.ndarray:
    r""":math:`\dot E` from the cosine and sine of roll and pitch and their rates [rad/s]."""
    return np.array(
        [
            [0.0, 0.0, cb * db],
            [0.0, -sa * da, -ca * cb * da + sa * sb * db],
            [0.0, ca * da, -sa * cb * da - ca * sb * db],
        ]
    )


def rpy_from_rotation(R: np.ndarray) -> np.ndarray:
    """Angles ``[roll, pitch, yaw]`` [rad] of ``R = Rx Ry Rz``; roll and yaw in (-pi, pi]."""
    return np.array(_angles(R.tolist()))


def rates_matrix(rpy: np.ndarray) -> np.ndarray:
    r"""The matrix ``E`` with :math:`\omega_{world} = E \dot\rho` (Solanes eq. 4)."""
    a, b = float(rpy[0]), float(rpy[1])
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    return np.array([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]])


def rates_matrix_inv(rpy: np.ndarray) -> np.ndarray:
    r"""The inverse :math:`E^{-1}`, closed form; raises :class:`RpySingularity` there."""
    a, b = float(rpy[0]), float(rpy[1])
    return _inv(math.cos(a), math.sin(a), math.cos(b), math.sin(b), b)


def rates_matrix_dot(rpy: np.ndarray, rpy_rate: np.ndarray) -> np.ndarray:
    r"""Time derivative :math:`\dot E` given the angles [rad] and their rates [rad/s]."""
    a, b = float(rpy[0]), float(rpy[1])
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    return _dot(ca, sa, cb, sb, float(rpy_rate[0]), float(rpy_rate[1]))


def rpy_and_rates(R: np.ndarray):
    """``roll, pitch, yaw`` [rad] of ``R``, ``E^{-1}`` and the function ``(da, db) -> E_dot``.

    What :func:`rpy_from_rotation`, :func:`rates_matrix_inv` and :func:`rates_matrix_dot` give,
    bit for bit (the same helpers), with the sines and cosines of roll and pitch evaluated once:
    the snapshot's path (Solanes eq. 4).

    Raises:
        RpySingularity: the pitch is at the singularity of the angles.
    """
    roll, pitch, yaw = _angles(R.tolist())
    ca, sa, cb, sb = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    E_inv = _inv(ca, sa, cb, sb, pitch)

    def rates_dot(da: float, db: float) -> np.ndarray:
        return _dot(ca, sa, cb, sb, da, db)

    return roll, pitch, yaw, E_inv, rates_dot


def rotation_from_urdf_rpy(rpy: Sequence[float] | np.ndarray) -> np.ndarray:
    """Rotation matrix ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF) from ``[roll, pitch, yaw]``.

    Args:
        rpy: Angles ``[roll, pitch, yaw]`` [rad].
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def planar_rotation(angle: float) -> np.ndarray:
    """The 2 x 2 rotation ``[[cos, -sin], [sin, cos]]`` by ``angle`` [rad] about the plane normal.

    It maps coordinates in the axes rotated by ``angle`` into the original axes.
    """
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def wrap_angle(x: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles [rad] into [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2.0 * np.pi) - np.pi
