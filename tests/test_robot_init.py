"""`wbc robot init`: a robot file from a URDF that validates, keeps the URDF's limits and friction
(inventing none), puts the tool down at a manipulable home, and tracks the free-space circle."""

import re

import numpy as np
import pinocchio as pin
import pytest
import yaml

from wbc.cli import main
from wbc.errors import WbcError
from wbc.onboarding import init_robot
from wbc.onboarding.check import stability
from wbc.onboarding.home import LIMIT_MARGIN
from wbc.onboarding.limits import servo_gains
from wbc.onboarding.source import locate
from wbc.onboarding.tool import ToolOptionError, parse_tool
from wbc.robot import load_robot
from wbc.sim.joint_controller import servo_spectral_radius

PKG = "example-robot-data"
ROBOTS = "example-robot-data/robots/"
UR5 = ROBOTS + "ur_description/urdf/ur5_robot.urdf"

# the arm, its flange and the joints to lock (a gripper's)
ARMS = {
    "ur5": (UR5, "tool0", []),
    "ur10": (ROBOTS + "ur_description/urdf/ur10_robot.urdf", "tool0", []),
    "z1": (ROBOTS + "z1_description/urdf/z1.urdf", "link06", ["jointGripper"]),
    "xarm7": (ROBOTS + "xarm_description/urdf/xarm7.urdf", "link_eef", []),
}
TOLERANCE = 0.002  # [m] the circle's largest tool position error, with every solver
CIRCLE_S = 2.0  # [s] of the circle per solver: the ramp and a fifth of a revolution


def test_tool_option_is_parsed_strictly():
    flat = parse_tool("flat:0.043x0.043x0.010")
    assert flat.shape == {"kind": "flat", "size_x": 0.043, "size_y": 0.043, "thickness": 0.01}
    assert flat.offset == 0.01  # the face centre is one thickness above the sensor
    ball = parse_tool("ball:0.005")
    assert ball.shape == {"kind": "ball", "radius": 0.005} and ball.offset == 0.01  # the tip
    for bad, cause in (
        ("flat:0.043x0.043", "expected flat:SIZE_XxSIZE_YxTHICKNESS"),
        ("ball:-1", "expected ball:RADIUS"),
        ("ball:0", "the radius must be above 0 and at most 0.5 m, got 0"),
        ("flat:43x43x10", "the face size X must be above 0 and at most 0.5 m, got 43"),
        ("cube:0.01", "expected flat:.* or ball:RADIUS"),
        ("ball:0.005 ", "expected ball:RADIUS"),
    ):
        with pytest.raises(ToolOptionError, match=re.escape(f"--tool '{bad}': ") + cause):
            parse_tool(bad)


def test_missing_flange_lists_the_links_after_the_last_joint(capsys):
    code = main(["robot", "init", "--package", PKG, "--path", UR5])
    err = capsys.readouterr().err
    assert code == 2
    assert "--flange is missing" in err
    for link in ("wrist_3_link", "ee_link", "tool0"):
        assert f"  {link} " in err
    assert "tool0                          on joint wrist_3_joint, 82.3 mm from it, Z out" in err
    assert "shoulder_link" not in err  # not after the last joint


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--package", PKG], "--package needs --path"),
        (["--path", UR5], "--path needs --package"),
        (["--package", PKG, "--path", "nowhere.urdf"], "URDF not found: nowhere.urdf"),
        (["--package", PKG, "--path", UR5, "--flange", "tool9"], "unknown link 'tool9'"),
        (["--package", PKG, "--path", UR5, "--flange", "tool0", "--tool", "box"], "--tool 'box'"),
        (["--package", PKG, "--path", UR5, "--lock", "knee"], "--lock: unknown joint 'knee'"),
        (
            ["--package", PKG, "--path", ROBOTS + "kinova_description/robots/kinova.urdf"],
            "j2s6s200_joint_1, .* have more coordinates than degrees of freedom",
        ),
    ],
)
def test_bad_input_is_named_with_exit_code_2(args, message, capsys, tmp_path):
    assert main(["robot", "init", *args, "--out", str(tmp_path / "r.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err
    assert re.search(message, err), err


def _check_arm(name, tmp_path):
    path, flange, lock = ARMS[name]
    out = tmp_path / f"{name}.yaml"
    result = init_robot(package=PKG, path=path, flange=flange, lock=lock, name=name, out=out,
                        circle_duration=CIRCLE_S)  # fmt: skip
    robot = result.robot
    text = out.read_text()
    # the file passes `wbc validate`, alone and as a scenario's robot
    assert main(["validate", str(out)]) == 0
    assert main(["validate", "scenarios/free_space_circle.yaml", "--set", f"robot={out}"]) == 0
    # a comment on every line that sets a value
    for line in text.splitlines():
        assert line.lstrip().startswith("#") or " # " in line, line
    # the URDF's limits, unchanged
    urdf = locate(None, PKG, path).reduced(lock)
    assert np.array_equal(robot.q_min, urdf.lowerPositionLimit)
    assert np.array_equal(robot.q_max, urdf.upperPositionLimit)
    assert np.array_equal(robot.v_max, urdf.velocityLimit)
    assert np.array_equal(robot.tau_max, urdf.effortLimit)
    # the comments change no value
    data = yaml.safe_load(text)
    assert data == result.draft.mapping()
    # friction: the URDF's, or none at all
    if np.any(urdf.friction > 0) or np.any(urdf.damping > 0):
        assert np.array_equal(robot.friction_coulomb, urdf.friction)
        assert np.array_equal(robot.friction_viscous, urdf.damping)
    else:
        assert "friction" not in data
        assert not np.any(robot.friction_coulomb) and not np.any(robot.friction_viscous)
        assert "The URDF gives no <dynamics damping friction>, so none is modelled" in text
    # home: tool Z down, in front of the base, away from the limits and from singularities
    pin.framesForwardKinematics(robot.model, robot.data, robot.q_home)
    oMt = robot.data.oMf[robot.tool_frame_id]
    assert np.allclose(oMt.rotation[:, 2], [0.0, 0.0, -1.0], atol=1e-5)
    assert oMt.translation[0] > 0.2 and abs(oMt.translation[1]) < 1e-5
    span = robot.q_max - robot.q_min
    margin = np.minimum(robot.q_home - robot.q_min, robot.q_max - robot.q_home) / span
    assert np.all(margin >= LIMIT_MARGIN - 1e-5)
    assert result.draft.home.min_singular_value > 0.1
    # the sensor's Z is the last joint's axis: turning that joint turns the tool about its Z
    J = robot.snapshot(robot.q_home, np.zeros(robot.nv)).jacobian_tool_local
    assert np.allclose(J[:, -1] / np.linalg.norm(J[3:, -1]), [0, 0, 0, 0, 0, 1], atol=1e-6)
    # the free-space circle with every solver
    assert [t.solver for t in result.tracking] == ["hqp", "nullspace", "weighted"]
    for t in result.tracking:
        assert t.stop is None and t.duration == pytest.approx(CIRCLE_S)
        assert t.max < TOLERANCE, (name, t)
    return result


def test_ur5_gets_a_valid_robot_file_without_invented_friction(tmp_path):
    result = _check_arm("ur5", tmp_path)
    assert result.draft.kp == 400.0 and result.draft.kd == 40.0  # the default servo
    # deterministic: the same command writes the same bytes
    again = init_robot(package=PKG, path=UR5, flange="tool0", name="ur5",
                       out=tmp_path / "again.yaml", circle_duration=0.0)  # fmt: skip
    assert again.path.read_text() == result.path.read_text()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur10", "z1", "xarm7"])
def test_other_arms_track_the_circle_within_2_mm(name, tmp_path):
    result = _check_arm(name, tmp_path)
    if name in ("z1", "xarm7"):  # friction from the URDF: a stiffer servo, still stable
        assert result.draft.kp > 400.0 and result.draft.servo_radius < 1.0


def test_a_urdf_file_is_named_relative_to_the_robot_file(tmp_path):
    urdf = locate(None, PKG, UR5).path  # the same URDF, given as a file
    out = tmp_path / "robots" / "mine.yaml"
    out.parent.mkdir()
    result = init_robot(str(urdf), flange="tool0", out=out, circle_duration=0.0)
    entry = yaml.safe_load(out.read_text())["urdf"]
    assert set(entry) == {"file"} and not entry["file"].startswith("/")
    assert (out.parent / entry["file"]).resolve() == urdf.resolve()
    assert result.robot.name == "ur5" and main(["validate", str(out)]) == 0


def test_an_arm_that_cannot_point_the_tool_down_is_refused(capsys, tmp_path):
    args = ["robot", "init", "robots/gierlak3dof.urdf", "--flange", "flange"]  # 3 joints
    assert main([*args, "--out", str(tmp_path / "g.yaml")]) == 2
    assert "no configuration puts the tool's Z axis down" in capsys.readouterr().err
    assert not (tmp_path / "g.yaml").exists()


def test_existing_file_is_kept_without_force(tmp_path, capsys):
    out = tmp_path / "ur5.yaml"
    out.write_text("mine\n")
    args = ["robot", "init", "--package", PKG, "--path", UR5, "--flange", "tool0"]
    assert main([*args, "--out", str(out)]) == 2
    assert "exists: give another --out, or --force" in capsys.readouterr().err
    assert out.read_text() == "mine\n"


def test_servo_gains_follow_the_friction_and_the_plant_step():
    assert servo_gains(0.001, friction=False)[:2] == (400.0, 40.0)
    assert servo_gains(0.001, friction=True)[:2] == (4900.0, 140.0)  # kd dt = 0.14 <= 0.15
    assert servo_gains(0.002, friction=True)[:2] == (900.0, 60.0)  # kd dt = 0.12
    assert servo_gains(0.01, friction=True)[:2] == (400.0, 40.0)  # never below the default
    for dt in (0.001, 0.002, 0.01):
        kp, kd, _ = servo_gains(dt, friction=True)
        assert kd * kd == pytest.approx(4 * kp) and servo_spectral_radius(kp, kd, dt) < 1.0


def test_stability_check_refuses_an_unstable_servo():
    robot = load_robot("ur5")
    assert stability(robot, 0.001).servo_radius == servo_spectral_radius(400.0, 40.0, 0.001)
    robot.spec.joint_controller.kd = 2500.0  # kd dt = 2.5 > 2 at 1 ms
    with pytest.raises(WbcError, match=r"unstable at the plant step 0.001 s \(spectral radius"):
        stability(robot, 0.001)
