"""Adaptive laws and schedules, registered by name in :data:`UPDATERS`.

Every module of this package is imported here, so adding an updater is adding a module.
"""

import importlib
import pkgutil

from wbc.control.updaters.base import UPDATERS, Updater, UpdaterParams, build_updaters

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["UPDATERS", "Updater", "UpdaterParams", "build_updaters"]
