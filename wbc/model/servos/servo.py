r"""The arm's servo models: one base, a registry selected by ``type``, one file per model.

A servo is the arm's own joint controller of the acceleration formulation (Solanes eq. 5: the
robot's controller achieves the commanded acceleration, :math:`\ddot q = \ddot q_c + d_c`). Each
plant step it turns the command held over the control period into joint torques [N m]. How well
it achieves eq. (5) under load, and how fast, is what distinguishes the models (their torques are
computed by the compiled plant, ``src/plant.cpp``; a class here declares a model, checks its
parameters and its stability at the plant step, and gives the compiled plant its gains):

- ``pd`` (:mod:`wbc.model.servos.pd`): computed torque on the integrated reference, no load
  feed-forward: soft under a contact load (the default, today's plant).
- ``computed_torque`` (:mod:`wbc.model.servos.computed_torque`): the same plus the feed-forward of
  the measured external joint torque :math:`J^T F`, as a torque-controlled arm does: eq. (5)
  holds under load.
- ``velocity`` (:mod:`wbc.model.servos.velocity`): a joint velocity interface with a declared
  bandwidth receiving the integrated command (Solanes 6.1 ii).

The declaration is the robot YAML's ``joint_controller`` section, or a scenario's
``plant.servo`` (which replaces it for that scenario).
"""

from __future__ import annotations

from typing import ClassVar

import pinocchio as pin
from pydantic import Field, field_validator, model_validator

from wbc.core.declaration import Declaration
from wbc.core.errors import UnknownName
from wbc.core.registry import Registry

__all__ = ["SERVOS", "Servo", "ServoSpec", "build_servo"]

SERVOS: Registry[type[Servo]] = Registry("servo")
"""The ``type`` of a servo declaration -> its :class:`Servo`."""


class ServoSpec(Declaration):
    """The arm's servo: its ``type`` (a registered :class:`Servo`) and that model's parameters.

    Only the parameters of the declared type may be given (``kp``/``kd`` for ``pd``;
    ``kp``/``kd`` or ``bandwidth_hz`` for ``computed_torque``; ``bandwidth_hz`` for
    ``velocity``).
    """

    type: str = Field("pd", description="a registered servo: pd | computed_torque | velocity.")
    kp: float = Field(400.0, ge=0, description="position gain [1/s^2] (pd, computed_torque).")
    kd: float = Field(40.0, ge=0, description="velocity gain [1/s] (pd, computed_torque).")
    bandwidth_hz: float | None = Field(
        None,
        gt=0,
        description="bandwidth [Hz]: of the velocity loop (velocity), or of a critically damped "
        "position loop, kp = (2 pi f)^2, kd = 2 (2 pi f) (computed_torque).",
    )

    @field_validator("type")
    @classmethod
    def _registered(cls, name: str) -> str:
        if name not in SERVOS:
            raise ValueError(str(UnknownName("servo", name, SERVOS.names())))
        return name

    @model_validator(mode="after")
    def _check(self) -> ServoSpec:
        SERVOS.get(self.type).check(self)
        return self

    def given(self, name: str) -> bool:
        """Whether the declaration set ``name`` (rather than leaving its default)."""
        return name in self.model_fields_set


class Servo:
    """One servo model: how it is declared, how stable it is at the plant step, its torques.

    Args:
        model: the plant's Pinocchio model (the servo's model of the arm).
        spec: its checked declaration.
        dt: plant step [s].
    """

    type: ClassVar[str] = ""
    uses_external_torque: ClassVar[bool] = False
    """True when :meth:`torque` needs the measured external joint torque (the plant computes
    it only then)."""

    def __init__(self, model: pin.Model, spec: ServoSpec, dt: float):
        self.model = model
        self.spec = spec
        self.dt = dt

    @staticmethod
    def check(spec: ServoSpec) -> None:
        """Raise ValueError if ``spec`` gives a parameter this model does not have or lacks one."""

    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus [-] of the servo's error loop at the plant step."""
        raise NotImplementedError

    def unstable_message(self, rho: float) -> str:
        """Why the declared servo is refused at this plant step, and what to change."""
        return (
            f"joint_controller {self.type} is unstable at the plant step dt = {self.dt:g} s "
            f"(spectral radius {rho:.3f} >= 1): lower its gains or the step"
        )

    def compiled_gains(self) -> tuple[object, float, float, float]:
        """``(wbc._core.Servo, kp [1/s^2], kd [1/s], gain [1/s])`` of this model.

        The compiled plant computes the servo's torques every plant step with them
        (``src/plant.cpp``, ``servo_torque``).
        """
        raise NotImplementedError


def build_servo(model: pin.Model, spec: ServoSpec | None, dt: float) -> Servo:
    """The declared servo, refused when its error loop is unstable at the plant step ``dt``.

    Raises:
        ValueError: the spectral radius of its discrete error loop is not below 1.
    """
    spec = ServoSpec() if spec is None else spec
    servo = SERVOS.get(spec.type)(model, spec, dt)
    rho = servo.spectral_radius()
    if not rho < 1.0:
        raise ValueError(servo.unstable_message(rho))
    return servo
