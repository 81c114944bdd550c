r"""The arm's own joint controller for the acceleration formulation (Solanes eq. 5).

It is a declared servo model (:mod:`wbc.model.servos`, selected by ``type`` in the robot YAML's
``joint_controller`` section or a scenario's ``plant.servo``), behind an optional command delay
(:mod:`wbc.sim.actuation`). :func:`~wbc.model.servos.build_servo` builds it and refuses, at build
time, gains whose discrete error loop is unstable at the plant step (for the PD loop,
:func:`~wbc.model.servos.pd.servo_spectral_radius`).
"""

from __future__ import annotations

from wbc.model.servos import build_servo, servo_spectral_radius

__all__ = ["build_servo", "servo_spectral_radius"]
