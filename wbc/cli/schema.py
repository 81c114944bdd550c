"""JSON Schemas of the declaration files (scenario, stack, robot), generated from their models.

Editors read them to complete and check a YAML file as it is typed (the YAML language server's
``# yaml-language-server: $schema=...`` first line). Everything comes from the pydantic models
and the registries: a field added to a spec, or a task, updater, solver, formulation or tool
shape registered, is in the schema the next time it is generated (``wbc schema --out schemas``
in a checkout; a test fails while the shipped files differ from the generated ones).

The models leave a few places as plain mappings or strings that wbc resolves by a registered
name (a stack's task entries, a scenario's updaters, solver options, a tool's shape); the
schema links each to what it stands for:

- a task or an updater entry is selected by its ``type``: ``type`` is one of the registered
  names, and an ``if``/``then`` per name applies that entry's parameters, so that an editor
  completes the parameters of the type written and a misspelt one is an error;
- ``controller.stack`` is a stack name, a path, or an inline stack;
- ``controller.solver_options`` holds one mapping of options per solver name;
- a solver, a formulation or a tool shape's ``kind`` is one of the registered names.

The dialect is JSON Schema draft-07, the newest one the YAML language server and the JSON
language service of common editors support in full. A scenario that ``extends`` another one
may leave out what its base gives (and give only part of a mapping): it is checked against the
same schema without required keys, except inside lists, which replace the base's whole.
Checks that need more than one value (the control period a whole number of plant steps, a
robot's number of joints) are left to ``wbc validate``.
"""

from __future__ import annotations

import argparse
import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic.json_schema import GenerateJsonSchema, models_json_schema

from wbc.core.errors import WbcError

__all__ = [
    "DIALECT",
    "FOLDER_KINDS",
    "SCHEMA_KINDS",
    "build_schemas",
    "bundled_schema_path",
    "schema_file_name",
    "schema_line",
    "schema_text",
    "write_schemas",
]

DIALECT = "http://json-schema.org/draft-07/schema#"
"""The JSON Schema dialect of the generated schemas."""
SCHEMA_KINDS = ("scenario", "stack", "robot")
"""The kinds of declaration file that have a schema."""
FOLDER_KINDS = {"scenarios": "scenario", "tasks": "stack", "robots": "robot"}
"""Bundled folder -> the kind of its files."""
_PREFIX = "#/definitions/"
_REF = _PREFIX + "{model}"
_VALUES = ("default", "const", "enum", "examples")
"""Keywords whose value is data, not a schema."""
_FILE_KEYS_SCHEMA = {
    "extends": {
        "type": "string",
        "description": "the scenario (a bundled name or a path) this one starts from; a "
        "mapping given here is laid over the base's key by key, anything else replaces it",
    },
    "overrides": {
        "type": "array",
        "items": {"type": "string", "pattern": "^[^=]+="},
        "description": "dotted.path=value assignments (the syntax of --set), applied after "
        "the base's own; they reach inside lists and the stack",
    },
}
"""The keys of a scenario file resolved before it is validated (``wbc.runs.scenario.FILE_KEYS``)."""


class _Generator(GenerateJsonSchema):
    """Pydantic's generator without the titles it makes from field names ("Rate Hz")."""

    def field_title_should_be_set(self, schema: Any) -> bool:
        """Never: a key's name is its title."""
        return False


def schema_file_name(kind: str) -> str:
    """The file name of a kind's schema, e.g. ``scenario.schema.json``."""
    if kind not in SCHEMA_KINDS:
        raise ValueError(f"no schema of kind {kind!r}; known: {', '.join(SCHEMA_KINDS)}")
    return f"{kind}.schema.json"


def schema_line(kind: str) -> str:
    """The first line of a bundled YAML file of ``kind``: its schema, relative to the file.

    The schemas are the package ``wbc.bundled.schemas``, a sibling of the bundled folders both
    in a checkout (``schemas/`` beside ``robots/``) and in an installed package
    (``wbc/bundled/schemas`` beside ``wbc/bundled/robots``), so one relative path serves both.
    """
    return f"# yaml-language-server: $schema=../schemas/{schema_file_name(kind)}"


def bundled_schema_path(kind: str) -> Path:
    """The shipped schema of ``kind`` (a file of the package ``wbc.bundled.schemas``)."""
    import importlib.resources

    return Path(str(importlib.resources.files("wbc.bundled.schemas"))) / schema_file_name(kind)


def _models() -> dict[str, Any]:
    """The models and registries the schemas are made of.

    Imported when called: they bring Pinocchio and the solvers' backends.
    """
    from wbc.control.formulation import FORMULATIONS
    from wbc.control.stack import LevelSpec, StackSpec
    from wbc.control.tasks import TASKS
    from wbc.control.updaters import UPDATERS
    from wbc.model.robot import RobotSpec, ToolSpec
    from wbc.model.tool_shape import TOOL_SHAPES, ToolShapeSpec
    from wbc.runs.scenario import FILE_KEYS, ControllerSpec, ScenarioSpec
    from wbc.solvers import SOLVERS

    if set(FILE_KEYS) != set(_FILE_KEYS_SCHEMA):
        raise RuntimeError(f"scenario file keys {FILE_KEYS} have no schema here: add them")
    return {
        "scenario": ScenarioSpec,
        "stack": StackSpec,
        "robot": RobotSpec,
        "level": LevelSpec,
        "controller": ControllerSpec,
        "tool": ToolSpec,
        "tool_shape": ToolShapeSpec,
        "tasks": TASKS,
        "updaters": UPDATERS,
        "solvers": SOLVERS,
        "formulations": FORMULATIONS,
        "tool_shapes": TOOL_SHAPES,
    }


def _ref(name: str) -> dict[str, str]:
    return {"$ref": _REF.format(model=name)}


def _select_by(key: str, refs: dict[str, str], what: str | None = None) -> dict[str, Any]:
    """A mapping whose ``key`` (one of ``refs``) selects its schema: one ``if``/``then`` each.

    Unlike a ``oneOf``, the chosen branch alone is checked, so an editor completes and
    reports against the parameters of the name written.
    """
    names: dict[str, Any] = {"enum": list(refs)}
    if what:
        names["description"] = what
    return {
        "type": "object",
        "required": [key],
        "properties": {key: names},
        "allOf": [
            {
                "if": {"properties": {key: {"const": name}}, "required": [key]},
                "then": {"$ref": ref},
            }
            for name, ref in refs.items()
        ],
    }


def _typed_entry(registry: Any, def_of: Callable[[type[BaseModel]], str]) -> dict[str, Any]:
    """A task or updater entry: its ``type``, a registered name, selects its parameters."""
    refs = {name: _REF.format(model=def_of(cls.Params)) for name, cls in registry.items()}
    schema = _select_by("type", refs, f"registered {registry.kind}")
    schema["description"] = f"a {registry.kind}: its 'type' selects its parameters"
    return schema


def _tidy(node: Any) -> Any:
    """Pydantic's tagged unions as :func:`_select_by`; defaults that are whole models left out.

    A model's default is the defaults of its own keys, which its schema already shows.
    """
    if isinstance(node, list):
        return [_tidy(item) for item in node]
    if not isinstance(node, dict):
        return node
    out = {k: v if k in _VALUES else _tidy(v) for k, v in node.items()}
    tag = out.get("discriminator")
    if "oneOf" in out and isinstance(tag, dict) and "mapping" in tag:
        del out["oneOf"], out["discriminator"]
        out = {**_select_by(tag["propertyName"], dict(sorted(tag["mapping"].items()))), **out}
    if isinstance(out.get("default"), dict) and ("$ref" in out or "allOf" in out):
        del out["default"]
    return out


def _property(defs: dict, def_name: str, model: type[BaseModel], field: str) -> dict[str, Any]:
    """The schema of ``field`` in the definition of ``model`` (to link it)."""
    if field not in model.model_fields:
        raise RuntimeError(f"{model.__name__} has no field {field!r}: update wbc.cli.schema")
    return defs[def_name]["properties"][field]


def _set_items(prop: dict[str, Any], items: dict[str, Any]) -> None:
    """A list's items (kept: its description, default and sizes)."""
    if prop.get("type") != "array":
        raise RuntimeError(f"expected a list schema, got {prop}")
    prop["items"] = items


def _set_object_member(prop: dict[str, Any], schema: dict[str, Any]) -> None:
    """The mapping member of a union (``str | dict``), or a mapping, becomes ``schema``."""
    members = prop.get("anyOf")
    if members is None:
        if prop.get("type") != "object":
            raise RuntimeError(f"expected a mapping schema, got {prop}")
        for key in ("type", "additionalProperties"):
            prop.pop(key, None)
        prop.update(schema)
        return
    objects = [i for i, m in enumerate(members) if m.get("type") == "object"]
    if len(objects) != 1:
        raise RuntimeError(f"expected one mapping in the union, got {prop}")
    members[objects[0]] = schema


def _set_names(prop: dict[str, Any], names: list[str]) -> None:
    """A string that must be one of the registered ``names``."""
    if prop.get("type") != "string":
        raise RuntimeError(f"expected a string schema, got {prop}")
    prop["enum"] = names


def _definitions() -> dict[str, Any]:
    """Every definition the three schemas use, the registered names linked in."""
    m = _models()
    models = [m[k] for k in ("scenario", "stack", "robot", "level", "controller", "tool")]
    models.append(m["tool_shape"])
    for registry, attribute in (
        ("tasks", "Params"),
        ("updaters", "Params"),
        ("solvers", "Options"),
    ):
        for _, cls in m[registry].items():
            if getattr(cls, attribute) not in models:
                models.append(getattr(cls, attribute))
    refs, top = models_json_schema(
        [(model, "validation") for model in models],
        ref_template=_REF,
        schema_generator=_Generator,
    )
    defs = _tidy(top["$defs"])

    def def_of(model: type[BaseModel]) -> str:
        return refs[(model, "validation")]["$ref"][len(_PREFIX) :]

    defs["TaskEntry"] = _typed_entry(m["tasks"], def_of)
    defs["UpdaterEntry"] = _typed_entry(m["updaters"], def_of)
    stack, level, controller = m["stack"], m["level"], m["controller"]
    tool, shape = m["tool"], m["tool_shape"]

    def prop(model: type[BaseModel], field: str) -> dict[str, Any]:
        return _property(defs, def_of(model), model, field)

    _set_items(prop(stack, "hard"), _ref("TaskEntry"))
    _set_items(prop(level, "tasks"), _ref("TaskEntry"))
    _set_names(prop(stack, "formulation"), m["formulations"].names())
    _set_object_member(prop(controller, "stack"), _ref(def_of(stack)))
    _set_items(prop(controller, "updaters"), _ref("UpdaterEntry"))
    _set_names(prop(controller, "solver"), m["solvers"].names())
    _set_object_member(
        prop(controller, "solver_options"),
        {
            "type": "object",
            "properties": {name: _ref(def_of(cls.Options)) for name, cls in m["solvers"].items()},
            "additionalProperties": False,
        },
    )
    _set_object_member(prop(tool, "shape"), _ref(def_of(shape)))
    _set_names(prop(shape, "kind"), m["tool_shapes"].names())

    scenario = def_of(m["scenario"])
    whole = copy.deepcopy(defs[scenario])
    whole["properties"] = {**whole["properties"], **copy.deepcopy(_FILE_KEYS_SCHEMA)}
    whole["title"] = "scenario"  # the label an editor gives the whole file's snippet
    defs["ScenarioFile"] = whole
    defs["PartialScenarioFile"] = _partial(defs, "ScenarioFile")
    defs["_roots"] = {"scenario": scenario, "stack": def_of(stack), "robot": def_of(m["robot"])}
    return defs


def _partial(defs: dict[str, Any], name: str) -> dict[str, Any]:
    """A definition laid over a base: no key required, except inside lists (they replace).

    Definitions it refers to outside lists get a partial copy too (``Partial<name>``); a tagged
    union accepts any member that fits (``anyOf``), and a selecting key may come from the base.
    """

    def visit(node: Any) -> Any:
        if isinstance(node, list):
            return [visit(item) for item in node]
        if not isinstance(node, dict):
            return node
        out: dict[str, Any] = {}
        for key, value in node.items():
            if key in ("required", "discriminator"):
                continue
            if key == "$ref" and defs[value[len(_PREFIX) :]].get("type") == "array":
                out[key] = value  # a list: whole entries
            elif key == "$ref":
                target = value[len(_PREFIX) :]
                partial = f"Partial{target}"
                if partial not in defs:
                    defs[partial] = {}  # placeholder: a definition may refer to itself
                    defs[partial] = visit(defs[target])
                out[key] = _REF.format(model=partial)
            elif key == "oneOf":
                out["anyOf"] = visit(value)
            elif key in _VALUES or key in ("if", "items", "additionalItems", "prefixItems"):
                out[key] = value  # values, conditions, lists (a list replaces the base's whole)
            elif key == "properties":
                out[key] = {k: visit(v) for k, v in value.items()}
            else:
                out[key] = visit(value)
        return out

    return visit(defs[name])


def _draft07(node: Any) -> Any:
    """Pydantic's 2020-12 keywords in their draft-07 form (``$ref`` siblings, ``prefixItems``)."""
    if isinstance(node, list):
        return [_draft07(item) for item in node]
    if not isinstance(node, dict):
        return node
    out = {key: _draft07(value) for key, value in node.items()}
    if "prefixItems" in out:
        tail = out.pop("items", None)
        out["items"] = out.pop("prefixItems")
        out["additionalItems"] = tail if tail is not None else False
    if "$ref" in out and len(out) > 1:  # draft-07 ignores the siblings of a $ref
        ref = out.pop("$ref")
        out = {"allOf": [{"$ref": ref}], **out}
    return out


def _reachable(defs: dict[str, Any], root: Any) -> dict[str, Any]:
    """The definitions ``root`` refers to, directly or not, in a stable order."""
    seen: list[str] = []

    def visit(node: Any) -> None:
        if isinstance(node, list):
            for item in node:
                visit(item)
        elif isinstance(node, dict):
            for key, value in node.items():
                if key == "$ref" and isinstance(value, str) and value.startswith(_PREFIX):
                    name = value[len(_PREFIX) :]
                    if name not in seen:
                        seen.append(name)
                        visit(defs[name])
                else:
                    visit(value)

    visit(root)
    return {name: defs[name] for name in sorted(seen)}


def build_schemas() -> dict[str, dict[str, Any]]:
    """The schemas of the scenario, stack and robot files, by kind (JSON-ready mappings)."""
    defs = _definitions()
    roots = defs.pop("_roots")
    titles = {
        "scenario": "wbc scenario (scenarios/*.yaml)",
        "stack": "wbc task stack (tasks/*.yaml)",
        "robot": "wbc robot description (robots/*.yaml)",
    }
    out: dict[str, dict[str, Any]] = {}
    for kind in SCHEMA_KINDS:
        if kind == "scenario":
            body: dict[str, Any] = {
                "description": defs[roots[kind]].get("description", "")
                + " A file with 'extends' gives only what differs from its base.",
                "if": {"required": ["extends"]},
                "then": _ref("PartialScenarioFile"),
                "else": _ref("ScenarioFile"),
            }
        else:  # the root definition itself, so that editors read it without a $ref
            body = copy.deepcopy(defs[roots[kind]])
            body.pop("title", None)
        schema = {"$schema": DIALECT, "title": titles[kind], **body}
        schema["definitions"] = _reachable(defs, body)
        out[kind] = _draft07(schema)
    return out


def schema_text(schema: dict[str, Any]) -> str:
    """A schema as the text of its file (stable: the same models give the same bytes)."""
    return json.dumps(schema, indent=2, ensure_ascii=False) + "\n"


def write_schemas(out_dir: str | Path) -> list[Path]:
    """Write ``<kind>.schema.json`` of every kind into ``out_dir`` (created if needed).

    Raises:
        WbcError: the folder cannot be created or a file cannot be written.
    """
    out = Path(out_dir)
    schemas = build_schemas()
    written = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        for kind, schema in schemas.items():
            path = out / schema_file_name(kind)
            path.write_text(schema_text(schema), encoding="utf-8")
            written.append(path)
    except OSError as exc:
        raise WbcError(f"cannot write the schemas into {out}: {exc.strerror or exc}") from exc
    return written


def _cmd_schema(args: argparse.Namespace) -> int:
    from wbc.core.exit_codes import EXIT_OK

    for path in write_schemas(args.out):
        print(path)
    return EXIT_OK
