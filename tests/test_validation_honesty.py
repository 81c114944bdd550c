"""Honest validation (issue 21): what a declaration says is what runs, or it is refused.

- A YAML boolean is never a number (pydantic would take ``true`` as 1): every numeric field of
  every declaration model, and every number of every bundled file set to ``true``, is refused
  with ``expected a number [unit], got a boolean (true)``.
- A positive value too near zero (``period: 1e-320``) is refused with the least meaningful
  value and its unit, and a circle faster than half the control rate is refused.
- ``initial.q`` outside the joint limits is refused, naming the joint, its value and limits.
- The options of every solver named in ``solver_options`` are checked, whichever is selected.
- A message about a value given on the command line names the flag, not the scenario file.
- A path is a path: ``robots/ur5.yaml`` never falls back to the bundled ``ur5``, and the
  scenario a run writes re-runs from any working directory with the same robot and ticks.
- Every error of a declaration is shown; "did you mean" ignores case.
"""

from __future__ import annotations

import copy
import types
import typing
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import BaseModel, ValidationError

from wbc.bundled import bundled_dir, bundled_names
from wbc.core.declaration import Declaration
from wbc.core.errors import MAX_ERRORS, OverrideError, ScenarioError, UnknownName
from wbc.core.spec import (
    MIN_POSITIVE,
    MIN_TIME,
    DeclarationNotFound,
    Spec,
    load_yaml,
    number_problem,
    resolve_any_declaration,
    resolve_named_file,
    unit_of,
    validate,
)
from wbc.model.robot import RobotModel, RobotSpec, load_robot
from wbc.runs.scenario import MIN_PLANT_DT, available_scenarios, load_scenario
from wbc.runs.session import Session

BOOLEAN = r"got a boolean \(true\)"


# -- the models: every numeric field ----------------------------------------------------------
def _all_models() -> list[type[BaseModel]]:
    """Every declaration model, the registered tasks', updaters', solvers' and servos' too."""
    from wbc.control.tasks import TASKS
    from wbc.control.updaters import UPDATERS
    from wbc.model.servos import SERVOS
    from wbc.model.tool_shape import TOOL_SHAPES
    from wbc.solvers import SOLVERS

    for registry in (TASKS, UPDATERS, SOLVERS, SERVOS, TOOL_SHAPES):
        registry.items()  # imports the lazy entries

    def below(cls: type) -> list[type]:
        return [c for sub in cls.__subclasses__() for c in (sub, *below(sub))]

    return sorted(set(below(Declaration)), key=lambda c: f"{c.__module__}.{c.__qualname__}")


def _strip(annotation):
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _kinds(annotation) -> set:
    annotation = _strip(annotation)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return {k for a in typing.get_args(annotation) for k in _kinds(a)}
    return {annotation}


def _is_numeric(annotation) -> bool:
    """A number, or a list or tuple of numbers, and no boolean."""
    kinds = _kinds(annotation)
    if bool in kinds:
        return False
    for kind in kinds:
        if kind in (int, float):
            return True
        if typing.get_origin(kind) in (list, tuple) and any(
            _kinds(a) & {int, float} for a in typing.get_args(kind) if a is not Ellipsis
        ):
            return True
    return False


NUMERIC_FIELDS = [
    pytest.param(model, name, id=f"{model.__name__}.{name}")
    for model in _all_models()
    for name, field in model.model_fields.items()
    if _is_numeric(field.annotation)
]


def _refused(model: type[BaseModel], data: dict) -> str:
    """The message a declaration of ``model`` holding ``data`` gets (a Spec or inside one)."""
    if issubclass(model, Spec):
        with pytest.raises(ValidationError) as info:
            model.model_validate(data)
        errors = [e for e in info.value.errors() if e["type"] == "declaration_value"]
        assert errors, info.value
        return errors[0]["msg"]
    found = number_problem(model, data)  # what a Spec holding it runs
    assert found is not None, f"{model.__name__} accepted {data}"
    return found[1]


def test_the_walk_finds_every_numeric_field():
    assert len(NUMERIC_FIELDS) > 150  # 62 cases of the issue are among them


@pytest.mark.parametrize(("model", "name"), NUMERIC_FIELDS)
def test_a_boolean_is_not_a_number_in_any_field(model, name):
    field = model.model_fields[name]
    message = _refused(model, {name: True})
    unit = unit_of(field.description)
    assert message.startswith("expected a")
    assert message.endswith("got a boolean (true)")
    if unit:
        assert f"[{unit}]" in message


LIST_FIELDS = [
    case
    for case in NUMERIC_FIELDS
    if any(
        typing.get_origin(k) in (list, tuple)
        for k in _kinds(case.values[0].model_fields[case.values[1]].annotation)
    )
]


@pytest.mark.parametrize(("model", "name"), LIST_FIELDS)
def test_a_boolean_is_not_a_number_in_any_list(model, name):
    message = _refused(model, {name: [0.0, True]})
    assert message.endswith("got a boolean (true)")


def _leaves(value, path=()):
    """Dotted places of the numbers (not booleans) in a YAML value."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [path]
    if isinstance(value, dict):
        return [leaf for k, v in value.items() for leaf in _leaves(v, (*path, k))]
    if isinstance(value, list):
        return [leaf for i, v in enumerate(value) for leaf in _leaves(v, (*path, i))]
    return []


def _dotted(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _scenario_cases():
    """One bundled scenario's number per key (the fuzzer's cases), with its dotted place."""
    seen, cases = set(), []
    for name in available_scenarios():
        for path in _leaves(load_scenario(name).raw):
            key = tuple(p for p in path if isinstance(p, str))
            if key not in seen:
                seen.add(key)
                cases.append(pytest.param(name, _dotted(path), id=f"{name}:{_dotted(path)}"))
    return cases


@pytest.mark.parametrize(("name", "place"), _scenario_cases())
def test_true_for_any_number_of_a_bundled_scenario_is_refused(name, place):
    with pytest.raises(OverrideError, match=BOOLEAN) as info:
        load_scenario(name, [f"{place}=true"])
    assert str(info.value).startswith(f"--set {place}=true: {place}")


def _robot_cases():
    seen, cases = set(), []
    for name in bundled_names("robots"):
        for path in _leaves(load_yaml(bundled_dir("robots") / f"{name}.yaml")):
            key = tuple(p for p in path if isinstance(p, str))
            if key not in seen:
                seen.add(key)
                cases.append(pytest.param(name, path, id=f"{name}:{_dotted(path)}"))
    return cases


@pytest.mark.parametrize(("name", "path"), _robot_cases())
def test_true_for_any_number_of_a_bundled_robot_is_refused(name, path):
    data = copy.deepcopy(load_yaml(bundled_dir("robots") / f"{name}.yaml"))
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = True
    with pytest.raises(ScenarioError, match=BOOLEAN) as info:
        validate(RobotSpec, data, "robot.yaml")
    assert info.value.path == _dotted(path)


def test_the_reproductions_of_the_issue(tmp_path):
    text = (bundled_dir("scenarios") / "free_space_circle.yaml").read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("duration: 20.0", "duration: true"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: duration: expected a number [s], got a boolean (true)"
    robot = load_yaml(bundled_dir("robots") / "ur5.yaml")
    robot["tool"]["translation"] = True
    with pytest.raises(ScenarioError, match=r"tool.translation: expected a list of numbers \[m\]"):
        validate(RobotSpec, robot, "ur5.yaml")
    robot["tool"]["translation"] = [0.0, 0.0, True]
    with pytest.raises(ScenarioError, match=r"tool.translation\[2\]: expected a number \[m\]"):
        validate(RobotSpec, robot, "ur5.yaml")
    robot = load_yaml(bundled_dir("robots") / "panda.yaml")
    robot["tool"]["shape"]["size_x"] = True
    with pytest.raises(ScenarioError, match=r"tool.shape.size_x: expected a number \[m\]"):
        validate(RobotSpec, robot, "panda.yaml")


def test_booleans_where_booleans_belong_are_kept():
    scenario = load_scenario("free_space_circle", ["plant.friction=false"])
    assert scenario.spec.plant.friction is False


# -- tiny values ---------------------------------------------------------------------------------
POSITIVE_FLOATS = [
    pytest.param(model, name, id=f"{model.__name__}.{name}")
    for model in _all_models()
    for name, field in model.model_fields.items()
    if float in _kinds(field.annotation)
    and any(getattr(m, "gt", None) == 0 for m in field.metadata)
]


@pytest.mark.parametrize(("model", "name"), POSITIVE_FLOATS)
def test_a_subnormal_positive_value_is_refused(model, name):
    message = _refused(model, {name: 1e-320})
    unit = unit_of(model.model_fields[name].description)
    if unit == "s":
        assert message == "1e-320 s is shorter than 1e-06 s, the shortest plant step: no step " \
            "of the simulation resolves it"  # fmt: skip
    elif unit and unit != "-":
        assert message.startswith(f"1e-320 {unit} is below 1e-09 {unit}")
    else:
        assert message.startswith("1e-320 is a subnormal number")


@pytest.mark.parametrize(("model", "name"), POSITIVE_FLOATS)
def test_the_least_value_passes_the_check(model, name):
    unit = unit_of(model.model_fields[name].description)
    least = MIN_TIME if unit == "s" else MIN_POSITIVE if unit and unit != "-" else 1e-300
    assert number_problem(model, {name: least}) is None


def test_the_shortest_time_is_the_shortest_plant_step():
    assert MIN_TIME == MIN_PLANT_DT


def test_the_period_of_the_issue_is_refused_before_it_gives_nan(tmp_path):
    text = (bundled_dir("scenarios") / "free_space_circle.yaml").read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("period: 10.0", "period: 1e-320"))  # YAML reads a text
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == (
        f"{path}: references.path.period: 1e-320 s is shorter than 1e-06 s, the shortest plant "
        "step: no step of the simulation resolves it"
    )


def test_a_circle_faster_than_half_the_control_rate_is_refused():
    with pytest.raises(OverrideError) as info:
        load_scenario("free_space_circle", ["references.path.period=0.03"])
    assert str(info.value) == (
        "--set references.path.period=0.03: references.path.period: 0.03 s is shorter than two "
        "control periods (2/50 Hz = 0.04 s): sampled at 50 Hz the circle is aliased"
    )
    assert load_scenario("free_space_circle", ["references.path.period=0.04"])


# -- initial.q, solver options -------------------------------------------------------------------
def test_a_configuration_outside_the_limits_names_the_joint(panda):
    q = panda.q_home.copy()
    q[3] = panda.q_max[3] + 0.01
    with pytest.raises(ScenarioError) as info:
        panda.check_configuration(q, "s.yaml", "initial.q")
    assert str(info.value) == (
        f"s.yaml: initial.q[3]: joint panda_joint4 at {q[3]:.6g} rad is outside its position "
        f"limits [{panda.q_min[3]:.6g}, {panda.q_max[3]:.6g}] rad"
    )
    with pytest.raises(ScenarioError, match=r"initial.q: expected 7 values .*got 6"):
        panda.check_configuration(q[:6], "s.yaml", "initial.q")
    assert np.array_equal(
        panda.check_configuration(panda.q_home, "s.yaml", "initial.q"), q * 0 + panda.q_home
    )


def test_initial_q_outside_the_limits_is_refused_by_validation(panda):
    q = [float(v) for v in panda.q_home]
    q[3] = float(panda.q_max[3]) + 0.01
    scenario = load_scenario("free_space_circle", [f"initial.q={q}"])
    with pytest.raises(
        ScenarioError, match=r"initial.q\[3\]: joint panda_joint4 at .* rad is outside"
    ):
        Session(scenario)


def test_wbc_validate_refuses_initial_q_outside_the_limits(panda, tmp_path, capsys):
    from wbc.cli.main import main

    q = [float(v) for v in panda.q_home]
    q[3] = float(panda.q_max[3]) + 0.01
    assert main(["validate", "free_space_circle", "--set", f"initial.q={q}"]) == 2
    err = capsys.readouterr().err
    assert "initial.q[3]: joint panda_joint4" in err and len(err.strip().splitlines()) == 1


def test_wbc_validate_takes_bundled_names(capsys):
    from wbc.cli.main import main

    for name, kind in (("free_space_circle", "scenario"), ("panda", "robot")):
        assert main(["validate", name]) == 0
        assert f"valid {kind}" in capsys.readouterr().out
    assert main(["validate", "free_space_circel"]) == 2
    assert "did you mean" in capsys.readouterr().err


def test_the_options_of_a_solver_not_selected_are_checked(tmp_path):
    text = (bundled_dir("scenarios") / "free_space_circle.yaml").read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("{weighted: {backend: compiled}}", "{weighted: {bogus: 1}}"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)  # the solver is hqp
    assert str(info.value).startswith(
        f"{path}: controller.solver_options.weighted.bogus: unknown option of solver 'weighted'"
    )
    with pytest.raises(OverrideError, match=r"^--set controller.solver_options.nullspace.x=1: "):
        load_scenario("free_space_circle", ["controller.solver_options.nullspace.x=1"])


# -- messages name the flag ----------------------------------------------------------------------
def test_a_bad_set_value_names_the_flag_not_the_bundled_file():
    with pytest.raises(OverrideError) as info:
        load_scenario("free_space_circle", ["controller.rate=5"])
    assert str(info.value) == (
        "--set controller.rate=5: controller.rate: unknown key (did you mean 'rate_hz'?)"
    )
    assert info.value.file != "<override>"  # a value, not a place that does not exist
    with pytest.raises(OverrideError) as info:
        load_scenario("free_space_circle", ["controller.rate_hz=-5"])
    assert str(info.value) == (
        "--set controller.rate_hz=-5: controller.rate_hz: Input should be greater than 0 (got -5)"
    )
    with pytest.raises(OverrideError) as info:
        load_scenario("free_space_circle", ["controller.stack.levels[0].tasks[0].kp=true"])
    assert str(info.value) == (
        "--set controller.stack.levels[0].tasks[0].kp=true: "
        "controller.stack.levels[0].tasks[0].kp: expected a number [1/s^2], got a "
        "boolean (true)"
    )


def test_a_place_that_does_not_exist_stays_an_override_error():
    with pytest.raises(OverrideError) as info:
        load_scenario("free_space_circle", ["controller..rate_hz=5"])
    assert info.value.file == "<override>"
    assert str(info.value) == "--set controller..rate_hz=5: cannot parse path segment ''"


def test_an_error_of_a_combination_says_which_flags_took_part():
    with pytest.raises(ScenarioError) as info:
        load_scenario("free_space_circle", ["controller.rate_hz=7"])
    assert str(info.value).endswith(
        "the control period 1/7 Hz must be a whole number of plant steps of 0.001 s, not "
        "142.857 (with --set controller.rate_hz=7)"
    )


@pytest.mark.parametrize(
    ("solver", "hint"), [("qp", "hqp"), ("HQP", "hqp"), ("Weighted", "weighted")]
)
def test_a_bad_solver_flag_names_the_flag(solver, hint):
    with pytest.raises(OverrideError) as info:
        load_scenario("free_space_circle", solver=solver)
    assert str(info.value) == (
        f"--solver {solver}: controller.solver: unknown solver {solver!r} (did you mean "
        f"{hint!r}?); known: hqp, nullspace, weighted"
    )


def test_the_solver_flag_selects_the_solver():
    scenario = load_scenario("free_space_circle", solver="weighted")
    assert scenario.spec.controller.solver == "weighted"
    assert yaml.safe_load(scenario.to_yaml())["controller"]["solver"] == "weighted"


def test_did_you_mean_ignores_case():
    assert "(did you mean 'hqp'?)" in str(UnknownName("solver", "HQP", ["hqp", "nullspace"]))


# -- every error shown ---------------------------------------------------------------------------
def test_every_error_of_a_declaration_is_shown(tmp_path):
    text = (bundled_dir("scenarios") / "free_space_circle.yaml").read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("duration: 20.0", "duraton: 20.0"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).splitlines() == [
        f"{path}: duraton: unknown key (did you mean 'duration'?)",
        f"{path}: duration: required key is missing",
    ]
    assert "more error" not in str(info.value)


def test_many_errors_are_counted_past_the_first_few():
    data = {f"k{i}": i for i in range(MAX_ERRORS + 5)}
    with pytest.raises(ScenarioError) as info:
        validate(RobotSpec, data, "r.yaml")
    lines = str(info.value).splitlines()
    assert len(lines) == MAX_ERRORS + 1
    assert lines[-1] == f"r.yaml: and {len(info.value.errors) - MAX_ERRORS} more error(s)"
    assert len(info.value.errors) > MAX_ERRORS  # all of them reachable


# -- a path is a path ----------------------------------------------------------------------------
def test_a_path_under_a_bundled_folder_name_is_not_the_bundled_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for text, folder in (
        ("robots/ur5.yaml", "robots"),
        ("tasks/free_space.yaml", "tasks"),
        ("scenarios/free_space_circle.yaml", "scenarios"),
        ("ur5.yaml", "robots"),
    ):
        with pytest.raises(DeclarationNotFound, match="file not found"):
            resolve_named_file(text, folder)
    assert resolve_named_file("ur5", "robots") == bundled_dir("robots") / "ur5.yaml"
    with pytest.raises(
        ScenarioError, match=r"^--set robot=robots/ur5\.yaml: robot: robot file not found"
    ):
        load_scenario("free_space_circle", ["robot=robots/ur5.yaml"])


def _my_arm(folder: Path) -> Path:
    """The bundled UR5 as a user's own file, with another home: ``folder/robots/ur5.yaml``."""
    data = load_yaml(bundled_dir("robots") / "ur5.yaml")
    data["home"] = [0.1, -1.8, 1.8, -1.5, -1.6, 0.1]
    (folder / "robots").mkdir(parents=True)
    path = folder / "robots" / "ur5.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _first_ticks(scenario, ticks: int = 5) -> dict[str, np.ndarray]:
    session = Session(scenario)
    session.reset()
    for _ in range(ticks):
        assert session.step()
    columns = session.log.columns().items()
    return {k: np.array(v) for k, v in columns if not k.endswith("_us")}  # not the timings


def test_a_written_scenario_reruns_from_anywhere_with_the_same_robot(tmp_path, monkeypatch):
    project = tmp_path / "project"
    robot = _my_arm(project)
    (project / "s.yaml").write_text(
        "extends: free_space_circle\nname: mine\nrobot: robots/ur5.yaml\nduration: 0.5\n"
    )
    monkeypatch.chdir(project)
    scenario = load_scenario("s.yaml")
    assert Path(scenario.spec.robot) == robot.resolve()
    written = tmp_path / "run" / "scenario.yaml"
    written.parent.mkdir()
    written.write_text(scenario.to_yaml())
    monkeypatch.chdir(tmp_path)  # another folder, where robots/ur5.yaml is not
    again = load_scenario(written)
    assert again.spec.robot == scenario.spec.robot
    assert isinstance(again.raw["controller"]["stack"], dict)  # the stack inline
    assert np.array_equal(Session(again).q0, load_robot(str(robot)).q_home)
    first, second = _first_ticks(scenario), _first_ticks(again)
    assert first.keys() == second.keys()
    for key in first:
        assert np.array_equal(first[key], second[key], equal_nan=True), key


def test_a_path_in_a_base_scenario_is_relative_to_the_base(tmp_path, monkeypatch):
    base_dir = tmp_path / "base"
    robot = _my_arm(base_dir)
    (base_dir / "base.yaml").write_text(
        "extends: free_space_circle\nname: base\nrobot: robots/ur5.yaml\n"
    )
    child = tmp_path / "child" / "child.yaml"
    child.parent.mkdir()
    child.write_text("extends: ../base/base.yaml\nname: child\n")
    monkeypatch.chdir(tmp_path)
    assert Path(load_scenario(child).spec.robot) == robot.resolve()


def test_a_bundled_robot_stays_a_bundled_name():
    assert load_scenario("free_space_circle").raw["robot"] == "panda"


# -- resolve_any_declaration (wbc validate NAME) -------------------------------------------------
def test_any_declaration_by_bundled_name_or_path(tmp_path, monkeypatch):
    assert resolve_any_declaration("free_space_circle") == (
        bundled_dir("scenarios") / "free_space_circle.yaml"
    )
    assert resolve_any_declaration("free_space") == bundled_dir("tasks") / "free_space.yaml"
    assert resolve_any_declaration("panda") == bundled_dir("robots") / "panda.yaml"
    # a name both a scenario and a stack is the scenario, unless the kind is given
    both = set(bundled_names("scenarios")) & set(bundled_names("tasks"))
    for name in both:
        assert resolve_any_declaration(name).parent == bundled_dir("scenarios")
        assert resolve_any_declaration(name, "tasks").parent == bundled_dir("tasks")
    with pytest.raises(UnknownName) as info:
        resolve_any_declaration("free_space_circel")
    assert "(did you mean 'free_space_circle'?)" in str(info.value)
    assert str(info.value).startswith("unknown scenario, stack or robot 'free_space_circel'")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.yaml").write_text("name: x\n")
    assert resolve_any_declaration("mine.yaml") == (tmp_path / "mine.yaml").resolve()
    with pytest.raises(
        DeclarationNotFound, match=r"declaration file not found: 'scenarios/x\.yaml'"
    ):
        resolve_any_declaration("scenarios/x.yaml")


def test_robot_model_keeps_its_home_check(tmp_path):
    data = load_yaml(bundled_dir("robots") / "ur5.yaml")
    data["home"][1] = 7.0
    data["urdf"] = data["urdf"]
    with pytest.raises(
        ScenarioError, match=r"home\[1\]: joint shoulder_lift_joint at 7 rad is outside"
    ):
        RobotModel(validate(RobotSpec, data, "ur5.yaml"), bundled_dir("robots") / "ur5.yaml")


def test_a_path_given_by_a_flag_is_read_from_the_current_folder(tmp_path, monkeypatch):
    robot = _my_arm(tmp_path)
    monkeypatch.chdir(tmp_path)
    scenario = load_scenario("free_space_circle", ["robot=robots/ur5.yaml"])
    assert Path(scenario.spec.robot) == robot.resolve()
    # not the bundled robots/ur5.yaml beside the bundled scenario
    (tmp_path / "a" / "b").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "a" / "b")
    with pytest.raises(OverrideError, match=r"robot file not found: '\.\./robots/ur5\.yaml'"):
        load_scenario("free_space_circle", ["robot=../robots/ur5.yaml"])
