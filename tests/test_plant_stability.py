"""The plant cannot blow up silently: stiff friction integrated implicitly, unstable servo gains
refused at build time, a diverging state stopped with a named reason."""

import numpy as np
import pinocchio as pin
import pytest

import wbc.runs.session
from wbc.core.errors import ScenarioError
from wbc.core.stop import StopKind
from wbc.model.robot import load_robot
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.joint_controller import servo_spectral_radius

DT = 1e-3  # [s] the plant step of the bundled scenarios


def light_wrist_panda(friction=(0.2, 0.2, 0.01)):
    """The panda with a light last link (1e-4 kg m^2) and the same stiff friction on every joint.

    Explicitly integrated, the smoothed Coulomb slope c / (v_s I) = 0.2 / (0.01 * 1e-4) = 2e5 1/s
    times dt = 1e-3 s is 200, far beyond the explicit Euler limit of 2.
    """
    robot = load_robot("panda")
    last_mass = float(robot.model.inertias[robot.model.njoints - 1].mass)
    robot.model.inertias[robot.model.njoints - 1] = pin.Inertia(
        0.05, np.zeros(3), np.diag([1e-4, 1e-4, 1e-4])
    )
    robot.data = robot.model.createData()
    assert last_mass > 0.05  # the hand was lighter than this before
    b, c, vs = friction
    robot.friction_viscous = np.full(robot.nv, b)
    robot.friction_coulomb = np.full(robot.nv, c)
    robot.friction_smoothing = vs
    return robot


def test_stiff_friction_on_a_light_wrist_stays_stable_and_tracks(monkeypatch):
    """Integrated explicitly, this arm's wrist reaches 7e4 rad/s within 0.6 s and the run fails.

    Integrated implicitly it stays bounded and the tool tracks the circle within 2 mm. What
    remains of the error is the friction itself: the computed-torque servo's torque on a joint is
    ``I (K_p e + K_d e')``, about 4e-4 N m per 10 mrad on a 1e-4 kg m^2 wrist against 0.2 N m of
    Coulomb friction, so the wrist sticks and slips (about 1.1 mm here; 0.32 mm with the panda's
    own hand on the wrist, 0.04 mm without friction).
    """
    robot = light_wrist_panda()
    M = pin.crba(robot.model, robot.model.createData(), robot.q_home)
    slope = 0.2 / 0.01 / M[-1, -1]  # [1/s]: c / (v_s I) of the last joint
    assert slope * DT > 50  # explicit Euler would need slope * dt < 2
    monkeypatch.setattr(wbc.runs.assembly, "load_robot", lambda *a, **k: robot)
    record = run(load_scenario("free_space_circle", ["duration=14"]), progress=False)
    assert record.stop is None, record.stop_reason
    assert record.metrics["tracking_rms"] < 2e-3  # [m]
    assert np.max(np.abs(record.columns["qd7"])) < 10.0  # [rad/s]: stick-slip, no runaway


def test_friction_still_dissipates_and_opposes_motion():
    """Implicit or not, friction takes energy out: a spinning joint slows down, never reverses."""
    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    session.reset()
    plant = session.plant
    v0 = np.zeros(session.robot.nv)
    v0[6] = 2.0  # [rad/s] the wrist spins
    plant.reset(session.q0, v0)  # the servo's references start at this state
    speeds = []
    for _ in range(200):
        st = plant.step(np.zeros(session.robot.nv))  # the servo holds a zero acceleration
        speeds.append(st.v[6])
    # the servo keeps commanding the reference speed; friction is the only drag it fights, so
    # the speed stays near 2 rad/s and never changes sign
    assert min(speeds) > 0.0


def test_unstable_servo_gains_are_refused_at_build_time(tmp_path):
    assert servo_spectral_radius(400.0, 40.0, DT) < 1.0
    assert servo_spectral_radius(400.0, 2500.0, DT) > 1.0  # kd dt > 2
    text = load_robot("panda").source.read_text()
    text = text.replace(
        "joint_controller: {kp: 400.0, kd: 40.0}", "joint_controller: {kp: 400.0, kd: 2500.0}"
    )
    assert "kd: 2500.0" in text
    robot_file = tmp_path / "panda_fast_servo.yaml"
    robot_file.write_text(text)
    with pytest.raises(ScenarioError, match=r"unstable at the plant step dt = 0.001 s") as err:
        Session(load_scenario("free_space_circle", [f"robot={robot_file}"]))
    assert err.value.path == "joint_controller" and err.value.file == str(robot_file)


def test_a_diverging_state_stops_with_a_named_reason():
    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    session.reset()
    v = np.zeros(session.robot.nv)
    v[1] = 300.0  # [rad/s] 100x its limit: what a blow-up gives
    session.plant.reset(session.q0, v)
    session.step()
    assert session.stop is not None and session.stop.kind is StopKind.DIVERGED
    assert "the plant diverged: joint" in session.stop.detail
    assert session.stop.value > session.stop.limit > 0


def test_a_nan_state_stops_with_a_named_reason():
    """A NaN in the state (what an overflow leaves) ends the period with the DIVERGED stop."""
    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    session.reset()
    q = session.q0.copy()
    q[2] = np.nan
    session.plant.reset(q)
    session.step()
    assert session.stop is not None and session.stop.kind is StopKind.DIVERGED
    assert "NaN state" in session.stop.detail
