"""MkDocs hook: the reference pages, generated from the code's declarations at build time.

Nothing here is written by hand, and nothing it writes is committed:

- ``reference/columns.md``: every time-series column from its :class:`wbc.core.timeseries.Column`
  declaration (name, unit, meaning, writer), read from the writers of every bundled scenario's
  session, the columns written only with sensor faults, and the hardware loop's;
- ``reference/declarations.md``: every field of the robot, stack and scenario models (name, type,
  default, unit, description), one table per section;
- ``reference/registries.md``: every registered task, updater, solver, servo, tool shape,
  reference, formulation, study and figure, with the parameters of its ``Params`` / ``Options``
  model (a registry not yet in the package gets a section saying so).

Every value taken from a declaration is escaped before it is written into Markdown: a
description may hold ``<``, ``|`` or ``*``.
"""

from __future__ import annotations

import importlib
import inspect
import re
import types
import typing
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files
from pydantic import BaseModel, RootModel
from pydantic_core import PydanticUndefined

PLACEHOLDERS = {
    "how-to/study.md": "# Add a study\n\nThis page is not written yet.\n",
}
"""Pages of the navigation written elsewhere: a placeholder while they are missing."""
_ESCAPES = str.maketrans(
    {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}
    | {c: f"&#{ord(c)};" for c in "|*_`[]\\#~$!{}"}
    | {"\n": " ", "\r": " ", "\t": " "}
)
"""HTML's special characters, and those Markdown or its tables would read, as character
references (one pass, so that no reference is escaped again); line breaks as spaces."""
_INLINE_CODE = re.compile(r"``(.+?)``|:[a-z]+:`(.+?)`|`(.+?)`")


def text(value: object) -> str:
    """``value`` as Markdown text that shows it literally (HTML and Markdown markup escaped)."""
    return str(value).translate(_ESCAPES)


def code(value: object) -> str:
    """``value`` as inline code, escaped."""
    return f"<code>{text(value)}</code>"


def docstring_line(obj: object) -> str:
    """The first paragraph of ``obj``'s docstring as one escaped line (its literals as code)."""
    doc = inspect.getdoc(obj) or ""
    first = " ".join(doc.split("\n\n")[0].split())
    out, last = [], 0
    for m in _INLINE_CODE.finditer(first):
        out.append(text(first[last : m.start()]))
        out.append(code(next(g for g in m.groups() if g is not None)))
        last = m.end()
    out.append(text(first[last:]))
    return "".join(out)


def table(header: Iterable[str], rows: Iterable[Iterable[str]]) -> str:
    """A Markdown table of cells already escaped."""
    head = list(header)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def anchor(model: type) -> str:
    """The anchor of a model's section on the declarations page."""
    return model.__name__.lower()


# -- types, defaults and units of pydantic fields ---------------------------------------------
def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation holds (inside unions, lists, dicts, Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, RootModel):
        return _models_in(annotation.model_fields["root"].annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _models_in(arg)]


def type_name(annotation: Any, link: Callable[[type], str] | None = None) -> str:
    """A readable, escaped name of a field's type; models linked with ``link``."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Annotated:
        return type_name(args[0], link)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(type_name(a, link) for a in args)
    if origin is typing.Literal:
        return " or ".join(code(repr(a)) for a in args)
    if origin is not None:
        name = getattr(origin, "__name__", str(origin))
        return f"{text(name)}[{', '.join(type_name(a, link) for a in args)}]"
    if annotation is type(None):
        return "null"
    if isinstance(annotation, type) and issubclass(annotation, RootModel):
        return type_name(annotation.model_fields["root"].annotation, link)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel) and link is not None:
        return link(annotation)
    return text(getattr(annotation, "__name__", str(annotation)).replace("typing.", ""))


def default_of(field: Any) -> str:
    """A field's default, escaped, or *required*."""
    if field.default_factory is not None:
        value = field.default_factory()
    elif field.default is PydanticUndefined:
        return "required"
    else:
        value = field.default
    if isinstance(value, BaseModel):
        return "the defaults of its fields"
    return code(repr(value))


def unit_of_field(field: Any) -> str:
    """A field's unit: declared for tuning (``json_schema_extra``), else from its description."""
    from wbc.control.tasks.task import UNIT_KEY
    from wbc.core.spec import unit_of

    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    return text(extra.get(UNIT_KEY) or unit_of(field.description))


def field_rows(model: type[BaseModel], link: Callable[[type], str] | None = None) -> list[list]:
    """One row per field of ``model``: name, type, default, unit, description."""
    return [
        [
            code(name),
            type_name(field.annotation, link),
            default_of(field),
            unit_of_field(field),
            text(field.description or ""),
        ]
        for name, field in model.model_fields.items()
    ]


FIELD_HEADER = ("field", "type", "default", "unit", "description")


# -- the pages --------------------------------------------------------------------------------
def columns_page() -> str:
    """Every declared column, with its unit, meaning and writer."""
    from wbc.hw.loop import TIMING_COLUMNS
    from wbc.runs.metric_registry import METRICS
    from wbc.runs.scenario import available_scenarios, load_scenario
    from wbc.runs.session import Session
    from wbc.sim.sensor import SENSOR_FAULT_COLUMN

    seen: dict[tuple[str, str, str], set[str]] = {}  # (name, unit, meaning) -> writers
    order: list[tuple[str, str, str]] = []

    def add(writer: str, columns: Iterable[Any]) -> None:
        for c in columns:
            key = (c.name, c.unit, c.meaning)
            if key not in seen:
                seen[key] = set()
                order.append(key)
            seen[key].add(writer)

    names = available_scenarios()
    for name in names:
        session = Session(load_scenario(name))
        add("the controller", session.controller.columns())
        add("the simulator", session.sim.columns())
        for task in session.stack.tasks:
            add(f"task {task.params.type}", task.columns())
        for updater in session.controller.updaters:
            add(f"updater {updater.params.type}", updater.columns())
    for source_name, source in METRICS.items():  # derived from a finished run (packs' too)
        add(f"metric source {source_name}, after the run", source.columns)
    add("the simulator, with plant.sensor.faults", [SENSOR_FAULT_COLUMN])
    add("the hardware loop (wbc hw run)", TIMING_COLUMNS)
    rows = [
        [code(n), text(u), text(m), ", ".join(text(w) for w in sorted(seen[(n, u, m)]))]
        for n, u, m in order
    ]
    return (
        "# Time-series columns\n\n"
        "Every column of `timeseries.parquet` is declared once, with its unit and meaning, by "
        "whoever writes it (the simulator, the controller, each task and updater, and the metric "
        "sources that derive columns from a finished run), and the units "
        "in the file's field metadata (`unit`, `meaning`) come from those declarations "
        "(`wbc.core.timeseries.read_parquet(path).units` lists a run's). This page is generated "
        f"from the writers of the {len(names)} bundled scenarios, so a task's columns carry its "
        "instance name in those scenarios (`taskcmd_<task>.<row>`, `error_ratio_<task>`); "
        "a column with several units (the command of either formulation) has a row per unit. "
        "Frames and angle conventions: [Conventions](../concepts/tick.md#conventions).\n\n"
        + table(("column", "unit", "meaning", "written by"), rows)
    )


def declarations_page() -> str:
    """Every field of the robot, stack and scenario models, a table per section."""
    from wbc.control.stack import StackSpec
    from wbc.model.robot import RobotSpec
    from wbc.runs.scenario import FILE_KEYS, ScenarioSpec

    parts = [
        "# Declaration fields\n\n"
        "Every field of the declaration files, from their pydantic models: the section's "
        "dotted place, then each field's type, default, unit (from the `[brackets]` of its "
        "description) and description. A task, updater, reference, solver or tool shape entry "
        "takes the parameters of its `type` or `kind`: [Registered entries](registries.md). "
        f"A scenario file may also hold {', '.join(code(k) for k in FILE_KEYS)} "
        "([Declarations](../concepts/declarations.md)).\n"
    ]
    for title, root in (("Robot", RobotSpec), ("Stack", StackSpec), ("Scenario", ScenarioSpec)):
        places: dict[type[BaseModel], list[str]] = {}
        todo: list[tuple[type[BaseModel], str]] = [(root, "")]
        while todo:
            model, place = todo.pop(0)
            if model in places:
                places[model].append(place)
                continue
            places[model] = [place]
            for name, field in model.model_fields.items():
                for inner in _models_in(field.annotation):
                    todo.append((inner, f"{place}.{name}" if place else name))
        parts.append(f"## {title} files ({code(root.__name__)})\n")

        def link(model: type, title: str = title) -> str:
            return f'<a href="#{title.lower()}-{anchor(model)}">{text(model.__name__)}</a>'

        for model, where in places.items():
            shown = ", ".join(code(p) if p else "the top of the file" for p in where)
            parts.append(
                f"### {text(model.__name__)} {{ #{title.lower()}-{anchor(model)} }}\n\n"
                f"At {shown}. {docstring_line(model)}\n\n"
                + table(FIELD_HEADER, field_rows(model, link))
            )
    return "\n".join(parts)


def _registries() -> list[tuple[str, Any, str, Any]]:
    """(title, registry, the attribute of an entry's parameters, a shared spec or None)."""
    from wbc.control.formulation import FORMULATIONS
    from wbc.control.references import REFERENCES
    from wbc.control.tasks import TASKS
    from wbc.control.updaters import UPDATERS
    from wbc.model.servos import SERVOS, ServoSpec
    from wbc.model.tool_shape import TOOL_SHAPES, ToolShapeSpec
    from wbc.solvers import SOLVERS

    return [
        ("Tasks", TASKS, "Params", None),
        ("Updaters", UPDATERS, "Params", None),
        ("Solvers", SOLVERS, "Options", None),
        ("Servos", SERVOS, "", ServoSpec),
        ("Tool shapes", TOOL_SHAPES, "", ToolShapeSpec),
        ("References", REFERENCES, "Spec", None),
        ("Formulations", FORMULATIONS, "", None),
    ]


OPTIONAL_REGISTRIES = (
    ("Studies", "wbc.studies.registry", "STUDIES", "Params"),
    ("Run figures", "wbc.viz.figure_registry", "FIGURES", ""),
    ("Sweep figures", "wbc.studies.registry", "SWEEP_FIGURES", ""),
)
"""(title, module, registry, attribute of its parameters) of the registries listed once they
exist: a section says so while its module is not there."""


def optional_registry(module: str, name: str) -> Any | None:
    """The registry ``name`` of ``module``, or None while that module does not exist."""
    try:
        found = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is None or not module.startswith(exc.name):
            raise
        return None
    return getattr(found, name, None)


def registry_section(title: str, registry: Any, attribute: str, shared: Any) -> str:
    """One registry: each entry's description and parameters."""
    parts = [f"## {text(title)}\n"]
    if shared is not None:
        parts.append(
            f"Every {text(registry.kind)} is declared by {code(shared.__name__)} "
            f"({docstring_line(shared)}), whose fields are:\n\n"
            + table(FIELD_HEADER, field_rows(shared))
        )
    for name, cls in registry.items():
        params = getattr(cls, attribute, None) if attribute else None
        said = getattr(cls, "description", "")
        line = text(said) if isinstance(said, str) and said else docstring_line(cls)
        body = f"### {text(name)}\n\n{line} ({code(cls.__module__)})\n"
        if isinstance(params, type) and issubclass(params, BaseModel):
            body += "\n" + table(FIELD_HEADER, field_rows(params))
        parts.append(body)
    return "\n".join(parts)


def registries_page() -> str:
    """Every registered entry of every registry, with its parameters and units."""
    parts = [
        "# Registered entries\n\n"
        "What a declaration may name, with its parameters: the bundled entries and those of "
        "every pack found ([Add a paper pack](../how-to/pack.md)). `wbc list` prints the "
        "names.\n"
    ]
    parts += [registry_section(*entry) for entry in _registries()]
    for title, module, name, attribute in OPTIONAL_REGISTRIES:
        registry = optional_registry(module, name)
        if registry is None:
            parts.append(
                f"## {text(title)}\n\nNo registry {code(f'{module}.{name}')} is installed yet; "
                "this section lists its entries once it exists.\n"
            )
        else:
            parts.append(registry_section(title, registry, attribute, None))
    return "\n".join(parts)


PAGES = {  # the pages this hook writes (under the docs folder, never on disk)
    "reference/columns.md": columns_page,
    "reference/declarations.md": declarations_page,
    "reference/registries.md": registries_page,
}


def on_files(files: Files, config: Any) -> Files:
    """Add the generated pages, and a placeholder for a page of the navigation not written."""
    for uri, build in PAGES.items():
        files.append(File.generated(config, uri, content=build()))
    docs = Path(config["docs_dir"])
    for uri, content in PLACEHOLDERS.items():
        if not (docs / uri).is_file() and files.get_file_from_path(uri) is None:
            files.append(File.generated(config, uri, content=content))
    return files
