"""The arm's servo models (the joint controller of the acceleration formulation), by ``type``."""

from wbc.sim.servos.computed_torque import ComputedTorqueServo
from wbc.sim.servos.pd import PdServo, servo_spectral_radius
from wbc.sim.servos.servo import SERVOS, Servo, ServoSpec, build_servo
from wbc.sim.servos.velocity import VelocityServo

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
