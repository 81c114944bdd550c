"""The compiled plant (``src/plant.cpp``, ``wbc._core.PlantCore``) against small references.

Each part of a plant step is checked against the equation it implements, computed here with
Pinocchio's Python bindings and NumPy: the semi-implicit Euler step of the forward dynamics,
the implicit friction step ``(M + dt D) a = M a_e``, the servo's first step, the contact's joint
torque ``J^T F`` against finite differences of the tool's pose, the contact at the plant's state
against the contact model evaluated there, the surface's motion, and the safety limits.
Tolerances: round-off of a 7-joint arm's dynamics (``1e-9`` relative) unless stated.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from wbc._core import PeriodStop, PlantCore

from wbc.model import rpy
from wbc.model.robot import load_robot
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.plant import Plant
from wbc.sim.surface import Surface

DT = 1e-3  # [s]


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def mass_matrix(robot, q: np.ndarray) -> np.ndarray:
    M = pin.crba(robot.model, robot.model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def bias(robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Coriolis, centrifugal and gravity torques ``h(q, v)`` [N m]."""
    return pin.rnea(robot.model, robot.model.createData(), q, v, np.zeros(robot.nv))


def test_torque_step_is_semi_implicit_euler_of_the_forward_dynamics(panda):
    """``a = M^-1 (tau - h)``, ``v+ = v + a dt``, ``q+ = q (+) v+ dt``."""
    plant = Plant(panda, dt=DT, actuation="torque", friction=False)
    q0 = panda.q_home
    v0 = np.linspace(-0.3, 0.4, panda.nv)  # [rad/s]
    plant.reset(q0, v0)
    tau = np.linspace(-2.0, 3.0, panda.nv)  # [N m]
    st = plant.step(tau)
    a = np.linalg.solve(mass_matrix(panda, q0), tau - bias(panda, q0, v0))
    np.testing.assert_allclose(st.a, a, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(st.v, v0 + a * DT, rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.q, pin.integrate(panda.model, q0, st.v * DT), rtol=0, atol=1e-14)
    assert st.t == DT
    np.testing.assert_array_equal(st.tau, tau)


def test_torque_limits_clip_the_command(panda):
    plant = Plant(panda, dt=DT, actuation="torque", friction=False)
    plant.reset(panda.q_home)
    big = np.full(panda.nv, 1e6)  # [N m]
    np.testing.assert_array_equal(plant.step(big).tau, panda.tau_max)


def test_implicit_friction_solves_the_damped_step(panda):
    """On joints stepped implicitly, ``(M + dt D) a = M a_e`` with the secant damping ``D``.

    ``a_e`` is the explicit forward dynamics with the friction at the current velocity,
    ``D = b + c tanh(v / v_s) / v`` (``b + c / v_s`` at rest): every joint is marked implicit
    here, one of them at rest.
    """
    plant = Plant(panda, dt=DT, actuation="torque", friction=True)
    q0 = panda.q_home
    v0 = np.array([0.2, -0.1, 0.0, 0.05, -0.3, 0.01, 0.4])  # [rad/s], joint 3 at rest
    implicit = np.ones(panda.nv, dtype=bool)
    plant.core.reset(q0, v0, implicit, True)
    tau = np.linspace(-1.0, 1.0, panda.nv)  # [N m]
    plant.core.run(tau, 1, False, False)
    nv = panda.nv
    b = np.broadcast_to(panda.friction_viscous, nv)
    c = np.broadcast_to(panda.friction_coulomb, nv)
    vs = np.broadcast_to(panda.friction_smoothing, nv)
    assert np.any(c > 0) or np.any(b > 0)
    friction = -(b * v0 + c * np.tanh(v0 / vs))
    M = mass_matrix(panda, q0)
    a_e = np.linalg.solve(M, tau + friction - bias(panda, q0, v0))
    x = v0 / vs
    ratio = np.where(np.abs(x) > 1e-8, np.tanh(x) / np.where(x == 0, 1.0, x), 1.0)
    D = b + c / vs * ratio
    a = np.linalg.solve(M + DT * np.diag(D), M @ a_e)
    np.testing.assert_allclose(plant.core.a, a, rtol=1e-9, atol=1e-9)


def test_pd_servo_first_step_achieves_the_command(panda):
    """At the reset the references are the state: the PD's torque is ``RNEA(q, v, qdd_c)``."""
    plant = Plant(panda, dt=DT, friction=False)
    plant.reset(panda.q_home, np.full(panda.nv, 0.1))
    cmd = np.linspace(-0.5, 0.5, panda.nv)  # [rad/s^2]
    np.testing.assert_allclose(plant.step(cmd).a, cmd, rtol=0, atol=1e-9)


class ConstantWrench:
    """A contact model written in Python: a fixed wrench on the tool, tool axes [N, N m]."""

    def __init__(self, wrench_tool):
        self.wrench_tool = np.asarray(wrench_tool, float)
        self.calls = 0

    def compute(self, t, R_tool_to_world, p_tool_in_world, v_tool_origin_world, w_tool_world):
        self.calls += 1
        return SimpleNamespace(wrench_tool=self.wrench_tool, force_normal=0.0, elastic_energy=0.0)


def test_contact_joint_torque_matches_finite_differences_of_the_tool_pose(panda):
    """``J^T F``: the virtual work of the tool wrench under a small joint motion.

    For a joint step ``eps e_j`` the tool moves by the twist ``log(T(q)^-1 T(q + eps e_j))``
    (tool axes); the torque on joint ``j`` is the wrench's work per unit of it. Central
    differences at ``eps = 1e-6`` rad are exact to ``O(eps^2)``.
    """
    wrench = np.array([3.0, -2.0, -15.0, 0.3, -0.2, 0.1])  # [N, N m] on the tool, tool axes
    plant = Plant(panda, dt=DT, contact=ConstantWrench(wrench), friction=False)
    q0 = panda.q_home + np.linspace(-0.1, 0.1, panda.nv)
    plant.reset(q0)
    tau = plant.external_torque()
    model, data = panda.model, panda.model.createData()

    def pose(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[panda.tool_frame_id].copy()

    eps, expected = 1e-6, np.zeros(panda.nv)
    for j in range(panda.nv):
        dq = np.zeros(panda.nv)
        dq[j] = eps
        up = pose(pin.integrate(model, q0, dq))
        down = pose(pin.integrate(model, q0, -dq))
        twist = pin.log6(down.actInv(up)).vector / (2 * eps)  # [m/rad, rad/rad], tool axes
        expected[j] = wrench @ twist
    np.testing.assert_allclose(tau, expected, rtol=1e-6, atol=1e-8)


def test_python_contact_model_is_called_every_step(panda):
    load = ConstantWrench([0.0, 0.0, -5.0, 0.0, 0.0, 0.0])
    plant = Plant(panda, dt=DT, contact=load, friction=False)
    plant.reset(panda.q_home)
    steps, stop, _, _ = plant.run(np.zeros(panda.nv), 20)
    assert (steps, stop, load.calls) == (20, PeriodStop.NONE, 21)  # the reset's and 20 steps
    assert plant.state.contact is not None


def test_plant_contact_is_the_contact_model_at_the_plants_state():
    """The contact the compiled plant evaluated equals the contact model's at that state."""
    session = Session(load_scenario("solanes2018_obstacle_midpoint"))
    session.reset()
    for _ in range(150):  # 3 s: the tool presses the surface
        assert session.step()
    sim = session.sim
    st = sim.plant.state
    assert st.force_normal > 1.0
    robot = sim.plant.robot
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, st.q, st.v)
    oMf = pin.updateFramePlacement(model, data, robot.tool_frame_id)
    vel = pin.getFrameVelocity(model, data, robot.tool_frame_id, pin.ReferenceFrame.LOCAL)
    R = oMf.rotation
    again = sim.contact.compute(st.t, R, oMf.translation, R @ vel.linear, R @ vel.angular)
    np.testing.assert_allclose(st.wrench_contact_tool, again.wrench_tool, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(st.contact.penetration, again.penetration, rtol=0, atol=1e-15)
    assert st.contact.obstacle_touched == again.obstacle_touched


def test_moving_surface_follows_its_schedules():
    """The plant's surface pose at each period is :meth:`Surface.state` at the plant's time."""
    session = Session(load_scenario("solanes2018_asmc_target_motion"))
    session.reset()
    surface = session.sim.contact.surface
    assert not surface.is_static
    for _ in range(100):
        assert session.step()
        st = session.sim.plant.state
        R, p, _, _ = surface.state(st.t)
        np.testing.assert_allclose(st.contact._R_surface_to_world, R, rtol=0, atol=1e-15)
        np.testing.assert_allclose(st.contact._p_surface_in_world, p, rtol=0, atol=1e-15)


def test_surface_twist_is_the_time_derivative_of_its_pose():
    """``v`` and ``w`` of a tilting, translating surface are the derivatives of ``p`` and ``R``.

    Central differences at 1e-6 s inside a ramp of the schedules (piecewise linear: the rates
    are constant there) are exact to round-off over the step.
    """
    spec = {
        "position": [0.5, 0.0, 0.1],
        "rpy": [0.1, -0.2, 0.3],
        "stiffness": 1e4,
        "tilt_schedule": [{"t": 0.0, "value": [0, 0, 0]}, {"t": 2.0, "value": [0.3, -0.2, 0.5]}],
        "translation_schedule": [
            {"t": 0.0, "value": [0, 0, 0]},
            {"t": 2.0, "value": [0.02, -0.01, 0.03]},
        ],
    }
    surface = Surface(spec)
    t, eps = 0.7, 1e-6  # [s]
    R, _, v, w = surface.state(t)
    R_up, p_up, _, _ = surface.state(t + eps)
    R_dn, p_dn, _, _ = surface.state(t - eps)
    np.testing.assert_allclose(v, (p_up - p_dn) / (2 * eps), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(w, pin.log3(R_up @ R_dn.T) / (2 * eps), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(R, rpy.rotation_from_urdf_rpy(np.add(spec["rpy"], 0.35 * np.array(
        [0.3, -0.2, 0.5]))), rtol=0, atol=1e-15)  # fmt: skip


def test_safety_limit_ends_the_period_at_the_step_that_crosses_it():
    """A press whose normal-force limit is 1 N stops at the first plant step above it."""
    session = Session(load_scenario("static_press", ["plant.safety.max_normal_force=1.0"]))
    session.reset()
    for _ in range(session.n_ticks):
        if not session.step():
            break
    stop = session.obs.stop
    assert stop is not None and stop.kind.name == "NORMAL_FORCE"
    st = session.sim.plant.state
    assert stop.value == st.force_normal > 1.0 == stop.limit
    assert session.obs.t < st.t  # stopped inside the period, at the plant step


def test_wrong_inputs_are_refused_with_their_name(panda):
    with pytest.raises(ValueError, match=r"pinocchio\.Model"):
        PlantCore(object(), 0, DT)
    core = PlantCore(panda.model, panda.tool_frame_id, DT)
    with pytest.raises(ValueError, match="tau_max must have 7 values"):
        core.set_tau_max(np.zeros(3))
    with pytest.raises(ValueError, match="tool frame index"):
        PlantCore(panda.model, 10_000, DT)
