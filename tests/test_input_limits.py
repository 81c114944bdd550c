"""Values out of range are refused before a run, with the place, a short cause and a hint."""

import math
import shutil
from pathlib import Path

import pytest
import yaml

from wbc.bundled import bundled_dir
from wbc.cli.main import main
from wbc.core.errors import ScenarioError
from wbc.core.spec import validate
from wbc.model.robot import RobotModel, RobotSpec
from wbc.runs.scenario import MAX_CONTROL_TICKS, MAX_PLANT_STEPS, load_scenario
from wbc.runs.session import Session
from wbc.sim.sensor import ForceTorqueSensor, SensorSpec

SCENARIO = "solanes2018_obstacle_midpoint"


def _refused(overrides, scenario=SCENARIO) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        Session(load_scenario(scenario, overrides))
    assert len(str(info.value)) < 300, str(info.value)
    return info.value


def _validate(capsys, *args):
    code = main(["validate", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    ("override", "where"),
    [
        ("duration=.nan", "duration"),
        ("duration=.inf", "duration"),
        ("plant.dt=.nan", "plant.dt"),
        ("controller.rate_hz=.inf", "controller.rate_hz"),
        ("plant.surface.stiffness=.inf", "plant.surface.stiffness"),
        ("plant.surface.position=[0, .nan, 0]", "plant.surface.position[1]"),
        ("plant.obstacles[0].height=.inf", "plant.obstacles[0].height"),
        ("plant.sensor.noise_std_force=.nan", "plant.sensor.noise_std_force"),
        ("plant.disturbance.amplitude=[1, .nan]", "plant.disturbance.amplitude[1]"),
        ("references.path.radius=.inf", "references.path.radius"),
        ("controller.stack.levels[0].tasks[0].k=.nan", "controller.stack.levels[0].tasks[0].k"),
        (
            "controller.stack.levels[0].tasks[0].gains=[.inf]",
            "controller.stack.levels[0].tasks[0].gains[0]",
        ),
        ("controller.solver_options={hqp: {eps_abs: .nan}}", "controller.solver_options.hqp"),
    ],
)
def test_nan_and_infinity_are_refused_where_a_number_is_needed(override, where):
    err = _refused([override])
    assert err.path.startswith(where), err
    assert "finite number" in err.cause


def test_a_run_is_bounded_and_has_at_least_one_tick():
    err = _refused(["plant.dt=1e-300"])
    assert err.path == "plant.dt" and "greater than or equal to 0.000001" in err.cause
    err = _refused(["duration=1.0e+300"])
    assert err.path == "duration" and "at most 1e+09" in err.cause
    err = _refused(["duration=5.0e+8"])
    assert "more than 1e+08" in err.cause and "plant.dt" in err.cause
    steps = MAX_PLANT_STEPS * 0.001 + 1.0  # [s] at the scenario's dt of 1 ms
    assert "plant steps" in _refused([f"duration={steps}"]).cause
    err = _refused(["controller.rate_hz=1.0e-300"])  # one control period of 1e303 plant steps
    assert "is below 1e-09 Hz, the least positive quantity" in err.cause
    assert MAX_CONTROL_TICKS < MAX_PLANT_STEPS
    err = _refused(["duration=0.001"])  # 1/20 of the 20 ms control period: no tick
    assert "no control tick" in err.cause
    assert "no control tick" in _refused(["duration=0.01"]).cause  # half a period rounds to 0
    load_scenario(SCENARIO, ["duration=0.011"])  # one tick


def test_sensor_values_out_of_physical_range_are_refused():
    err = _refused(["plant.sensor.cutoff_hz=1.0e+308"])
    assert err.path == "plant.sensor.cutoff_hz" and "out of range" in err.cause
    err = _refused(["plant.sensor.cutoff_hz=600.0"])
    assert err.path == "plant.sensor" and "Nyquist" in err.cause and "500 Hz" in err.cause
    err = _refused(["plant.sensor.bias=[1.0e+300, 0, 0, 0, 0, 0]"])
    assert err.path == "plant.sensor.bias" and "out of range" in err.cause
    err = _refused(["plant.sensor.bias=[0, 0, 2.0e+6, 0, 0, 0]"])
    assert err.path == "plant.sensor.bias" and "within +-1e+06" in err.cause
    assert _refused(["plant.sensor.noise_std_torque=2.0e+6"]).path.endswith("noise_std_torque")
    assert _refused(["plant.sensor.seed=-1"]).path == "plant.sensor.seed"
    assert _refused(["seed=-1"]).path == "seed"
    assert _refused(["plant.model_error.jacobian_sign_seed=-2"]).path.endswith("sign_seed")
    # the sensor model on its own: a cut-off whose time constant would underflow is refused
    with pytest.raises(ValueError, match="out of range"):
        SensorSpec(cutoff_hz=1e308)
    assert ForceTorqueSensor(SensorSpec(cutoff_hz=1e9), 1e-3, 50.0).alpha == 1.0


@pytest.mark.parametrize(
    ("override", "where", "hint"),
    [
        ("controller.rate_hzz=50", "controller.rate_hzz", "rate_hz"),
        ("plant.surface.stifness=1", "plant.surface.stifness", "stiffness"),
        ("plant.sensor.cutof_hz=1", "plant.sensor.cutof_hz", "cutoff_hz"),
        ("references.path.radiuss=0.1", "references.path.radiuss", "radius"),
        ("plant.surface.tilt_schedule=[{t: 0, valeu: 1}]", "tilt_schedule[0].valeu", "value"),
        ("controller.stack.levels[0].tasks[0].switchin_gain=1", "switchin_gain", "switching_gain"),
        ("controller.updaters[0].muu=1", "controller.updaters[0].muu", "mu"),
        ("durtion=1", "durtion", "duration"),
    ],
)
def test_a_misspelt_key_gets_did_you_mean(override, where, hint):
    err = _refused([override])
    assert err.path.endswith(where), err
    assert f"did you mean {hint!r}" in err.cause


def test_a_misspelt_type_or_extends_is_named():
    err = _refused(["references.path={typ: circle}"])
    assert err.path == "references.path" and "'typ' a misspelling" in err.cause
    err = _refused(["controller.stack.levels[0].tasks[0]={tpye: posture}"])
    assert err.path.endswith("levels[0].tasks[0].type") and "'tpye'" in err.cause


def test_an_unknown_literal_gets_did_you_mean():
    defect = "{kind: depresion, center: [0, 0], length: 0.1, width: 0.1, depth: 0.001, flank: 0.01}"
    err = _refused([f"plant.surface.defects=[{defect}]"])
    assert err.path == "plant.surface.defects[0].kind"
    assert "did you mean 'depression'" in err.cause


def test_a_long_value_is_shown_as_a_short_excerpt(tmp_path, capsys):
    doc = yaml.safe_load((bundled_dir("scenarios") / "static_press.yaml").read_text())
    doc["name"] = [1.5] * 20000
    doc["description"] = {"x" * 5000: 1}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    code, _, err = _validate(capsys, path)
    lines = err.splitlines()
    assert code == 2 and len(lines) == 2  # one line per wrong value
    assert all(len(line) < 300 for line in lines)
    assert "name:" in lines[0] and "(got [1.5, 1.5," in lines[0] and "...)" in lines[0]
    assert "description:" in lines[1] and "...)" in lines[1]


def _robot_copy(tmp_path, **changes) -> Path:
    folder = bundled_dir("robots")
    shutil.copy(folder / "gierlak3dof.urdf", tmp_path / "gierlak3dof.urdf")
    doc = yaml.safe_load((folder / "gierlak3dof.yaml").read_text())
    doc.update(changes)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize(
    "content", [b"", b"not xml", b"<robot name='r'/>", b"\x89PNG\r\n", b"<robot><link/>"]
)
def test_a_urdf_that_is_not_a_urdf_is_refused_naming_the_robot_file(tmp_path, capsys, content):
    (tmp_path / "bad.urdf").write_bytes(content)
    path = _robot_copy(tmp_path, urdf={"file": "bad.urdf"})
    code, _, err = _validate(capsys, path)
    assert code == 2 and err.count("\n") == 1
    assert err.startswith(f"error: {path}: urdf.file: bad.urdf is not a URDF"), err
    with pytest.raises(ScenarioError, match=r"urdf\.file"):
        RobotModel(validate(RobotSpec, yaml.safe_load(path.read_text()), path), path)


def test_a_urdf_path_the_system_refuses_is_named(tmp_path, capsys):
    for name, cause in (("\x00", "not a usable path"), ("x" * 5000, "URDF not found")):
        path = _robot_copy(tmp_path, urdf={"file": name})
        code, _, err = _validate(capsys, path)
        assert code == 2 and err.count("\n") == 1 and len(err) < 300 + len(str(path)), err
        assert "robot.yaml: urdf" in err and cause in err, err


def test_validate_checks_the_robot_tool_shape_and_limits(tmp_path, capsys):
    path = _robot_copy(tmp_path)
    assert _validate(capsys, path)[0] == 0
    doc = yaml.safe_load(path.read_text())
    for key, value, where in [
        ("shape", {"kind": "ball", "radius": -1.0}, "tool.shape.radius"),
        ("shape", {"kind": "bal", "radius": 0.01}, "tool.shape.kind"),
        ("shape", {"kind": "ball", "radius": 0.01, "size_x": 0.1}, "tool.shape"),
    ]:
        changed = {**doc, "tool": {**doc["tool"], key: value}}
        path.write_text(yaml.safe_dump(changed))
        code, _, err = _validate(capsys, path)
        assert code == 2 and f"robot.yaml: {where}: " in err, err
    for limits, where in [
        ({"acceleration": [20, 20, -1]}, "limits.acceleration[2]"),
        ({"acceleration": [20, 20, 20], "velocity": [3, 0, 3]}, "limits.velocity[1]"),
        ({"acceleration": [20, 20, 20], "torque": [1, 1, math.inf]}, "limits.torque[2]"),
        ({"acceleration": [20, 20, 20], "position_lower": [4, 4, 4]}, "limits"),
    ]:
        path.write_text(yaml.safe_dump({**doc, "limits": limits}))
        code, _, err = _validate(capsys, path)
        assert code == 2 and f"robot.yaml: {where}: " in err, err
    path.write_text(yaml.safe_dump({**doc, "friction": {"viscous": -0.1}}))
    assert "friction.viscous" in _validate(capsys, path)[2]


def test_validate_builds_a_stack_on_the_robot_its_tasks_are_written_for(capsys):
    stack = bundled_dir("tasks") / "gierlak2021.yaml"
    code, out, err = _validate(capsys, stack)
    assert code == 0, err
    assert out.startswith(f"{stack}: valid stack on gierlak3dof")
    code, out, err = _validate(capsys, stack, "--scenario", "gierlak2021_depression")
    assert code == 0, err
    assert out.startswith(f"{stack}: valid stack in scenario gierlak2021_depression")
    code, _, err = _validate(capsys, stack, "--robot", "panda")
    assert code == 2 and "written for Gierlak's 3-DOF arm" in err
    code, _, err = _validate(capsys, bundled_dir("robots") / "panda.yaml", "--scenario", "x")
    assert code == 2 and "panda.yaml: --scenario checks a stack file; this is no stack" in err
    code, _, err = _validate(capsys, stack, "--scenario", "static_press", "--robot", "panda")
    assert code == 2 and "not both" in err
    for name in sorted(p.name for p in bundled_dir("tasks").glob("*.yaml")):
        assert _validate(capsys, bundled_dir("tasks") / name)[0] == 0, name
