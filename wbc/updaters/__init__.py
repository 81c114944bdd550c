"""Adaptive laws and schedules, registered by name in :data:`UPDATERS`."""

from wbc.updaters.base import UPDATERS, Updater, UpdaterParams

__all__ = ["UPDATERS", "Updater", "UpdaterParams"]
