"""`wbc robot init`: a robot file from a URDF that validates, keeps the URDF's limits and friction
(inventing none, leaving out only what the servo cannot overcome), puts the tool down at a home
from which the arm goes round the whole free-space circle, and runs that scenario over its full
length, as a user runs it, with every solver."""

import re

import numpy as np
import pinocchio as pin
import pytest
import yaml

from wbc.cli.main import main
from wbc.core.errors import WbcError
from wbc.model.robot import load_robot
from wbc.onboarding import init_robot
from wbc.onboarding.check import Tracking, circle_duration, stability, tolerance
from wbc.onboarding.home import LIMIT_MARGIN, PATH_LIMIT_MARGIN, reach, trace_circle
from wbc.onboarding.limits import FRICTION_ERROR_MAX, friction_errors, servo_gains
from wbc.onboarding.source import locate
from wbc.onboarding.tool import ToolOptionError, parse_tool
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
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
# [m] the circle's largest tool position error, with every solver: two control periods of the
# reference's travel (80 mm x 2 pi / 10 s x 20 ms = 1.005 mm each)
TOLERANCE = 2 * 0.08 * 2 * np.pi / 10.0 / 50.0
FULL_S = 20.0  # [s] the bundled free_space_circle's duration: two revolutions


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
    result = init_robot(package=PKG, path=path, flange=flange, lock=lock, name=name, out=out)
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
    # friction: the URDF's, or none at all; left out (and said so) exactly on the joints whose
    # friction the servo cannot overcome at home
    if np.any(urdf.friction > 0) or np.any(urdf.damping > 0):
        kp = result.draft.kp
        stuck = friction_errors(robot.model, robot.q_home, urdf.friction, kp) > FRICTION_ERROR_MAX
        assert list(result.draft.limits.left_out) == [
            n for n, s in zip(robot.joint_names, stuck, strict=True) if s
        ]
        assert np.array_equal(robot.friction_coulomb, np.where(stuck, 0.0, urdf.friction))
        assert np.array_equal(robot.friction_viscous, np.where(stuck, 0.0, urdf.damping))
        if np.any(stuck):
            assert "# LEFT OUT (written as 0): the friction of" in text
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
    # ... and from it the whole circle, checked again on the file as written
    circle = trace_circle(robot, robot.q_home, 0.08, reach(robot)[0])
    assert circle.passed and circle.reached == circle.points, circle.failure
    assert circle.limit_margin >= PATH_LIMIT_MARGIN and circle.held
    # the sensor's Z is the last joint's axis: turning that joint turns the tool about its Z
    J = robot.snapshot(robot.q_home, np.zeros(robot.nv)).jacobian_tool_local
    assert np.allclose(J[:, -1] / np.linalg.norm(J[3:, -1]), [0, 0, 0, 0, 0, 1], atol=1e-6)
    # the free-space circle with every solver, over the scenario's full length
    assert circle_duration() == FULL_S and result.tolerance == pytest.approx(TOLERANCE)
    assert tolerance() == pytest.approx(TOLERANCE)
    assert [t.solver for t in result.tracking] == ["hqp", "nullspace", "weighted"]
    for t in result.tracking:
        assert t.stop is None and t.degraded is None, (name, t)
        assert t.duration == pytest.approx(FULL_S)
        assert t.max < TOLERANCE, (name, t)
        assert t.failure(result.tolerance) is None
    assert result.failures() == []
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
def test_other_arms_run_the_whole_circle_within_2_mm(name, tmp_path):
    result = _check_arm(name, tmp_path)
    if name in ("z1", "xarm7"):  # friction from the URDF: a stiffer servo, still stable
        assert result.draft.kp > 400.0 and result.draft.servo_radius < 1.0


@pytest.mark.slow
def test_the_xarm7_runs_the_bundled_circle_as_a_user_runs_it(tmp_path):
    """Issue 21, item 12: the xArm7's 20 s run ended degraded (hqp 253 mm off, joints sweeping
    radians; nullspace over its hard limits by 14.4). Its wrist friction (1 N m on links of
    1e-4 to 1e-2 kg m^2) needed up to 1.5 rad of servo error to move, and the home it had
    could have been one whose joints 1 and 3 line up (a self-motion of almost no inertia)."""
    path, flange, lock = ARMS["xarm7"]
    out = tmp_path / "xarm7.yaml"
    result = init_robot(package=PKG, path=path, flange=flange, lock=lock, out=out,
                        circle_duration=0.0)  # fmt: skip
    assert {"joint5", "joint6", "joint7"} <= set(result.draft.limits.left_out)
    assert result.draft.limits.left_out["joint7"] > 1.0  # [rad]
    for solver in ("hqp", "nullspace"):
        record = run(load_scenario("free_space_circle", [f"robot={out}"]), solver=solver)
        m = record.metrics
        assert m["completed"] and m["duration_s"] == pytest.approx(FULL_S)
        assert m["degraded"] is None and m["hard_violation_max"] < 1e-6, (solver, m["warnings"])
        c = record.columns
        err = np.sqrt(sum((c[f"tool_{a}"] - c[f"ref_{a}"]) ** 2 for a in "xyz"))
        assert np.max(err) < TOLERANCE
        q = np.column_stack([c[f"q{k + 1}"] for k in range(7)])
        assert np.max(np.ptp(q, axis=0)) < 1.0  # [rad] no joint sweeps round


def test_a_home_whose_joints_line_up_does_not_hold_its_self_motion(tmp_path):
    """The xArm7 with its upper arm upright: joints 1 and 3 on one axis, its self-motion is the
    two spinning against each other, and the URDF's friction throws it about (7 mm off the
    circle where most of its other homes keep within 0.5 mm): such a home is not chosen."""
    path, flange, lock = ARMS["xarm7"]
    out = tmp_path / "xarm7.yaml"
    result = init_robot(package=PKG, path=path, flange=flange, lock=lock, out=out,
                        circle_duration=0.0)  # fmt: skip
    assert result.draft.home.circle.held
    data = yaml.safe_load(out.read_text())
    urdf = locate(None, PKG, path).reduced(lock)
    data["friction"]["coulomb"] = urdf.friction.tolist()  # the URDF's, on every joint
    data["home"] = [0.0, 0.059, 0.0, 1.68, 0.0, 1.621, 0.0]  # the most manipulable circle
    upright = tmp_path / "upright.yaml"
    upright.write_text(yaml.safe_dump(data))
    robot = load_robot(str(upright))
    circle = trace_circle(robot, robot.q_home, 0.08, reach(robot)[0])
    assert circle.passed  # kinematically fine: every point reached, far from the limits
    assert circle.manipulability > result.draft.home.circle.manipulability
    assert not circle.held and circle.self_motion_error > FRICTION_ERROR_MAX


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


def test_out_in_missing_folders_creates_them(tmp_path, capsys):
    """Issue 21, item 18: `--out robots/ur5.yaml` where there is no `robots` folder."""
    out = tmp_path / "robots" / "arms" / "ur5.yaml"
    args = ["robot", "init", "--package", PKG, "--path", UR5, "--flange", "tool0"]
    assert main([*args, "--out", str(out), "--circle-duration", "0"]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert main(["validate", str(out)]) == 0
    assert sorted(p.name for p in out.parent.iterdir()) == ["ur5.yaml"]


def test_force_replaces_the_file_and_leaves_nothing_else(tmp_path):
    out = tmp_path / "ur5.yaml"
    out.write_text("mine\n")
    args = ["robot", "init", "--package", PKG, "--path", UR5, "--flange", "tool0"]
    assert main([*args, "--out", str(out), "--circle-duration", "0", "--force"]) == 0
    assert yaml.safe_load(out.read_text())["name"] == "ur5"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ur5.yaml"]  # no partial file left


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("afile/ur5.yaml", r"--out .*afile/ur5.yaml: .*afile is a file, not a folder"),
        ("afile/deeper/ur5.yaml", r"--out .*: .*afile is a file, not a folder"),
        ("adir", r"--out .*adir: is a folder: give a file name"),
    ],
)
def test_out_below_a_file_or_at_a_folder_is_refused(where, message, tmp_path, capsys):
    (tmp_path / "afile").write_text("mine\n")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir" / "keep.txt").write_text("mine\n")
    args = ["robot", "init", "--package", PKG, "--path", UR5, "--flange", "tool0"]
    assert main([*args, "--out", str(tmp_path / where), "--circle-duration", "0"]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "Traceback" not in err, err
    assert (tmp_path / "afile").read_text() == "mine\n"
    assert [p.name for p in (tmp_path / "adir").iterdir()] == ["keep.txt"]


def test_a_refused_arm_creates_no_folder(tmp_path, capsys):
    args = ["robot", "init", "robots/gierlak3dof.urdf", "--flange", "flange"]  # 3 joints
    assert main([*args, "--out", str(tmp_path / "new" / "g.yaml")]) == 2
    assert "no configuration puts the tool's Z axis down" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_a_circle_run_fails_the_check_on_a_stop_a_degraded_task_or_the_tolerance():
    ok = Tracking("hqp", 20.0, 0.0001, 0.0015, None)
    assert ok.failure(0.002) is None
    far = Tracking("hqp", 20.0, 0.001, 0.003, None)
    assert far.failure(0.002) == "the tool position error reached 3.00 mm (above 2.00 mm)"
    degraded = Tracking("nullspace", 20.0, 0.07, 0.25, None, "degraded: task 'pose_tracking'")
    assert degraded.failure(0.002) == "degraded: task 'pose_tracking'"
    stopped = Tracking("hqp", 3.2, 0.07, 0.25, "torque limit")
    assert stopped.failure(0.002) == "stopped: torque limit"
