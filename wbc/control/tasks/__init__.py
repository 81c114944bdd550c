"""The task library; each module registers its YAML names in :data:`TASKS`.

Every module of this package is imported here, so adding a task is adding a module.
"""

import importlib
import pkgutil

from wbc.control.tasks.task import TASKS, Task, TaskContext, TaskParams

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["TASKS", "Task", "TaskContext", "TaskParams"]
