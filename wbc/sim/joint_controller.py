r"""The arm's own joint controller for the acceleration formulation (Solanes eq. 5).

It is a declared servo model (:mod:`wbc.sim.servos`, selected by ``type`` in the robot YAML's
``joint_controller`` section or a scenario's ``plant.servo``), behind an optional command delay
(:mod:`wbc.sim.actuation`). :func:`build_joint_controller` builds it and refuses, at build time,
gains whose discrete error loop is unstable at the plant step.
"""

from __future__ import annotations

import pinocchio as pin

from wbc.sim.servos import Servo, ServoSpec, build_servo, servo_spectral_radius

__all__ = ["build_joint_controller", "servo_spectral_radius"]


def build_joint_controller(model: pin.Model, spec: ServoSpec | None, dt: float) -> Servo:
    """The declared servo (``pd`` when ``spec`` is None) at the plant step ``dt`` [s].

    Raises:
        ValueError: the servo's error loop is unstable at ``dt`` (its spectral radius is given).
    """
    return build_servo(model, spec, dt)
