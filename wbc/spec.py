"""Reading declarations: YAML files into pydantic models, with errors that name the place."""

from __future__ import annotations

import re
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, RootModel, ValidationError

from wbc.bundled import KINDS, bundled_dir, bundled_names
from wbc.declaration import Declaration
from wbc.errors import ScenarioError, closest, misspelling_of, name_list
from wbc.safe_yaml import excerpt, is_file, read_yaml_file

M = TypeVar("M", bound=BaseModel)


class Spec(Declaration):
    """Base of every declaration of wbc: a :class:`~wbc.declaration.Declaration`.

    Its values are also checked on assignment.
    """

    model_config = ConfigDict(**Declaration.model_config, validate_assignment=True, frozen=False)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; any failure raises ScenarioError (never a traceback).

    A missing, unreadable or too large file, text that is not UTF-8, invalid YAML and YAML
    that breaks a limit of :mod:`wbc.safe_yaml` (nesting, sizes, aliases, duplicate keys,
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
    """Validate ``data`` against ``model``; the first error becomes a ScenarioError.

    Args:
        model: the pydantic model.
        data: the parsed YAML value.
        file: the file it came from, for the message.
        prefix: the dotted path of ``data`` inside the file.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, file, prefix, model) from None


_NOT_A_PLACE = re.compile(r"^(function-|(list|tuple|dict|set)\[.*\]$)")
"""Parts of a pydantic location that name a validator or a union member, not a place."""


def validation_error(
    exc: ValidationError,
    file: str | Path,
    prefix: str = "",
    model: type[BaseModel] | None = None,
) -> ScenarioError:
    """Turn a pydantic ValidationError into a ScenarioError naming file, path and cause.

    The cause shows at most an excerpt of the offending value; an unknown key of ``model`` (or
    of a model inside it) gets the closest allowed key as a "did you mean".
    """
    errors = exc.errors(include_url=False)
    places = [
        tuple(p for p in e["loc"] if not (isinstance(p, str) and _NOT_A_PLACE.match(p)))
        for e in errors
    ]
    hints: dict[int, str] = {}
    for i, (e, loc) in enumerate(zip(errors, places, strict=True)):
        if e["type"] == "extra_forbidden" and model is not None and loc:
            hint = closest(str(loc[-1]), allowed_keys(model, loc[:-1]))
            if hint is not None:
                hints[i] = hint
    # a misspelt key explains the errors it causes (a required key missing): it comes first
    index = min(hints) if hints else 0
    first, loc = errors[index], places[index]
    cause = first["msg"]
    if first["type"] in ("value_error", "assertion_error"):  # the validator's own words
        cause = re.sub(r"^(Value error|Assertion failed), ", "", cause)
    if first["type"] == "missing":
        cause = "required key is missing"
    elif first["type"] == "extra_forbidden":
        cause = "unknown key"
        if index in hints:
            cause += f" (did you mean {hints[index]!r}?)"
        elif model is not None and loc:
            allowed = allowed_keys(model, loc[:-1])
            if allowed:
                cause += f"; known: {name_list(allowed)}"
    elif first["type"] == "union_tag_not_found":
        key = str((first.get("ctx") or {}).get("discriminator", "type")).strip("'")
        given = first.get("input")
        cause = f"required key {key!r} is missing"
        cause += misspelling_of(key, given) if isinstance(given, dict) else ""
    elif first["type"] in ("union_tag_invalid", "literal_error"):
        ctx = first.get("ctx") or {}
        expected = re.findall(r"'([^']*)'", str(ctx.get("expected_tags", ctx.get("expected", ""))))
        given = ctx.get("tag", first.get("input"))
        hint = closest(str(given), expected)
        cause = f"unknown value {excerpt(given, 40)}"
        cause += f" (did you mean {hint!r}?)" if hint else ""
        cause += f"; expected one of: {name_list(expected)}"
    elif "input" in first and first["type"] not in ("value_error", "assertion_error"):
        cause += f" (got {excerpt(first['input'], 60)})"
    if len(errors) > 1:
        cause += f" [and {len(errors) - 1} more error(s)]"
    if model is not None:
        loc = _walk(model, loc)[1]
    return ScenarioError(str(file), format_location(loc, prefix), cause)


def resolve_named_file(name_or_path: str, folder: str, relative_to: Path | None = None) -> Path:
    """Resolve ``panda`` to the bundled ``robots/panda.yaml``, or a path to that file.

    A path is tried against ``relative_to``, then the current directory, then, when it starts
    with a bundled folder (``scenarios/free_space_circle.yaml``), among the bundled files.

    Args:
        name_or_path: a bundled name or a file path.
        folder: ``robots``, ``tasks`` or ``scenarios``.
        relative_to: folder against which a relative path is tried first.
    """
    candidate = Path(name_or_path)
    tries = []
    if candidate.suffix in (".yaml", ".yml") or "/" in name_or_path:
        if relative_to is not None and not candidate.is_absolute():
            tries.append(relative_to / candidate)
        tries.append(candidate)
        parts = candidate.parts
        if not candidate.is_absolute() and len(parts) > 1 and parts[0] in KINDS:
            tries.append(bundled_dir(parts[0]).joinpath(*parts[1:]))
    else:
        tries.append(bundled_dir(folder) / f"{name_or_path}.yaml")
    for path in tries:
        if is_file(path):
            return path.resolve()
    from wbc.errors import UnknownName

    kind = {"robots": "robot", "tasks": "stack", "scenarios": "scenario"}.get(folder, folder)
    raise UnknownName(kind, name_or_path, bundled_names(folder))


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
    from wbc.errors import UnknownName

    try:
        cls = registry.get(str(entry["type"]))
    except UnknownName as exc:
        raise ScenarioError(file, f"{path}.type", str(exc)) from None
    try:
        params = cls.Params.model_validate(entry)
    except ValidationError as exc:
        raise validation_error(exc, file, path, cls.Params) from None
    return cls, params
