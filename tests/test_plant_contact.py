"""The plant in contact against physics: static press, energy, safety, determinism, model error."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.model.robot import load_robot
from wbc.model.tool_shape import ToolShapeSpec
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.contact import ContactModel
from wbc.sim.plant import Plant

SURFACE_Z = 0.380  # [m] scenarios/static_press.yaml


@pytest.mark.parametrize("stiffness", [5000.0, 20000.0])  # [N/m]
def test_static_press_force_is_stiffness_times_penetration(stiffness):
    scenario = load_scenario("static_press", [f"plant.surface.stiffness={stiffness}"])
    result = run(scenario, progress=False)
    assert result.metrics["completed"], result.stop_reason
    c = result.columns
    late = c["t"] > 3.0
    penetration = SURFACE_Z - c["tool_z"][late]  # tool held perpendicular: every point equal
    assert np.all(penetration > 1.5e-3)
    np.testing.assert_allclose(c["force_n"][late], stiffness * penetration, rtol=0.01)
    # the sensor agrees at rest (tool frame: pressing is F_z < 0), and sees no tilt torque
    np.testing.assert_allclose(-c["wrench_fz"][late], c["force_n"][late], rtol=0.01)
    assert np.all(np.abs(c["true_tx"][late]) < 0.01 * c["force_n"][late] * 0.0215)


def _falling_plant(damping, gap=0.002, stiffness=10000.0, dt=1e-3):
    robot = load_robot("panda")
    z = robot.tool_pose(robot.q_home)[2]
    surface = {"position": [0, 0, z - gap], "stiffness": stiffness, "damping": damping, "mu": 0.0}
    contact = ContactModel(surface, ToolShapeSpec.model_validate(robot.spec.tool.shape))
    plant = Plant(robot, dt=dt, actuation="torque", contact=contact, friction=False)
    plant.reset(robot.q_home)
    return plant


def _fall(plant, duration=0.6):
    energy, touching = [], []
    for _ in range(round(duration / plant.dt)):
        plant.step(np.zeros(plant.model.nv))
        energy.append(sum(plant.energy()))
        touching.append(plant.state.force_normal > 0.0)
    return np.array(energy), np.array(touching)


def test_undamped_bounces_create_no_energy():
    plant = _falling_plant(damping=0.0)
    e0 = sum(plant.energy())
    energy, touching = _fall(plant)
    bounces = np.count_nonzero(np.diff(touching.astype(int)) == 1)
    assert bounces >= 3
    assert (energy.max() - e0) / abs(e0) < 0.005


def test_damped_contact_loses_energy_in_every_contact():
    plant = _falling_plant(damping=30.0)
    energy, touching = _fall(plant)
    starts = np.flatnonzero(np.diff(touching.astype(int)) == 1) + 1
    ends = np.flatnonzero(np.diff(touching.astype(int)) == -1) + 1
    assert len(starts) >= 2
    for s in starts:
        after = ends[ends > s]
        if after.size:
            assert energy[after[0]] < energy[s - 1] - 1e-4


def test_safety_limit_stops_the_run_with_a_reason():
    scenario = load_scenario("static_press", ["plant.safety.max_normal_force=10.0"])
    result = run(scenario, progress=False)
    assert not result.metrics["completed"]
    assert "normal force" in result.stop_reason and "above the limit 10 N" in result.stop_reason
    assert result.columns["force_n"].max() <= 10.5


def test_same_seed_same_time_series_bit_for_bit():
    overrides = ["plant.sensor.noise_std_force=0.2", "plant.sensor.delay_samples=1", "duration=1.0"]
    a = run(load_scenario("static_press", overrides), progress=False).columns
    b = run(load_scenario("static_press", overrides), progress=False).columns
    timing = {"snapshot_us", "tasks_us", "solve_us", "tick_us", "plant_step_us"}
    for k in a:
        if k not in timing:
            assert np.array_equal(a[k], b[k], equal_nan=True), k
    c = run(load_scenario("static_press", [*overrides, "seed=1"]), progress=False).columns
    assert not np.array_equal(a["wrench_fz"], c["wrench_fz"])


def test_jacobian_error_is_elementwise_with_a_sign_pattern():
    scenario = load_scenario("static_press", ["plant.model_error.jacobian_error=0.05"])
    session = Session(scenario)
    q, v = session.q0, np.zeros(session.robot.nv)
    exact = session.plant_robot.snapshot(q, v).jacobian_tool_local
    perturbed = session.robot.snapshot(q, v, jacobian_error=session.controller.jacobian_error)
    ratio = perturbed.jacobian_tool_local[np.abs(exact) > 1e-9] / exact[np.abs(exact) > 1e-9]
    np.testing.assert_allclose(np.abs(ratio - 1.0), 0.05, atol=1e-12)
    assert np.any(ratio > 1) and np.any(ratio < 1)


def test_inertia_scale_changes_only_the_controller_model():
    scenario = load_scenario("static_press", ["plant.model_error.inertia_scale=1.2"])
    session = Session(scenario)
    q, v = session.q0, np.zeros(session.robot.nv)
    M_plant = session.plant_robot.snapshot(q, v).mass_matrix
    M_ctrl = session.robot.snapshot(q, v).mass_matrix
    np.testing.assert_allclose(M_ctrl, 1.2 * M_plant, rtol=1e-12)


def test_disturbance_torque_is_bounded_and_applied():
    """The scenario's disturbance ``A sin(omega t + phase)`` is the torque the plant adds.

    With the torque actuation and no friction, the disturbed and the undisturbed plant, started
    at the same state with the same torque, differ in acceleration by ``M(q)^-1 d(t)``; the
    phases are the simulator's seeded draws, so ``|d| <= A`` and some joint comes close to it.
    """
    scenario = load_scenario("static_press", ["plant.disturbance.amplitude=2.0"])
    session = Session(scenario)
    dist = session.plant.disturbance
    times = np.linspace(0, 4, 400)
    taus = np.array([dist.torque(t) for t in times])
    assert np.abs(taus).max() <= 2.0 + 1e-12
    assert np.abs(taus).max() > 1.9
    robot = session.plant_robot
    disturbed = Plant(robot, dt=1e-3, actuation="torque", friction=False, disturbance=dist)
    free = Plant(robot, dt=1e-3, actuation="torque", friction=False)
    q0 = session.q0
    M = pin.crba(robot.model, robot.model.createData(), q0)
    M = np.triu(M) + np.triu(M, 1).T
    tau = np.linspace(-1.0, 1.0, robot.nv)  # [N m]
    disturbed.reset(q0)
    free.reset(q0)
    a_d, a_f = disturbed.step(tau).a, free.step(tau).a  # the same state only at the first step
    d0 = dist.torque(0.0)  # [N m]
    assert np.abs(d0).max() > 0.1
    np.testing.assert_allclose(M @ (a_d - a_f), d0, rtol=1e-9, atol=1e-9)
