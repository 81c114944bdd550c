"""wbc: optimisation-based whole-body control of manipulators in contact.

What a user scripts with, importable from here (each loaded on first use, so ``import wbc``
stays light)::

    import wbc

    scenario = wbc.load_scenario("solanes2018_obstacle_midpoint", ["duration=2"])
    record = wbc.run(scenario)               # the closed loop: simulator, controller, recorder
    wbc.write_run(record, "runs/midpoint")   # its run directory: data, metrics, figures, report

    controller = wbc.Controller.from_files("panda", "solanes2018_asmc")  # on a real robot
    out = controller.tick(measurement)       # -> out.command, out.result.status (SolveStatus)

    @wbc.register_task("my_task")            # a task of one's own (see the how-to pages)
    class MyTask(wbc.Task): ...
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "load_scenario": "wbc.runs.scenario",
    "Scenario": "wbc.runs.scenario",
    "Session": "wbc.runs.session",
    "run": "wbc.runs.runner",
    "RunRecord": "wbc.runs.runner",
    "write_run": "wbc.viz.artifacts",
    "Controller": "wbc.control.controller",
    "TickOutput": "wbc.control.controller",
    "Simulator": "wbc.sim.simulator",
    "Observation": "wbc.sim.simulator",
    "SolveResult": "wbc.solvers.base",
    "SolveStatus": "wbc.solvers.base",
    "Task": "wbc.control.tasks.task",
    "TaskParams": "wbc.control.tasks.task",
    "Updater": "wbc.control.updaters.base",
    "UpdaterParams": "wbc.control.updaters.base",
    "load_pack": "wbc.core.packs",
    "WbcError": "wbc.core.errors",
    "ScenarioError": "wbc.core.errors",
}
"""Public name -> the module that defines it."""

_REGISTRIES = {
    "task": ("wbc.control.tasks.task", "TASKS"),
    "updater": ("wbc.control.updaters.base", "UPDATERS"),
    "reference": ("wbc.control.references", "REFERENCES"),
    "figure": ("wbc.viz.figure_registry", "FIGURES"),
    "study": ("wbc.studies.registry", "STUDIES"),
}
"""What ``register_<kind>`` registers into: the module and the registry's name."""

__all__ = [
    "Controller",
    "Observation",
    "RunRecord",
    "Scenario",
    "ScenarioError",
    "Session",
    "Simulator",
    "SolveResult",
    "SolveStatus",
    "Task",
    "TaskParams",
    "TickOutput",
    "Updater",
    "UpdaterParams",
    "WbcError",
    "__version__",
    "load_pack",
    "load_scenario",
    "register_figure",
    "register_reference",
    "register_study",
    "register_task",
    "register_updater",
    "run",
    "write_run",
]

if TYPE_CHECKING:
    from wbc.control.controller import Controller, TickOutput
    from wbc.control.tasks.task import Task, TaskParams
    from wbc.control.updaters.base import Updater, UpdaterParams
    from wbc.core.errors import ScenarioError, WbcError
    from wbc.core.packs import load_pack
    from wbc.runs.runner import RunRecord, run
    from wbc.runs.scenario import Scenario, load_scenario
    from wbc.runs.session import Session
    from wbc.sim.simulator import Observation, Simulator
    from wbc.solvers.base import SolveResult, SolveStatus
    from wbc.viz.artifacts import write_run


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'wbc' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once imported, an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


def _register(kind: str, name: str) -> Any:
    module, registry = _REGISTRIES[kind]
    return getattr(importlib.import_module(module), registry).register(name)


def register_task(name: str) -> Any:
    """Class decorator: register a :class:`Task` under the stack files' ``type: name``."""
    return _register("task", name)


def register_updater(name: str) -> Any:
    """Class decorator: register an :class:`Updater` under ``controller.updaters[].type``."""
    return _register("updater", name)


def register_reference(name: str) -> Any:
    """Class decorator: register a reference (a ``Spec`` and a class with ``from_spec``)."""
    return _register("reference", name)


def register_figure(name: str) -> Any:
    """Decorator: register ``figure(columns, spec) -> Figure | None``, written as ``name.png``."""
    return _register("figure", name)


def register_study(name: str) -> Any:
    """Class decorator: register a study run by ``wbc study run name``."""
    return _register("study", name)
