"""Reading declarations: YAML files into pydantic models, with errors that name the place.

Besides what pydantic checks, every number of a declaration is checked here (in the models
derived from :class:`Spec`, and in the simulated world's models they hold):

- a YAML boolean (``true``, ``false``, ``yes``, ``on``...) is never taken as a number, where
  pydantic would make ``true`` a 1;
- a positive quantity is at least a meaningful minimum: a time [s] at least :data:`MIN_TIME`
  (the shortest plant step), a quantity with another unit at least :data:`MIN_POSITIVE` in its
  SI unit, and no number is subnormal (:data:`SMALLEST_NORMAL`), where its inverse overflows.
"""

from __future__ import annotations

import re
import sys
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import annotated_types
from pydantic import (
    BaseModel,
    ConfigDict,
    RootModel,
    ValidationError,
    model_validator,
)
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError

from wbc.bundled import bundled_dir, bundled_names
from wbc.core.declaration import MAX_MAGNITUDE, Declaration
from wbc.core.errors import ScenarioError, UnknownName, closest, misspelling_of, name_list, placed
from wbc.core.safe_yaml import excerpt, is_file, read_yaml_file

M = TypeVar("M", bound=BaseModel)

MIN_TIME = 1.0e-6
"""Shortest positive time of a declaration [s] (a period, a duration, a time constant): the
shortest plant step (``wbc.runs.scenario.MIN_PLANT_DT``); a shorter time is resolved by no step of
the simulation, and a period shorter than that gives rates beyond any machine's."""
MIN_POSITIVE = 1.0 / MAX_MAGNITUDE
"""Smallest positive quantity of a declaration that has a unit other than seconds, in that SI
unit (a length [m], a rate [1/s], a frequency [Hz], a stiffness [N/m], a gain): 1e-9, so that
its inverse (a curvature, a time constant, a compliance) stays within
:data:`~wbc.core.declaration.MAX_MAGNITUDE`."""
SMALLEST_NORMAL = sys.float_info.min
"""Smallest normal double, 2.2e-308: a number of a declaration nearer zero (a subnormal one,
such as 1e-320) has lost its precision and its inverse is infinite. It bounds the positive
values that have no unit (weights, scales, tolerances)."""

_UNIT_WORDS = frozenset({"s", "m", "N", "rad", "kg", "Hz", "deg", "or"})
_BRACKETS = re.compile(r"\[([^\[\]]+)\]")


def unit_of(description: str | None) -> str:
    """The unit a field's description gives in brackets (``[s]``, ``[N/m]``), or ''."""
    for text in reversed(_BRACKETS.findall(description or "")):
        words = re.findall(r"[A-Za-z_]+", text)
        if "," not in text and all(w in _UNIT_WORDS for w in words):
            return text.strip()
    return ""


def _strip(annotation: Any) -> tuple[Any, list[Any]]:
    """An annotation without ``Annotated``, and the constraints it carried."""
    meta: list[Any] = []
    while typing.get_origin(annotation) is typing.Annotated:
        annotation, *extra = typing.get_args(annotation)
        for m in extra:
            meta += m.metadata if isinstance(m, FieldInfo) else [m]
    return annotation, meta


def _members(annotation: Any, meta: list[Any]) -> list[tuple[Any, list[Any]]]:
    """The members of a union (one member if it is none), each with its constraints."""
    annotation, own = _strip(annotation)
    meta = [*meta, *own]
    if isinstance(annotation, type) and issubclass(annotation, RootModel):
        return _members(annotation.model_fields["root"].annotation, meta)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _members(a, meta)]
    return [(annotation, meta)]


def _floor(meta: list[Any], unit: str) -> float | None:
    """The least value of a number with a lower bound of 0 (``gt=0``), or None."""
    if not any(isinstance(m, annotated_types.Gt) and m.gt == 0 for m in meta):
        return None
    if unit == "s":
        return MIN_TIME
    return MIN_POSITIVE if unit and unit != "-" else SMALLEST_NORMAL


def _tiny(value: float, meta: list[Any], unit: str) -> str | None:
    """Why a float is too near zero, or None."""
    shown = f"{value!r} {unit}" if unit and unit != "-" else repr(value)
    floor = _floor(meta, unit)
    if floor in (None, SMALLEST_NORMAL) or not 0.0 < value < floor:
        if value != 0.0 and abs(value) < SMALLEST_NORMAL:
            return (
                f"{value!r} is a subnormal number (nearer zero than {SMALLEST_NORMAL:.3g}): it "
                "has lost its precision and its inverse is infinite"
            )
        return None
    if floor == MIN_TIME:
        return (
            f"{shown} is shorter than {MIN_TIME:g} s, the shortest plant step: no step of the "
            "simulation resolves it"
        )
    return (
        f"{shown} is below {floor:g} {unit}, the least positive quantity of a declaration "
        f"(its inverse would be beyond {MAX_MAGNITUDE:g})"
    )


def _as_float(value: Any) -> float | None:
    """A float, or a text pydantic reads as one (YAML reads ``1e-320`` as a text), or None."""
    if isinstance(value, float):
        return value
    if isinstance(value, str) and len(value) < 40:
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _number_problem(
    value: Any, annotation: Any, meta: list[Any], unit: str, loc: tuple[Any, ...]
) -> tuple[tuple[Any, ...], str] | None:
    """What is wrong with a number of a declaration, or None.

    Returns:
        ``(place under loc, message)`` if ``value`` is a boolean where a number is expected,
        or a number too near zero; None otherwise (what pydantic checks is left to it).
    """
    members = _members(annotation, meta)
    kinds = [a for a, _ in members]
    if any(a is Any or a is object for a in kinds):
        return None
    with_unit = f" [{unit}]" if unit else ""
    if isinstance(value, bool):
        if bool in kinds:
            return None
        numbers = [a for a in kinds if a in (int, float)]
        lists = [a for a in kinds if typing.get_origin(a) in (list, tuple)]
        if numbers:
            what = "an integer" if float not in numbers else "a number"
        elif lists:
            what = "a list of numbers"
        else:
            return None
        return loc, f"expected {what}{with_unit}, got a boolean ({str(value).lower()})"
    number = _as_float(value)
    if number is not None:
        for a, m in members:
            if a is float:
                found = _tiny(number, m, unit)
                return (loc, found) if found else None
        return None
    if isinstance(value, (list, tuple)):
        for a in kinds:
            origin, args = typing.get_origin(a), typing.get_args(a)
            if (origin is list and args) or (origin is tuple and args[1:] == (Ellipsis,)):
                items = [args[0]] * len(value)
            elif origin is tuple and args:
                items = list(args)  # a wrong length is pydantic's to report
            else:
                continue
            for i, (item, ann) in enumerate(zip(value, items, strict=False)):
                problem = _number_problem(item, ann, [], unit, (*loc, i))
                if problem:
                    return problem
            return None
        return None
    if isinstance(value, dict):
        models = [a for a in kinds if isinstance(a, type) and issubclass(a, BaseModel)]
        if any(issubclass(a, Spec) for a in models):
            return None  # a Spec checks its own values
        for a in kinds:
            if typing.get_origin(a) is dict and len(typing.get_args(a)) == 2:
                for key, item in value.items():
                    problem = _number_problem(item, typing.get_args(a)[1], [], unit, (*loc, key))
                    if problem:
                        return problem
                return None
        for key, item in value.items():
            fields = [m.model_fields[key] for m in models if key in m.model_fields]
            problems = [_field_problem(item, f, (*loc, key)) for f in fields]
            if problems and all(problems):
                return problems[0]
    return None


def _field_problem(
    value: Any, field: FieldInfo, loc: tuple[Any, ...]
) -> tuple[tuple[Any, ...], str] | None:
    """:func:`_number_problem` of a field's value, with the field's unit and constraints."""
    return _number_problem(
        value, field.annotation, list(field.metadata), unit_of(field.description), loc
    )


class Spec(Declaration):
    """Base of every declaration of wbc: a :class:`~wbc.core.declaration.Declaration`.

    Its values are also checked on assignment, and its numbers as the module says (also those
    of the plain declarations it holds, such as the plant's surface and sensor).
    """

    model_config = ConfigDict(**Declaration.model_config, validate_assignment=True, frozen=False)

    @model_validator(mode="before")
    @classmethod
    def _numbers_are_numbers(cls, data: Any) -> Any:
        found = number_problem(cls, data)
        if found is not None:
            raise number_error(*found)
        return data


def number_problem(model: type[BaseModel], data: Any) -> tuple[tuple[Any, ...], str] | None:
    """The first number of ``data`` that :class:`Spec` would refuse in ``model``, or None.

    For a model that is not a :class:`Spec` (a simulated world's declaration) held in a
    mapping that is validated later (a robot's ``tool.shape``).

    Returns:
        ``(place in data, message)``: a boolean where a number is expected, or a number too
        near zero.
    """
    if not isinstance(data, dict):
        return None
    for key, item in data.items():
        if isinstance(key, str) and key in model.model_fields:
            found = _field_problem(item, model.model_fields[key], (key,))
            if found is not None:
                return found
    return None


def number_error(where: tuple[Any, ...], message: str) -> PydanticCustomError:
    """The error a validator raises for :func:`number_problem` (placed by validation_error)."""
    return PydanticCustomError(
        "declaration_value", "{message}", {"message": message, "where": where}
    )


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; any failure raises ScenarioError (never a traceback).

    A missing, unreadable or too large file, text that is not UTF-8, invalid YAML and YAML
    that breaks a limit of :mod:`wbc.core.safe_yaml` (nesting, sizes, aliases, duplicate keys,
    tags, integers) are refused with the file, the line and the cause.
    """
    data = read_yaml_file(path)
    if not isinstance(data, dict):
        raise ScenarioError(str(path), "", "expected a mapping at the top level")
    return data


def format_location(loc: tuple[Any, ...], prefix: str = "") -> str:
    """Dotted path ``a.b[2].c`` from a pydantic error location."""
    out = prefix
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part.isidentifier():
            out += f".{part}" if out else part
        else:  # a key that is not a name: quoted, and cut if long
            out += f"[{excerpt(part, 40)}]"
    return out


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation holds (inside unions, lists, tuples, dict values)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        if issubclass(annotation, RootModel):
            return _models_in(annotation.model_fields["root"].annotation)
        return [annotation]
    origin = typing.get_origin(annotation)
    if origin is None:
        return []
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        args = args[:1]
    elif origin is dict:
        args = args[1:]
    out: list[type[BaseModel]] = []
    for arg in args:
        out += [m for m in _models_in(arg) if m not in out]
    return out


def _member_names(annotation: Any) -> set[str]:
    """The names pydantic gives the plain members of a union (``float``, ``int``, ``str``)."""
    if typing.get_origin(annotation) not in (typing.Union, types.UnionType):
        return set()
    return {a.__name__ for a in typing.get_args(annotation) if isinstance(a, type)}


def _tag_of(model: type[BaseModel]) -> set[str]:
    """The values of the model's ``Literal`` fields (discriminated union tags)."""
    tags = set()
    for field in model.model_fields.values():
        if typing.get_origin(field.annotation) is typing.Literal:
            tags |= {str(a) for a in typing.get_args(field.annotation)}
    return tags


def _walk(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[list[type[BaseModel]], tuple]:
    """The models that may hold the place ``loc`` (a pydantic error location) in ``model``.

    Also returns the location without the parts that only name a union member. Union
    members named in the location (``SurfaceSpec``, a discriminator tag such as ``circle``)
    narrow the candidates and are left out of the place; a dict key or a list index keeps them.
    """
    candidates = [model]
    labels: set[str] = set()  # the member names of the union of the last field
    shown: list[Any] = []
    for part in loc:
        if isinstance(part, int):
            shown.append(part)
            continue
        if part in labels:
            labels = set()
            continue
        fields = [m for m in candidates if part in m.model_fields]
        if fields:
            nxt: list[type[BaseModel]] = []
            labels = set()
            for m in fields:
                annotation = m.model_fields[part].annotation
                nxt += [c for c in _models_in(annotation) if c not in nxt]
                labels |= _member_names(annotation)
            candidates = nxt
            shown.append(part)
            continue
        named = [m for m in candidates if part == m.__name__ or part in _tag_of(m)]
        if named and len(named) < len(candidates):
            candidates = named
            continue
        shown.append(part)
    return candidates, tuple(shown)


def allowed_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """The keys allowed in the mapping at ``loc`` (a pydantic error location) inside ``model``."""
    keys: list[str] = []
    for m in _walk(model, loc)[0]:
        for name, field in m.model_fields.items():
            key = field.alias or name
            if key not in keys:
                keys.append(key)
    return keys


def validate(model: type[M], data: Any, file: str | Path, prefix: str = "") -> M:
    """Validate ``data`` against ``model``; its errors become one ScenarioError.

    Args:
        model: the pydantic model.
        data: the parsed YAML value.
        file: the file it came from, for the message.
        prefix: the dotted path of ``data`` inside the file.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, file, prefix, model) from exc


_NOT_A_PLACE = re.compile(r"^(function-|(list|tuple|dict|set)\[.*\]$)")
"""Parts of a pydantic location that name a validator or a union member, not a place."""


def validation_error(
    exc: ValidationError,
    file: str | Path,
    prefix: str = "",
    model: type[BaseModel] | None = None,
) -> ScenarioError:
    """Turn a pydantic ValidationError into a ScenarioError naming file, path and cause.

    Every error is kept (the first in the message, the others in its further lines, see
    :class:`~wbc.core.errors.ScenarioError`). A cause shows at most an excerpt of the offending
    value; an unknown key of ``model`` (or of a model inside it) gets the closest allowed key
    as a "did you mean", and a misspelt key comes first, as it explains the others (a required
    key then missing).
    """
    errors = exc.errors(include_url=False)
    places = []
    for e in errors:
        loc = tuple(p for p in e["loc"] if not (isinstance(p, str) and _NOT_A_PLACE.match(p)))
        if e["type"] == "declaration_value":
            loc += tuple((e.get("ctx") or {}).get("where", ()))
        places.append(loc)
    hints: dict[int, str] = {}
    for i, (e, loc) in enumerate(zip(errors, places, strict=True)):
        if e["type"] == "extra_forbidden" and model is not None and loc:
            hint = closest(str(loc[-1]), allowed_keys(model, loc[:-1]))
            if hint is not None:
                hints[i] = hint
    order = sorted(range(len(errors)), key=lambda i: (i not in hints, i))
    described = []
    for i in order:
        loc = places[i]
        cause = _cause(errors[i], loc, hints.get(i), model)
        if model is not None:
            loc = _walk(model, loc)[1]
        entry = (format_location(loc, prefix), cause)
        if entry not in described:
            described.append(entry)
    (path, cause), *more = described
    return ScenarioError(str(file), path, cause, more)


def _cause(
    error: Any, loc: tuple[Any, ...], hint: str | None, model: type[BaseModel] | None
) -> str:
    """The cause of one pydantic error, in wbc's words."""
    kind = error["type"]
    cause = error["msg"]
    if kind in ("value_error", "assertion_error"):  # the validator's own words
        cause = re.sub(r"^(Value error|Assertion failed), ", "", cause)
    if kind == "declaration_value":
        return str((error.get("ctx") or {}).get("message", cause))
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        cause = "unknown key"
        if hint is not None:
            cause += f" (did you mean {hint!r}?)"
        elif model is not None and loc:
            allowed = allowed_keys(model, loc[:-1])
            if allowed:
                cause += f"; known: {name_list(allowed)}"
        return cause
    if kind == "union_tag_not_found":
        key = str((error.get("ctx") or {}).get("discriminator", "type")).strip("'")
        given = error.get("input")
        cause = f"required key {key!r} is missing"
        return cause + (misspelling_of(key, given) if isinstance(given, dict) else "")
    if kind in ("union_tag_invalid", "literal_error"):
        ctx = error.get("ctx") or {}
        expected = re.findall(r"'([^']*)'", str(ctx.get("expected_tags", ctx.get("expected", ""))))
        given = ctx.get("tag", error.get("input"))
        found = closest(str(given), expected)
        cause = f"unknown value {excerpt(given, 40)}"
        cause += f" (did you mean {found!r}?)" if found else ""
        return cause + f"; expected one of: {name_list(expected)}"
    if "input" in error and kind not in ("value_error", "assertion_error"):
        cause += f" (got {excerpt(error['input'], 60)})"
    return cause


def is_bundled_name(name_or_path: str) -> bool:
    """Whether ``name_or_path`` names a bundled file: a bare name, no folder, no ``.yaml``."""
    text = str(name_or_path)
    return "/" not in text and "\\" not in text and Path(text).suffix not in (".yaml", ".yml")


_KIND_OF = {"robots": "robot", "tasks": "stack", "scenarios": "scenario"}


def resolve_named_file(name_or_path: str, folder: str, relative_to: Path | None = None) -> Path:
    """Resolve ``panda`` to the bundled ``robots/panda.yaml``, or a path to that file.

    A bare name (no ``/``, no ``.yaml``) is a bundled name. Anything else is a path: tried
    against ``relative_to`` (the folder of the file that names it), then the current
    directory, and never among the bundled files (``robots/ur5.yaml`` is the user's file; it
    missing is an error, not the bundled ``ur5``).

    Args:
        name_or_path: a bundled name or a file path.
        folder: ``robots``, ``tasks`` or ``scenarios``.
        relative_to: folder against which a relative path is tried first.

    Returns:
        The absolute path of the file.

    Raises:
        UnknownName: an unknown bundled name (with "did you mean"), or no file at the path.
    """
    kind = _KIND_OF.get(folder, folder)
    if is_bundled_name(name_or_path):
        path = bundled_dir(folder) / f"{name_or_path}.yaml"
        if is_file(path):
            return path.resolve()
        raise UnknownName(kind, name_or_path, bundled_names(folder))
    candidate = Path(name_or_path)
    tries = []
    if relative_to is not None and not candidate.is_absolute():
        tries.append(relative_to / candidate)
    tries.append(candidate)
    for path in tries:
        if is_file(path):
            try:
                return path.resolve()
            except (OSError, ValueError):  # a loop of links
                continue
    raise DeclarationNotFound(kind, name_or_path)


class DeclarationNotFound(UnknownName):
    """A declaration path names no file (a path, unlike a bare name, is never a bundled file).

    Attributes:
        kind: ``robot``, ``stack``, ``scenario`` or ``declaration``.
        name: the path given.
    """

    def __init__(self, kind: str, path: str):
        super().__init__(kind, path, [])
        text = repr(str(path))
        shown = text if len(text) <= 120 else "'..." + text[-100:]  # the file's name kept
        self.args = (
            f"{kind} file not found: {shown} (a path is read relative to the current folder or "
            "to the file naming it; a bundled one is named without folder or .yaml, see "
            "`wbc list`)",
        )


def resolve_any_declaration(name_or_path: str | Path, kind: str | None = None) -> Path:
    """The file of a declaration given as a path or as a bundled name of any kind.

    For ``wbc validate NAME`` and the like: ``free_space_circle`` is the bundled scenario,
    ``free_space`` the bundled stack, ``panda`` the bundled robot; a path (with a ``/`` or
    ending in ``.yaml``) is that file, relative to the current folder. A name that is both a
    bundled scenario and a bundled stack is the scenario (it holds its stack), unless ``kind``
    says otherwise.

    Args:
        name_or_path: a bundled name or a path.
        kind: ``scenarios``, ``tasks`` or ``robots`` to look among one kind only; None: all,
            in that order.

    Returns:
        The absolute path of the file.

    Raises:
        UnknownName: no such bundled name (the message lists the known ones, with "did you
            mean"), or no file at the path.
    """
    text = str(name_or_path)
    folders = (kind,) if kind is not None else ("scenarios", "tasks", "robots")
    if not is_bundled_name(text):
        return resolve_named_file(text, folders[0] if kind else "declaration")
    known: list[str] = []
    for folder in folders:
        names = bundled_names(folder)
        if text in names:
            return (bundled_dir(folder) / f"{text}.yaml").resolve()
        known += [n for n in names if n not in known]
    what = _KIND_OF.get(kind, kind) if kind else "scenario, stack or robot"
    raise UnknownName(what, text, known)


def registered_entry(registry: Any, entry: dict, file: str | Path, path: str) -> tuple[Any, Any]:
    """The class a declared entry's ``type`` names in ``registry``, and its validated params.

    Shared by every list of typed entries (a stack's tasks, a scenario's updaters): a missing
    ``type`` (with a hint when a key looks like it), an unknown one (with "did you mean") and
    invalid parameters all become a ScenarioError naming ``file`` and ``path``.
    """
    file = str(file)
    if "type" not in entry:
        cause = "required key is missing" + misspelling_of("type", entry)
        raise ScenarioError(file, f"{path}.type", cause)
    try:
        cls = registry.get(str(entry["type"]))
    except UnknownName as exc:
        raise placed(file, f"{path}.type", exc) from exc
    try:
        params = cls.Params.model_validate(entry)
    except ValidationError as exc:
        raise validation_error(exc, file, path, cls.Params) from exc
    return cls, params
