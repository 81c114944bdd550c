"""The scene describes itself from the scenario; the replay records the run's motion."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.core.errors import WbcError
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.viz.artifacts import write_run
from wbc.viz.recorder import recording_visualizer
from wbc.viz.replay import frame_stride, load_run, replay_html
from wbc.viz.scene import FrameState, Scene, arrow_transform, frame_from_columns

OBSTACLE = [
    "plant.surface={position: [0.0, 0.0, 0.38], stiffness: 5000.0}",
    "plant.obstacles=[{name: block, center: [0.30, -0.05], size: [0.06, 0.04], height: 0.01, "
    "yaw: 0.3, appear_at: 1.0}]",
    "plant.surface.defects=[{kind: depression, center: [0.40, 0.05], length: 0.05, "
    "width: 0.03, depth: 0.001, flank: 0.01}]",
]


@pytest.fixture(scope="module")
def contact_session():
    return Session(load_scenario("free_space_circle", ["duration=2", *OBSTACLE]))


def _by_path(window, kind):
    out = {}
    for c in window.decoded():
        if c["type"] == kind:
            out.setdefault(c["path"], []).append(c)
    return out


def test_scene_holds_every_part(contact_session):
    scene = Scene.from_session(contact_session)
    vis, window = recording_visualizer()
    scene.build(vis)
    paths = set(window.paths())
    visuals = [p for p in paths if p.startswith("/meshcat/wbc/robot/visuals/")]
    assert len(visuals) == len(scene.parts) == 8  # panda links 0-7; the hidden hand is not drawn
    for part in ("tool/body", "surface/slab", "surface/obstacle_0", "surface/defect_0",
                 "reference", "force/measured/shaft", "force/desired/head", "floor"):  # fmt: skip
        assert f"/meshcat/wbc/{part}" in paths, part
    objects = _by_path(window, "set_object")
    box = objects["/meshcat/wbc/surface/obstacle_0"][0]["object"]["geometries"][0]
    assert (box["width"], box["height"], box["depth"]) == pytest.approx((0.06, 0.04, 0.01))
    tool = objects["/meshcat/wbc/tool/body"][0]["object"]["geometries"][0]
    assert (tool["width"], tool["height"]) == pytest.approx((0.043, 0.043))
    # the slab covers the reference circle (radius 80 mm around the start)
    center, size = scene.slab_extent()
    ref = scene.reference_points
    assert np.all(ref[:, 0] > center[0] - size[0] / 2) and np.all(
        ref[:, 0] < center[0] + size[0] / 2
    )
    # the reference line is the scenario's path
    line = objects["/meshcat/wbc/reference"][0]["object"]["geometries"][0]
    pts = np.frombuffer(line["data"]["attributes"]["position"]["array"].data, dtype=np.float32)
    assert np.allclose(pts.reshape(-1, 3), ref, atol=1e-6)


def test_free_space_scene_has_no_surface():
    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    vis, window = recording_visualizer()
    Scene.from_session(session).build(vis)
    assert not any("/surface" in p for p in window.paths())


def test_scene_works_for_another_robot():
    from wbc.model.robot import load_robot

    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    ur5 = load_robot("ur5")
    scene = Scene(ur5, session.scenario.spec)
    vis, window = recording_visualizer()
    scene.build(vis)
    visuals = [p for p in window.paths() if "/robot/visuals/" in p]
    assert len(visuals) == len(scene.parts) > 0


def test_arrow_transform_points_along_the_force():
    T, length = arrow_transform(np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, -0.09]))
    assert length == pytest.approx(0.09)
    assert np.allclose(T[:3, 1], [0.0, 0.0, -1.0])
    assert np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3))
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    assert np.allclose(T[:3, 3], [1.0, 2.0, 3.0])


def test_draw_places_robot_tool_and_arrows(contact_session):
    scene = Scene.from_session(contact_session)
    robot = contact_session.plant_robot
    vis, window = recording_visualizer()
    scene.build(vis)
    q = robot.q_home + 0.1
    f_tool = np.array([1.0, -2.0, -15.0])  # measured force on the tool, tool frame [N]
    drawn = scene.draw(vis, FrameState(1.5, q, f_tool, 12.0))
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    oMt = data.oMf[robot.tool_frame_id]
    assert np.allclose(drawn["tool"], oMt.homogeneous)
    assert np.allclose(drawn["measured"], -scene.force_scale * oMt.rotation @ f_tool)
    assert np.allclose(drawn["desired"], [0.0, 0.0, -scene.force_scale * 12.0])
    transforms = _by_path(window, "set_transform")
    M = np.array(transforms["/meshcat/wbc/force/measured"][-1]["matrix"]).reshape(4, 4).T
    assert np.allclose(M[:3, 3], oMt.translation)
    assert np.linalg.norm(M[:3, 1]) == pytest.approx(np.linalg.norm(drawn["measured"]))
    # every part where Pinocchio's own URDF geometry loader puts it
    geom, gdata = _pinocchio_visuals(robot)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, geom, gdata)
    for part in scene.parts:
        drawn_M = transforms[f"/meshcat/wbc/robot/visuals/{part.name}"][-1]["matrix"]
        expected = gdata.oMg[geom.getGeometryId(part.name)].homogeneous
        assert np.allclose(np.array(drawn_M).reshape(4, 4).T, expected), part.name
    # no measured force: the arrow is hidden
    assert scene.draw(vis, FrameState(1.5, q, np.zeros(3), 0.0))["measured"] is None


def _pinocchio_visuals(robot):
    full = pin.buildModelFromUrdf(str(robot.urdf_path))
    geom = pin.buildGeomFromUrdf(
        full, str(robot.urdf_path), pin.GeometryType.VISUAL, None, robot.package_dirs
    )
    locked = [full.getJointId(j) for j in robot.spec.locked_joints]
    _, geom = pin.buildReducedModel(full, geom, locked, pin.neutral(full))
    return geom, pin.GeometryData(geom)


def test_gierlak_arm_primitives():
    """A robot drawn from URDF primitives (cylinders, boxes) instead of meshes."""
    from wbc.model.robot import load_robot

    robot = load_robot("gierlak3dof")
    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    scene = Scene(robot, session.scenario.spec)
    kinds = {p.kind for p in scene.parts}
    assert "cylinder" in kinds and "mesh" not in kinds
    geom, gdata = _pinocchio_visuals(robot)
    q = np.array([0.3, -0.4, 0.5])[: robot.nq]
    placements = scene.robot_placements(q)
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateGeometryPlacements(robot.model, robot.data, geom, gdata)
    turn = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])
    for part, M in zip(scene.parts, placements, strict=True):
        expected = gdata.oMg[geom.getGeometryId(part.name)].homogeneous
        if part.kind == "cylinder":
            expected = expected @ turn  # meshcat's cylinder axis is Y, URDF's Z
        assert np.allclose(M, expected), part.name


def test_frame_stride():
    t = np.arange(0, 10, 0.02)  # 50 Hz
    assert frame_stride(t, 30.0) == 2
    assert frame_stride(t, 20.0) == 3
    assert frame_stride(np.arange(0, 1, 0.05), 30.0) == 1  # 20 Hz
    assert frame_stride(np.arange(0, 1, 0.001), 30.0) == 34


def test_replay_records_the_motion(contact_session, tmp_path):
    result = run(contact_session.scenario, progress=False)
    write_run(result, tmp_path / "run")
    cols = result.columns
    scene = Scene.from_session(contact_session)
    html, info = replay_html(scene, cols, max_fps=30.0)
    assert info["fps"] == pytest.approx(25.0)
    assert info["frames"] == 50  # 2 s at 50 Hz, every other tick
    anim = info["window"].animation()
    assert anim["type"] == "set_animation" and anim["options"]["play"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    link = clips["/meshcat/wbc/robot/visuals/panda_link7_0"]
    tracks = {t["name"]: t["keys"] for t in link["tracks"]}
    assert len(tracks[".position"]) == 50
    # frame k of the animation is tick 2k of the run: the link is where the recorded q puts it
    k = 20
    state = frame_from_columns(cols, 2 * k, scene.robot.nq)
    index = [p.name for p in scene.parts].index("panda_link7_0")
    expected = scene.robot_placements(state.q)[index][:3, 3]
    key = tracks[".position"][k]
    assert key["time"] == pytest.approx(2 * k * 0.02 * 25.0)  # frame number = t * fps
    assert np.allclose(key["value"], expected, atol=1e-6)
    # the obstacle appears at t = 1 s
    obstacle = {t["name"]: t["keys"] for t in clips["/meshcat/wbc/surface/obstacle_0"]["tracks"]}
    vis_keys = obstacle[".visible"]
    assert [v["value"] for v in vis_keys[:25]] == [False] * 25
    assert all(v["value"] for v in vis_keys[25:])
    # the measured arrow's length follows the recorded force
    arrow = {t["name"]: t["keys"] for t in clips["/meshcat/wbc/force/measured"]["tracks"]}
    f = np.array([cols[f"wrench_f{a}"][2 * k] for a in "xyz"])
    assert arrow[".scale"][k]["value"][1] == pytest.approx(
        max(scene.force_scale * np.linalg.norm(f), 1e-6), rel=1e-6
    )
    # self-contained: no external script or stylesheet
    assert "<script src" not in html and "<link" not in html
    written = (tmp_path / "run" / "replay.html").read_text()
    assert "<title>wbc replay: free_space_circle</title>" in written
    assert "MeshCat.Viewer" in written and "window.wbc_ready = true" in written
    assert len(written) > 1_000_000  # the meshes are inside


def test_replay_needs_joint_columns(contact_session):
    scene = Scene.from_session(contact_session)
    with pytest.raises(WbcError, match=r"lacks the columns \['q1'"):
        replay_html(scene, {"t": np.zeros(3)})


def test_load_run_errors(tmp_path):
    from wbc.viz.replay import RunDirectoryError

    with pytest.raises(RunDirectoryError, match="no such run directory"):
        load_run(tmp_path / "nope")
    (tmp_path / "scenario.yaml").write_text("name: x\n")
    with pytest.raises(RunDirectoryError, match=r"no timeseries\.parquet"):
        load_run(tmp_path)
