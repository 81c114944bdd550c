"""The JSON Schemas of the declaration files: fresh, valid, and as strict as ``wbc validate``."""

import copy

import jsonschema
import pytest
import yaml

from wbc.bundled import KINDS, bundled_dir, bundled_names
from wbc.cli.main import main
from wbc.cli.schema import (
    FOLDER_KINDS,
    SCHEMA_KINDS,
    build_schemas,
    bundled_schema_path,
    schema_file_name,
    schema_line,
    schema_text,
)
from wbc.control.tasks import TASKS
from wbc.control.updaters import UPDATERS
from wbc.core.spec import load_yaml
from wbc.solvers import SOLVERS

BUNDLED = [(folder, name) for folder in KINDS for name in bundled_names(folder)]


@pytest.fixture(scope="module")
def schemas():
    return build_schemas()


@pytest.fixture(scope="module")
def validators(schemas):
    return {kind: jsonschema.Draft7Validator(schema) for kind, schema in schemas.items()}


def leaf_errors(validator, data):
    """Every error, those inside if/then and anyOf branches included, as (path, message)."""
    out, todo = [], list(validator.iter_errors(data))
    while todo:
        e = todo.pop()
        out.append((".".join(str(p) for p in e.absolute_path), e.message))
        todo += e.context or []
    return out


def test_the_shipped_schemas_are_the_generated_ones(schemas):
    for kind in SCHEMA_KINDS:
        shipped = bundled_schema_path(kind).read_text(encoding="utf-8")
        assert shipped == schema_text(schemas[kind]), (
            f"{schema_file_name(kind)} is stale: regenerate with `wbc schema --out schemas`"
        )


def test_the_schemas_are_draft07_and_stable(schemas):
    for schema in schemas.values():
        jsonschema.Draft7Validator.check_schema(schema)
        assert schema["$schema"] == "http://json-schema.org/draft-07/schema#"
    assert {k: schema_text(s) for k, s in build_schemas().items()} == {
        k: schema_text(s) for k, s in schemas.items()
    }


def test_wbc_schema_writes_the_shipped_files(tmp_path, capsys):
    assert main(["schema", "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out.splitlines()
    written = [tmp_path / "out" / schema_file_name(kind) for kind in SCHEMA_KINDS]
    assert printed == [str(path) for path in written]
    for kind, path in zip(SCHEMA_KINDS, written, strict=True):
        assert path.read_text() == bundled_schema_path(kind).read_text()


def test_wbc_schema_names_a_folder_it_cannot_write(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert main(["schema", "--out", str(tmp_path / "file" / "sub")]) == 2
    assert "cannot write the schemas into" in capsys.readouterr().err


@pytest.mark.parametrize(("folder", "name"), BUNDLED)
def test_every_bundled_file_names_its_schema_on_its_first_line(folder, name):
    path = bundled_dir(folder) / f"{name}.yaml"
    first = path.read_text(encoding="utf-8").splitlines()[0]
    kind = FOLDER_KINDS[folder]
    assert first == schema_line(kind), f"{path}: start it with the line {schema_line(kind)!r}"
    relative = first.split("$schema=", 1)[1]
    assert (path.parent / relative).resolve() == bundled_schema_path(kind).resolve()


@pytest.mark.parametrize(("folder", "name"), BUNDLED)
def test_every_bundled_file_is_valid_against_its_schema(validators, folder, name):
    data = load_yaml(bundled_dir(folder) / f"{name}.yaml")
    assert leaf_errors(validators[FOLDER_KINDS[folder]], data) == []


def test_each_registered_type_gets_its_own_parameters(schemas):
    defs = schemas["stack"]["definitions"]
    entry = defs["TaskEntry"]
    assert entry["properties"]["type"]["enum"] == TASKS.names()
    for branch, (name, cls) in zip(entry["allOf"], TASKS.items(), strict=True):
        assert branch["if"]["properties"]["type"]["const"] == name
        params = defs[branch["then"]["$ref"].rsplit("/", 1)[1]]
        assert set(params["properties"]) == {
            f.alias or k for k, f in cls.Params.model_fields.items()
        }
        assert params["additionalProperties"] is False
    sdefs = schemas["scenario"]["definitions"]
    assert sdefs["UpdaterEntry"]["properties"]["type"]["enum"] == UPDATERS.names()
    options = sdefs["ControllerSpec"]["properties"]["solver_options"]["properties"]
    assert list(options) == SOLVERS.names()


@pytest.mark.parametrize("task", TASKS.names())
def test_a_misspelt_parameter_of_any_task_is_refused(validators, task):
    stack = {"levels": [{"tasks": [{"type": task, "wieght": 1.0}]}]}
    errors = leaf_errors(validators["stack"], stack)
    assert any(p == "levels.0.tasks.0" and "'wieght'" in m for p, m in errors), errors


def _set(data, path, value):
    *parents, last = path
    node = data
    for key in parents:
        node = node[key]
    node[last] = value


def _rename(data, path, new_key):
    *parents, last = path
    node = data
    for key in parents:
        node = node[key]
    node[new_key] = node.pop(last)


# (folder, bundled name, mutation, schema error place, words of `wbc validate`)
CASES = [
    ("scenarios", "free_space_circle", ("rename", ["duration"], "duraton"), "",
     "duraton: unknown key (did you mean 'duration'?)"),
    ("scenarios", "free_space_circle", ("set", ["controller", "rate_hz"], "fast"),
     "controller.rate_hz", "controller.rate_hz: Input should be a valid number"),
    ("scenarios", "free_space_circle", ("set", ["controller", "solver"], "hqpp"),
     "controller.solver", "controller.solver: unknown solver 'hqpp'"),
    ("scenarios", "free_space_circle", ("rename", ["references", "path", "radius"], "radus"),
     "references.path", "references.path.radus: unknown key"),
    ("scenarios", "gierlak2021_depression", ("rename", ["controller", "updaters", 0, "k_n"], "kn"),
     "controller.updaters.0", "kn"),
    ("scenarios", "solanes2018_fsg", ("set", ["controller", "updaters", 0, "mu"], "fast"),
     "controller.updaters.0.mu", "mu: Input should be a valid number"),
    ("scenarios", "solanes2018_asmc_obstacles", ("rename", ["plant", "obstacles", 0, "height"],
     "hieght"), "plant.obstacles.0", "plant.obstacles[0].hieght: unknown key"),
    ("scenarios", "solanes2018_asmc_jacobian_error", ("set", ["duration"], [25]), "duration",
     "duration: Input should be a valid number"),
    ("tasks", "free_space", ("rename", ["levels", 1, "tasks", 0, "kp"], "kpp"),
     "levels.1.tasks.0", "levels[1].tasks[0].kpp: unknown key (did you mean 'kp'?)"),
    ("tasks", "free_space", ("set", ["levels", 1, "tasks", 0, "kp"], "stiff"),
     "levels.1.tasks.0.kp", "levels[1].tasks[0].kp: Input should be a valid number"),
    ("tasks", "hold_pose", ("set", ["hard", 0, "type"], "joint_limit"), "hard.0.type",
     "hard[0].type: unknown task 'joint_limit'"),
    ("robots", "panda", ("rename", ["joint_controller"], "joint_controler"), "",
     "joint_controler: unknown key (did you mean 'joint_controller'?)"),
    ("robots", "ur5", ("set", ["home"], "up"), "home", "home: Input should be a valid list"),
    ("robots", "panda", ("set", ["tool", "shape", "kind"], "balll"), "tool.shape.kind",
     "tool.shape.kind: unknown tool shape 'balll'"),
]  # fmt: skip


@pytest.mark.parametrize(("folder", "name", "mutation", "place", "words"), CASES)
def test_a_misspelt_key_or_a_wrong_type_is_refused_by_both(
    validators, tmp_path, capsys, folder, name, mutation, place, words
):
    data = load_yaml(bundled_dir(folder) / f"{name}.yaml")
    assert leaf_errors(validators[FOLDER_KINDS[folder]], data) == []
    bad = copy.deepcopy(data)
    how, path, value = mutation
    (_rename if how == "rename" else _set)(bad, path, value)
    errors = leaf_errors(validators[FOLDER_KINDS[folder]], bad)
    key = str(value) if how == "rename" else str(path[-1])
    assert any(p == place and (how == "set" or f"'{key}'" in m) for p, m in errors), errors
    file = tmp_path / f"{name}.yaml"
    file.write_text(yaml.safe_dump(bad, sort_keys=False))
    assert main(["validate", str(file)]) == 2
    err = capsys.readouterr().err
    assert str(file) in err and words in err, err


def test_a_scenario_that_extends_another_needs_only_what_differs(validators):
    partial = {"extends": "free_space_circle", "name": "x", "plant": {"sensor": {}}}
    assert leaf_errors(validators["scenario"], partial) == []
    assert any(p == "" and "'robot'" in m for p, m in leaf_errors(validators["scenario"], {}))
    # inside a list an entry is whole (it replaces the base's list): its type is required
    partial["controller"] = {"updaters": [{"task": "force_equality"}]}
    errors = leaf_errors(validators["scenario"], partial)
    assert any(p == "controller.updaters.0" and "'type'" in m for p, m in errors), errors
