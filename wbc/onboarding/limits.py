"""Joint limits, servo gains and friction of a new robot: the URDF's where it gives them.

Position, velocity and torque limits are the URDF's ``<limit>`` of each joint; friction is its
``<dynamics damping friction>`` (none when it gives none: no friction is invented), except on a
joint whose Coulomb friction the servo cannot overcome (:func:`sticking_joints`). The URDF has
no acceleration limits and no servo gains: :data:`ACCELERATION_TIME` and :data:`SERVO_KP` /
:data:`SERVO_KD` are written as commented defaults to replace with the arm's datasheet.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from wbc.core.errors import WbcError

ACCELERATION_TIME = 0.25
"""Default acceleration limit: each joint reaches its velocity limit in this time [s]."""

SERVO_FREQUENCY = 20.0
"""Natural frequency of the default joint servo [rad/s] (``kp = 400 1/s^2, kd = 40 1/s``, as the
bundled robots)."""

SERVO_KD_DT = 0.15
"""With a URDF's friction, the servo's ``kd dt`` [-]: the stiffest critically damped servo kept
well inside the plant step's stability bound (``kd dt < 2``), rounded down to 10 rad/s."""


def servo_gains(dt: float, friction: bool) -> tuple[float, float, str]:
    """``(kp [1/s^2], kd [1/s], why)`` of a critically damped joint servo (``kd^2 = 4 kp``).

    The servo (:mod:`wbc.sim.joint_controller`) has no integral action: joint friction is a
    disturbance it rejects with a static error ``tau_f / (M_jj kp)``. Without friction the
    default :data:`SERVO_FREQUENCY`; with the URDF's friction the stiffest servo with
    ``kd dt <= SERVO_KD_DT`` at the plant step ``dt`` [s] (70 rad/s at 1 ms), at least the
    default.
    """
    if not friction:
        wn = SERVO_FREQUENCY
        why = "a DEFAULT (the bundled robots'): the URDF gives no friction to reject"
    else:
        wn = max(SERVO_FREQUENCY, 10.0 * np.floor(SERVO_KD_DT / (2.0 * dt) / 10.0))
        why = (
            "stiff, to reject the URDF's friction (this servo has no integral action): the "
            f"stiffest with kd dt <= {SERVO_KD_DT:g} at the plant step"
        )
    return float(wn * wn), float(2.0 * wn), why


FRICTION_ERROR_MAX = 0.02
"""Largest servo error [rad] a joint's Coulomb friction may need before the joint moves: a tenth
of the angle a pose tracking task may keep (0.2 rad, beyond which a run is degraded). Measured
on the xArm7 of ``example-robot-data`` (1 N m on every joint), the wrist joints need 0.03 rad
(joints 5 and 6) and 1.5 rad (joint 7) and hold the free-space circle to 2.3-3.3 mm when joint 7
alone is left out, 0.2-0.5 mm when all three are."""


def friction_errors(model: pin.Model, q: np.ndarray, coulomb: np.ndarray, kp: float) -> np.ndarray:
    r"""The servo error each joint's Coulomb friction needs before the joint moves [rad].

    The servo (:mod:`wbc.model.servos.pd`) has no integral action: a friction torque
    :math:`c_j` on joint :math:`j` alone is overcome once :math:`K_p e = (M^{-1})_{jj} c_j`, so
    the joint sticks while its reference moves within :math:`e_j = (M^{-1}(q))_{jj} c_j / K_p`.

    Args:
        model: the arm (its inertias).
        q: the configuration [rad].
        coulomb: the Coulomb friction of each joint [N m].
        kp: the servo's position gain [1/s^2].
    """
    data = model.createData()
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    return np.diag(np.linalg.inv(mass)) * np.asarray(coulomb, float) / kp


@dataclass(frozen=True)
class JointLimits:
    """Per-joint values of a new robot file [SI units, one per joint].

    Attributes:
        names: the joints.
        position_lower, position_upper: [rad] from the URDF.
        velocity: [rad/s] from the URDF; torque: [N m] from the URDF.
        acceleration: [rad/s^2] the default ``velocity / ACCELERATION_TIME``.
        viscous: [N m s/rad] the URDF's damping, or None when it gives none.
        coulomb: [N m] the URDF's friction, or None when it gives none.
        left_out: joint -> the servo error [rad] its URDF friction would need to move it
            (:func:`sticking_joints`): these joints' friction is not written.
    """

    names: list[str]
    position_lower: np.ndarray
    position_upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    acceleration: np.ndarray
    viscous: np.ndarray | None
    coulomb: np.ndarray | None
    left_out: dict[str, float] = field(default_factory=dict)

    @property
    def has_friction(self) -> bool:
        """Whether the URDF gives any friction."""
        return self.viscous is not None

    def friction(self) -> tuple[np.ndarray, np.ndarray]:
        """The URDF's ``(viscous [N m s/rad], coulomb [N m])`` friction (given together).

        Raises:
            WbcError: the URDF gives no friction (see :attr:`has_friction`).
        """
        if self.viscous is None or self.coulomb is None:
            raise WbcError("the URDF gives no joint friction")
        return self.viscous, self.coulomb

    @property
    def written_viscous(self) -> np.ndarray:
        """The viscous friction written [N m s/rad]: the URDF's, 0 on the joints left out."""
        return np.where(self._kept(), self.friction()[0], 0.0)

    @property
    def written_coulomb(self) -> np.ndarray:
        """The Coulomb friction written [N m]: the URDF's, 0 on the joints left out."""
        return np.where(self._kept(), self.friction()[1], 0.0)

    def _kept(self) -> np.ndarray:
        return np.array([n not in self.left_out for n in self.names])


def sticking_joints(limits: JointLimits, model: pin.Model, q: np.ndarray, kp: float) -> JointLimits:
    """``limits`` with the joints whose URDF friction the servo cannot overcome left out.

    Those left out already stay so. A joint whose Coulomb friction needs a servo error above
    :data:`FRICTION_ERROR_MAX` at ``q`` (:func:`friction_errors`) sticks in the simulation
    while the controller moves its reference, then slips (a URDF gives the friction but not the
    motor's rotor inertia that carries it on the real arm); on a redundant arm the stuck
    joint's self-motion winds up and the tracking degrades. Its friction (both terms) is left
    out of the file; the comment there gives the URDF's values and the error.
    """
    if not limits.has_friction:
        return limits
    errors = friction_errors(model, q, limits.friction()[1], kp)
    out = dict(limits.left_out)
    for name, error in zip(limits.names, errors, strict=True):
        if error > FRICTION_ERROR_MAX and name not in out:
            out[name] = float(error)
    return replace(limits, left_out=out)


def from_urdf(model: pin.Model, where: str) -> JointLimits:
    """The limits and friction of every joint of ``model`` (locked joints removed).

    Raises:
        WbcError: a joint without finite position limits, or without a positive velocity or
            torque limit (named, with the URDF tag to complete).
    """
    names = list(model.names[1:])
    lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
    vel, tau = np.array(model.velocityLimit), np.array(model.effortLimit)
    for what, bad, tag in (
        ("finite position limits", ~(np.isfinite(lo) & np.isfinite(hi) & (lo < hi)), "lower upper"),
        ("a positive velocity limit", ~(np.isfinite(vel) & (vel > 0)), "velocity"),
        ("a positive torque limit", ~(np.isfinite(tau) & (tau > 0)), "effort"),
    ):
        if np.any(bad):
            missing = ", ".join(n for n, b in zip(names, bad, strict=True) if b)
            raise WbcError(
                f"{where}: joints {missing} have no {what}: give them <limit {tag}=...> in the URDF"
            )
    damping, friction = np.array(model.damping), np.array(model.friction)
    given = bool(np.any(damping > 0) or np.any(friction > 0))
    return JointLimits(
        names=names,
        position_lower=lo,
        position_upper=hi,
        velocity=vel,
        torque=tau,
        acceleration=vel / ACCELERATION_TIME,
        viscous=np.maximum(damping, 0.0) if given else None,
        coulomb=np.maximum(friction, 0.0) if given else None,
    )
