"""Bad input: one clear message naming file, path and cause; exit code 2; no traceback."""

from pathlib import Path

import pytest
import yaml

from wbc.cli.main import main

BASE = {
    "name": "bad",
    "robot": "panda",
    "duration": 1.0,
    "controller": {
        "rate_hz": 50,
        "solver": "hqp",
        "stack": {"levels": [{"tasks": [{"type": "posture", "kp": 1.0, "kv": 0.5}]}]},
    },
}


def _write(tmp_path, doc, name="scenario.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return path


def _validate(capsys, path, *extra):
    code = main(["validate", str(path), *extra])
    err = capsys.readouterr().err
    return code, err


def _bad(**changes):
    import copy

    doc = copy.deepcopy(BASE)
    for dotted, value in changes.items():
        node = doc
        keys = dotted.split("__")
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        if value is KeyError:
            del node[last]
        elif last.isdigit():
            node[int(last)] = value
        else:
            node[last] = value
    return doc


def test_valid_scenario_passes(tmp_path, capsys):
    assert main(["validate", str(_write(tmp_path, BASE))]) == 0


@pytest.mark.parametrize(
    ("doc", "where", "cause"),
    [
        (_bad(duration="long"), "duration", "valid number"),
        (_bad(duration=KeyError), "duration", "required key is missing"),
        (_bad(controller__rate_hz=[1, 2]), "controller.rate_hz", "valid number"),
        (_bad(controller__solver="hqpp"), "controller.solver", "did you mean 'hqp'"),
        (
            _bad(controller__stack__levels__0__tasks__0__type="postur"),
            "controller.stack.levels[0].tasks[0].type",
            "unknown task 'postur' (did you mean 'posture'?)",
        ),
        (
            _bad(controller__stack__levels__0__tasks__0__kp=-1.0),
            "controller.stack.levels[0].tasks[0].kp",
            "greater than or equal to 0",
        ),
        (
            _bad(controller__stack__levels__0__tasks__0__gain=1.0),
            "controller.stack.levels[0].tasks[0].gain",
            "unknown key",
        ),
        (_bad(robot="pandaa"), "robot", "did you mean 'panda'"),
        (
            _bad(plant={"surface": {"stiffness": -5.0}}),
            "plant.surface.stiffness",
            "greater than 0",
        ),
        (_bad(plant={"sensor": {"bias": [0.0, 1.0]}}), "plant.sensor.bias", "6 values"),
        (_bad(plant={"sensor": {"cutoff_hz": "fast"}}), "plant.sensor.cutoff_hz", "valid number"),
        (
            _bad(plant={"obstacles": [{"center": [0, 0], "size": [0.1, 0.1], "height": 0.01}]}),
            "plant",
            "declare plant.surface",
        ),
        (
            _bad(controller__stack="no_such_stack"),
            "controller.stack",
            "unknown stack 'no_such_stack'",
        ),
    ],
)
def test_bad_scenarios_give_one_clear_message(tmp_path, capsys, doc, where, cause):
    code, err = _validate(capsys, _write(tmp_path, doc))
    assert code == 2
    assert "Traceback" not in err
    assert err.count("\n") == 1  # one line
    assert "scenario.yaml" in err
    assert f": {where}: " in err
    assert cause in err


def test_unknown_stack_file_names_the_scenario_and_key(tmp_path, capsys):
    code, err = _validate(capsys, _write(tmp_path, _bad(controller__stack="missing/stack.yaml")))
    assert code == 2
    assert "controller.stack" in err and "missing/stack.yaml" in err


def test_unreachable_scenario_file(tmp_path, capsys):
    code, err = _validate(capsys, tmp_path / "nope.yaml")
    assert code == 2
    assert "nope.yaml" in err and "not found" in err


def test_invalid_yaml_syntax(tmp_path, capsys):
    code, err = _validate(capsys, _write(tmp_path, "name: [unclosed\n"))
    assert code == 2
    assert "invalid YAML" in err


def test_unknown_frame_in_robot_description(tmp_path, capsys):
    robot = yaml.safe_load(Path("robots/panda.yaml").read_text())
    robot["tool"]["parent"] = "panda_link88"
    path = _write(tmp_path, robot, "robot.yaml")
    code, err = _validate(capsys, path)
    assert code == 2
    assert "robot.yaml: tool.parent: unknown frame 'panda_link88'" in err
    assert "did you mean 'panda_link8'" in err


def test_unknown_reference_of_a_task(tmp_path, capsys):
    doc = _bad(controller__stack__levels__0__tasks__0={"type": "pose_tracking", "reference": "pth"})
    code, err = _validate(capsys, _write(tmp_path, doc))
    assert code == 2
    assert "controller.stack.levels[0].tasks[0]: unknown reference 'pth'" in err


def test_bad_override(tmp_path, capsys):
    code = main(
        ["run", str(_write(tmp_path, BASE)), "--set", "duration=-1", "--out", str(tmp_path / "r")]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert err == "error: --set duration=-1: duration: Input should be greater than 0 (got -1)\n"


def test_rates_must_divide(tmp_path, capsys):
    code, err = _validate(capsys, _write(tmp_path, _bad(controller__rate_hz=300)))
    assert code == 2
    assert "whole number of plant steps" in err
