"""``plant.engine: mujoco``: the same plant in MuJoCo, checked against physics and the compiled one.

Tolerances: a static press is :math:`F = K_e \\delta + D_e \\dot\\delta` once the arm is at
rest (MuJoCo's soft contact with the mapping of :mod:`wbc.sim.mujoco.model`); frictionless, the
two engines integrate the same equations (same URDF, servo law and semi-implicit Euler step) and
agree to round-off; an obstacle's push differs from the compiled contact's by MuJoCo's added
mass only.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("mujoco")

from wbc.core.errors import ScenarioError
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.mujoco.model import IMPEDANCE


def _session(name: str, *overrides: str) -> Session:
    session = Session(load_scenario(name, ["plant.engine=mujoco", *overrides]))
    session.reset()
    return session


def _weighted_depth(session: Session) -> float:
    """``sum w_i delta_i`` [m]: the face's depth that ``K_e`` multiplies."""
    weights = session.sim.contact.tool.face_weights
    return float(weights @ session.plant.state.contact.penetration)


def _face_speed(session: Session) -> float:
    """Largest speed of a face point along the surface normal at the current state [m/s]."""
    robot, state = session.plant_robot, session.plant.state
    pin.forwardKinematics(robot.model, robot.data, state.q, state.v)
    frame = robot.tool_frame_id
    pose = pin.updateFramePlacement(robot.model, robot.data, frame)
    twist = pin.getFrameVelocity(robot.model, robot.data, frame, pin.LOCAL_WORLD_ALIGNED)
    arms = session.sim.contact.tool.face_points_in_tool @ pose.rotation.T
    speeds = twist.linear + np.cross(twist.angular, arms)
    return float(np.max(np.abs(speeds[:, 2])))  # the surface's normal is world Z


def test_static_press_gives_k_e_times_depth():
    session = _session("static_press")
    surface = session.scenario.spec.plant.surface
    for _ in range(session.n_ticks):
        assert session.step()
    force = session.plant.state.force_normal
    depth = _weighted_depth(session)
    # the damping of the face's last motion, and one plant step of it (MuJoCo's force is
    # solved at the step's start, the depth is the state's at its end); MuJoCo's added mass
    # (IMPEDANCE / (1 - IMPEDANCE) of each row's inertia) is below both
    tolerance = (surface.damping + surface.stiffness * session.sim.spec.dt) * _face_speed(session)
    assert depth > 1e-3  # pressed: the 2 mm of the scenario less the servo's give
    assert tolerance < 2e-3 * force  # near rest: a check of F = K_e d to 0.2 %
    assert force == pytest.approx(surface.stiffness * depth, abs=tolerance)


def _tool_path(name: str, engine: str, *overrides: str) -> np.ndarray:
    session = Session(load_scenario(name, [f"plant.engine={engine}", *overrides]))
    session.reset()
    for _ in range(session.n_ticks):
        if not session.step():
            break
    assert session.stop is None
    columns = session.recorder.columns()
    return np.column_stack([columns[f"tool_{a}"] for a in "xyz"]), np.column_stack(
        [columns[f"ref_{a}"] for a in "xyz"]
    )


def test_frictionless_free_space_is_the_compiled_plant_to_round_off():
    args = ("free_space_circle",)
    mj, ref = _tool_path(*args, "mujoco", "duration=3.0", "plant.friction=false")
    pin, _ = _tool_path(*args, "pinocchio", "duration=3.0", "plant.friction=false")
    assert np.max(np.abs(mj - ref)) > 1e-5  # it moved and lagged: not a vacuous comparison
    assert np.max(np.abs(mj - pin)) < 1e-9  # [m] the same equations, other code


def test_free_space_circle_tracks_on_mujoco_within_the_friction_effect():
    """With friction the engines differ by less than the friction's own effect."""
    args = ("free_space_circle",)
    err = {}
    for label, engine, extra in (
        ("mujoco", "mujoco", ()),
        ("pinocchio", "pinocchio", ()),
        ("frictionless", "pinocchio", ("plant.friction=false",)),
    ):
        tool, ref = _tool_path(*args, engine, "duration=4.0", *extra)
        err[label] = np.linalg.norm(tool - ref, axis=1)
    friction_effect = np.max(np.abs(err["pinocchio"] - err["frictionless"]))
    assert friction_effect > 1e-5  # [m] the bound is the friction's, not round-off
    assert np.max(np.abs(err["mujoco"] - err["pinocchio"])) < friction_effect


def test_an_obstacle_pushes_the_tool_out_as_the_compiled_contact_does():
    # a plate whose +x face is 2 mm inside the tool's -x edge (the home tool spans
    # x = 0.4303 +- 0.0215 m, its side points 8.5 mm above the surface, below the plate's top)
    plate = (
        "plant.obstacles=[{center: [0.3608, 0.0], size: [0.1, 0.3], height: 0.01, "
        "stiffness: 2000.0}]"
    )
    wrenches = {}
    for engine in ("pinocchio", "mujoco"):
        session = Session(load_scenario("static_press", [f"plant.engine={engine}", plate]))
        session.reset()
        wrenches[engine] = session.plant.state.wrench_contact_tool.copy()
    robot, q0 = session.plant_robot, session.q0
    edge = robot.tool_pose(q0)[0] - 0.0215  # [m] the tool's -x edge
    push = wrenches["pinocchio"][0]
    assert push == pytest.approx(2000.0 * (0.4108 - edge), rel=1e-3)  # [N] a full edge
    # MuJoCo's added mass m_a on each of the edge's 5 side points, times the points'
    # acceleration under the push, at most |A| |F| with A = J M^-1 J^T of a side point
    jacobian = pin.computeFrameJacobian(robot.model, robot.data, q0, robot.tool_frame_id,
                                        pin.LOCAL_WORLD_ALIGNED)  # fmt: skip
    m_inv = np.linalg.inv(pin.crba(robot.model, robot.data, q0))
    rotation = robot.data.oMf[robot.tool_frame_id].rotation
    inverse_inertia = 0.0
    for point in session.sim.contact.tool.side_points_in_tool:
        j = jacobian[:3] - pin.skew(rotation @ point) @ jacobian[3:]
        inverse_inertia = max(inverse_inertia, np.linalg.norm(j @ m_inv @ j.T, 2))
    added_mass = session.plant.scene.added_mass_per_point
    assert added_mass == pytest.approx(IMPEDANCE / (1 - IMPEDANCE) / 0.2302, rel=1e-3)  # [kg]
    tolerance = 5 * added_mass * inverse_inertia * abs(push)
    assert wrenches["mujoco"][:3] == pytest.approx(wrenches["pinocchio"][:3], abs=tolerance)


@pytest.mark.parametrize(
    ("override", "place"),
    [
        (
            "plant.surface.defects=[{kind: bump, center: [0.4, 0.0], length: 0.05, "
            "width: 0.05, height: 0.001, flank: 0.01}]",
            "plant.surface.defects",
        ),
        ("plant.surface.local_stiffness=300000", "plant.surface.local_stiffness"),
        ("plant.surface.damping=0", "plant.surface.damping"),
        (
            "plant.obstacles=[{center: [0.2, 0.0], size: [0.1, 0.1], height: 0.01, "
            "appear_at: 1.0}]",
            "plant.obstacles[0].appear_at",
        ),
        ("plant.command_delay.drop_probability=0.1", "plant.command_delay"),
    ],
)
def test_what_mujoco_is_not_given_is_refused_naming_the_field(override, place):
    with pytest.raises(ScenarioError, match=re.escape(f"{place}: ")) as info:
        Session(load_scenario("static_press", ["plant.engine=mujoco", override]))
    message = str(info.value)
    assert "\n" not in message and "mujoco" in message and "static_press.yaml" in message


def test_a_missing_mujoco_is_one_line_saying_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` raises ImportError
    with pytest.raises(ScenarioError, match=r"plant\.engine: .*pip install 'wbc\[mujoco\]'"):
        Session(load_scenario("free_space_circle", ["plant.engine=mujoco"]))


def test_a_plain_run_does_not_import_mujoco(tmp_path):
    probe = (
        "import json, sys\n"
        "from wbc.cli.main import main\n"
        f"code = main(['run', 'free_space_circle', '--quiet', '--set', 'duration=0.2', "
        f"'--out', {str(tmp_path / 'run')!r}])\n"
        "print(json.dumps({'code': code, 'mujoco': sorted(m for m in sys.modules "
        "if m == 'mujoco' or m.startswith('mujoco.') or m.startswith('wbc.sim.mujoco'))}))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=True
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result == {"code": 0, "mujoco": []}


def test_the_tool_wrench_is_the_sum_of_mujocos_contact_forces():
    """MuJoCo's own sum (``cfrc_ext``) against ``mj_contactForce`` contact by contact."""
    import mujoco

    plate = (
        "plant.obstacles=[{center: [0.3608, 0.0], size: [0.1, 0.3], height: 0.01, "
        "stiffness: 2000.0}]"
    )
    raised = "plant.surface.position=[0.0, 0.0, 0.3855]"  # the home face 2 mm deep
    session = _session("static_press", plate, raised)
    plant = session.plant
    m, d = plant.mj_model, plant.mj_data
    site = plant.scene.tool_site
    tool = set(plant.scene.tool_geoms.tolist())
    force, torque, one = np.zeros(3), np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, one)
        frame = d.contact.frame[i].reshape(3, 3)
        f = frame.T @ one[:3] * (1.0 if d.contact.geom[i][1] in tool else -1.0)  # on the tool
        force += f
        torque += np.cross(d.contact.pos[i] - d.site_xpos[site], f)
    assert d.ncon == 16 + 5  # the face on the surface, the -x edge on the plate
    R = d.site_xmat[site].reshape(3, 3)
    expected = np.concatenate([R.T @ force, R.T @ torque])
    scale = np.max(np.abs(expected))
    assert scale > 10.0  # [N] pressed: 20 N down, 4 N sideways
    np.testing.assert_allclose(plant.state.wrench_contact_tool, expected, atol=1e-12 * scale)
    # the face's normal forces, along world Z on this flat surface; the plate's are sideways
    assert plant.state.force_normal == pytest.approx(force[2], rel=1e-9)
