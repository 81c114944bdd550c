"""The task library; each module registers its YAML names in :data:`TASKS`."""

from wbc.tasks.limits import JointLimits, TorqueLimits
from wbc.tasks.pose_tracking import PoseTracking
from wbc.tasks.posture import Posture
from wbc.tasks.task import TASKS, Task, TaskContext, TaskParams

__all__ = [
    "TASKS",
    "JointLimits",
    "PoseTracking",
    "Posture",
    "Task",
    "TaskContext",
    "TaskParams",
    "TorqueLimits",
]
