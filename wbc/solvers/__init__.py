"""The three prioritisation schemes, registered by name in :data:`SOLVERS`.

Each solver module is imported only when its name is asked for, so that the pseudoinverse loads
no QP backend: ``SOLVERS.get("hqp")`` imports ProxSuite, ``SOLVERS.get("weighted")`` qpsolvers.
"""

from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

from wbc.core.errors import ScenarioError, UnknownName, WbcError, closest, placed
from wbc.core.spec import validation_error
from wbc.solvers.base import SOLVERS, Solver, SolveResult, SolverOptions

SOLVERS.register_lazy("nullspace", "wbc.solvers.nullspace")
SOLVERS.register_lazy("hqp", "wbc.solvers.hqp")
SOLVERS.register_lazy("weighted", "wbc.solvers.weighted")

__all__ = ["SOLVERS", "SolveResult", "Solver", "SolverOptions", "build_solver"]


def build_solver(name: str, options: Mapping[str, Mapping[str, Any]], file: str = "") -> Solver:
    """The solver ``name``, with its options from a scenario's ``solver_options``.

    Args:
        name: a registered solver name.
        options: ``controller.solver_options``: one mapping of options per solver name; the
            options of every solver named there are checked, not only ``name``'s.
        file: the scenario file, for messages.

    Raises:
        ScenarioError: an unknown solver, an unknown option (naming the solver and the options
            it accepts) or a bad option value.
    """
    try:
        cls = SOLVERS.get(name)
    except UnknownName as exc:
        raise placed(file, "controller.solver", exc) from exc
    validated = {}
    for solver_name, opts in options.items():
        place = f"controller.solver_options.{solver_name}"
        try:
            solver_cls = SOLVERS.get(solver_name)
        except UnknownName as exc:
            raise placed(file, place, exc) from exc
        accepted = list(solver_cls.Options.model_fields)
        for key in opts:
            if key not in accepted:
                hint = closest(str(key), accepted)
                raise ScenarioError(
                    file,
                    f"{place}.{key}",
                    f"unknown option of solver {solver_name!r}"
                    + (f" (did you mean {hint!r}?)" if hint else "")
                    + f"; its options: {', '.join(accepted)}",
                )
        try:
            validated[solver_name] = solver_cls.Options.model_validate(dict(opts))
        except ValidationError as exc:
            raise validation_error(exc, file, place) from exc
    try:
        return cls(validated.get(name))
    except WbcError as exc:
        raise placed(file, f"controller.solver_options.{name}", exc) from exc
