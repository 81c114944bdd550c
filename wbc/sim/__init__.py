"""The simulated world: rigid-body plant, joint controller, contact, surface, obstacles, sensor."""

from wbc.sim.contact import ContactModel, ContactResult
from wbc.sim.obstacle import ObstacleSpec
from wbc.sim.schedule import Schedule, ScheduleSpec
from wbc.sim.sensor import ForceTorqueSensor, SensorSpec, wrench_transform
from wbc.sim.surface import SurfaceSpec

__all__ = [
    "ContactModel",
    "ContactResult",
    "ForceTorqueSensor",
    "ObstacleSpec",
    "Schedule",
    "ScheduleSpec",
    "SensorSpec",
    "SurfaceSpec",
    "wrench_transform",
]
