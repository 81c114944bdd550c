"""The arm's servo models (the joint controller of the acceleration formulation), by ``type``."""

from wbc.model.servos.computed_torque import ComputedTorqueServo
from wbc.model.servos.pd import PdServo, servo_spectral_radius
from wbc.model.servos.servo import SERVOS, Servo, ServoSpec, build_servo
from wbc.model.servos.velocity import VelocityServo

__all__ = [
    "SERVOS",
    "ComputedTorqueServo",
    "PdServo",
    "Servo",
    "ServoSpec",
    "VelocityServo",
    "build_servo",
    "servo_spectral_radius",
]
