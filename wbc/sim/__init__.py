"""The simulated world: rigid-body plant, joint controller, contact, surfaces, sensor."""

from wbc.sim.contact import ContactModel, ContactResult, ObstacleSpec, SurfaceSpec, ToolShapeSpec
from wbc.sim.schedule import Schedule, ScheduleSpec
from wbc.sim.sensor import ForceTorqueSensor, SensorSpec, wrench_transform

__all__ = [
    "ContactModel",
    "ContactResult",
    "ForceTorqueSensor",
    "ObstacleSpec",
    "Schedule",
    "ScheduleSpec",
    "SensorSpec",
    "SurfaceSpec",
    "ToolShapeSpec",
    "wrench_transform",
]
