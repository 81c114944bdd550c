"""Reading declarations: YAML files into pydantic models, with errors that name the place."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from wbc.bundled import KINDS, bundled_dir, bundled_names
from wbc.errors import ScenarioError
from wbc.safe_yaml import read_yaml_file

M = TypeVar("M", bound=BaseModel)


class Spec(BaseModel):
    """Base of every declaration: unknown keys are errors, values are checked on assignment."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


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
        else:
            out += f".{part}" if out else str(part)
    return out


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
        raise validation_error(exc, file, prefix) from None


def validation_error(exc: ValidationError, file: str | Path, prefix: str = "") -> ScenarioError:
    """Turn a pydantic ValidationError into a ScenarioError naming file, path and cause."""
    errors = exc.errors(include_url=False)
    first = errors[0]
    loc = tuple(p for p in first["loc"] if not (isinstance(p, str) and p.startswith("function-")))
    cause = first["msg"]
    if first["type"] == "missing":
        cause = "required key is missing"
    elif first["type"] == "extra_forbidden":
        cause = "unknown key"
    elif "input" in first and first["type"] not in ("value_error", "assertion_error"):
        cause += f" (got {first['input']!r})"
    if len(errors) > 1:
        cause += f" [and {len(errors) - 1} more error(s)]"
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
        if path.is_file():
            return path.resolve()
    from wbc.errors import UnknownName

    kind = {"robots": "robot", "tasks": "stack", "scenarios": "scenario"}.get(folder, folder)
    raise UnknownName(kind, name_or_path, bundled_names(folder))
