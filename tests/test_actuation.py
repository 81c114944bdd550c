"""Actuation of the plant: the servo models and the command delay.

The servo models are checked against their own equations (a first-order velocity loop of the
declared bandwidth; the PD's static deflection under a load; exact load rejection by the
feed-forward of the measured external torque), the delay against the command series shifted by
the declared number of samples, and the default against the explicit declaration of today's PD.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from wbc.core.errors import ScenarioError
from wbc.model.robot import load_robot
from wbc.model.servos import SERVOS, ServoSpec, build_servo
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.plant import Plant

DT = 1e-3  # [s] the plant step of the bundled scenarios
STEPS_PER_TICK = 20  # 50 Hz control at 1 kHz


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


class ConstantWrench:
    """A contact model that pushes on the tool with a fixed wrench (tool frame) [N, N m]."""

    def __init__(self, wrench_tool):
        self.wrench_tool = np.asarray(wrench_tool, float)

    def compute(self, t, R_tool_to_world, p_tool_in_world, v_tool_origin_world, w_tool_world):
        return SimpleNamespace(
            wrench_tool=self.wrench_tool,
            force_normal=float(-self.wrench_tool[2]),
            elastic_energy=0.0,
            penetration=np.zeros(1),
        )


def rise_time_63(t: np.ndarray, y: np.ndarray) -> float:
    """When ``y`` (rising from 0 to 1) first reaches ``1 - 1/e``, linearly interpolated [s]."""
    level = 1.0 - math.exp(-1.0)
    k = int(np.argmax(y >= level))
    assert k > 0 and y[k] >= level > y[k - 1]
    return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


@pytest.mark.parametrize("bandwidth_hz", [2.0, 8.0, 25.0])
def test_velocity_servo_tracks_an_acceleration_step_with_its_bandwidth(panda, bandwidth_hz):
    """A step in the commanded acceleration reaches 63 % after 1 / (2 pi f_b).

    The servo's loop is the exact zero-order-hold discretisation of ``q'' = w_b (q'_c - q')``, so
    the acceleration at the plant steps ``t_k`` is ``a_0 (1 - exp(-w_b t_k))``. The rise time is
    read by linear interpolation between samples, whose error on a curve of curvature ``w_b^2
    e^-1`` and slope ``w_b e^-1`` is at most ``w_b dt^2 / 8`` [s], i.e. a relative error of the
    identified bandwidth of at most ``(w_b dt)^2 / 8``.
    """
    plant = Plant(panda, dt=DT, friction=False,
                  servo=ServoSpec(type="velocity", bandwidth_hz=bandwidth_hz))  # fmt: skip
    plant.reset(panda.q_home)
    omega = 2 * math.pi * bandwidth_hz
    step = np.linspace(0.2, 0.8, panda.nv)  # [rad/s^2] a different step on every joint
    n = int(5.0 / (omega * DT)) + 2  # five time constants
    t, a = np.empty(n), np.empty((n, panda.nv))
    for k in range(n):
        st = plant.step(step)
        t[k], a[k] = st.t - DT, st.a  # the acceleration of the step that started at t - dt
    bound = (omega * DT) ** 2 / 8 * 1.01  # (1 % for the variation of the curvature over a step)
    for j in range(panda.nv):
        f_identified = 1.0 / (2 * math.pi * rise_time_63(t, a[:, j] / step[j]))
        assert abs(f_identified / bandwidth_hz - 1.0) <= bound, (j, f_identified)
    np.testing.assert_allclose(a[-1], step * (1 - math.exp(-omega * t[-1])), rtol=1e-9)


def test_pd_servo_deflects_under_load_as_its_gain_predicts(panda):
    """At rest under a load the PD holds ``K_p M(q) (q_r - q) = -J^T F``: the servo is soft.

    The static balance of the arm ``M q'' + h = tau + J^T F`` with the servo's
    ``tau = M (K_p e) + h`` (computed torque, ``e = q_r - q``) gives ``e = -M^{-1} J^T F / K_p``,
    with ``M`` and ``J`` at the deflected configuration.
    """
    load = ConstantWrench([10.0, 0.0, -30.0, 0.0, 0.5, 0.0])  # [N, N m]: a press
    plant = Plant(panda, dt=DT, contact=load, friction=False)
    st = plant.reset(panda.q_home)
    for _ in range(3000):  # 3 s: sixty time constants of the critically damped 20 rad/s loop
        st = plant.step(np.zeros(panda.nv))
    kp = panda.spec.joint_controller.kp
    M = pin.crba(panda.model, panda.model.createData(), st.q)
    M = np.triu(M) + np.triu(M, 1).T
    predicted = np.linalg.solve(M, plant.external_torque()) / kp  # q - q_r [rad]
    deflection = pin.difference(panda.model, panda.q_home, st.q)
    np.testing.assert_allclose(deflection, predicted, rtol=1e-6, atol=1e-12)
    J = panda.snapshot(st.q, st.v, 0.0).jacobian_tool_local
    dz = (J @ deflection)[2]
    print(f"pd servo under 30 N along tool z: {1e3 * dz:.1f} mm, {-30.0 / dz:.0f} N/m")
    assert abs(dz) > 5e-3  # [m] the soft servo of the issue: ~1.7 kN/m, so ~17 mm


@pytest.mark.parametrize("servo", [{"type": "computed_torque", "bandwidth_hz": 10.0},
                                   {"type": "velocity", "bandwidth_hz": 10.0}])  # fmt: skip
def test_load_feed_forward_servos_achieve_the_commanded_acceleration_under_load(panda, servo):
    """Solanes eq. (5) under load: the measured ``J^T F`` fed forward cancels the contact load.

    Commanded: a smooth acceleration on every joint; the arm's acceleration must equal the
    command (computed_torque) or its first-order response (velocity) whatever the load, to
    round-off, and a press must not move a held arm.
    """
    load = ConstantWrench([10.0, -5.0, -30.0, 0.2, 0.5, -0.1])  # [N, N m]
    spec = ServoSpec(**servo)
    loaded = Plant(panda, dt=DT, contact=load, friction=False, servo=spec)
    free = Plant(panda, dt=DT, friction=False, servo=spec)
    loaded.reset(panda.q_home)
    free.reset(panda.q_home)
    for k in range(500):
        cmd = 0.3 * np.sin(2 * np.pi * 1.0 * k * DT + np.arange(panda.nv))  # [rad/s^2]
        a_loaded, a_free = loaded.step(cmd).a, free.step(cmd).a
        np.testing.assert_allclose(a_loaded, a_free, rtol=0, atol=1e-9)
        if servo["type"] == "computed_torque":
            np.testing.assert_allclose(a_loaded, cmd, rtol=0, atol=1e-9)
    held = Plant(panda, dt=DT, contact=load, friction=False, servo=spec)
    held.reset(panda.q_home)
    for _ in range(500):
        st = held.step(np.zeros(panda.nv))
    assert np.max(np.abs(pin.difference(panda.model, panda.q_home, st.q))) < 1e-10  # [rad]


def test_command_delay_in_plant_steps_shifts_the_applied_series_exactly(panda):
    delay = 7  # [plant steps]
    plant = Plant(panda, dt=DT, command_delay_steps=delay)
    plant.reset(panda.q_home)
    rng = np.random.default_rng(3)
    commands = 0.1 * rng.standard_normal((60, panda.nv))  # [rad/s^2]
    applied = []
    for c in commands:
        plant.step(c)
        applied.append(plant.applied_command.copy())
    applied = np.array(applied)
    assert np.array_equal(applied[delay:], commands[:-delay])  # the same bits, 7 steps later
    assert np.array_equal(applied[:delay], np.zeros((delay, panda.nv)))  # the hold command


def test_torque_actuation_holds_the_initial_state_until_the_delayed_command_arrives(panda):
    plant = Plant(panda, dt=DT, actuation="torque", friction=False, command_delay_steps=5)
    plant.reset(panda.q_home)
    for _ in range(5):
        st = plant.step(np.zeros(panda.nv))  # zero torque: the arm would fall without the hold
        np.testing.assert_allclose(st.a, 0.0, atol=1e-9)


def _closed_loop(overrides, ticks):
    """The free-space circle for ``ticks`` ticks: controller commands and applied commands."""
    session = Session(load_scenario("free_space_circle", ["duration=2", *overrides]))
    session.reset()
    commanded, applied = [], []
    for _ in range(ticks):
        assert session.step(), session.stop_reason
        commanded.append(session.controller.last.command.copy())
        applied.append(session.plant.applied_command.copy())
    return session, np.array(commanded), np.array(applied)


def test_command_delay_in_control_periods_delays_by_exactly_that_many_ticks():
    """With ``periods: 2`` the plant applies, all through period k, the command of tick k - 2."""
    n = 2
    session, commanded, applied = _closed_loop([f"plant.command_delay.periods={n}"], 60)
    assert session.plant.command_delay_steps == n * STEPS_PER_TICK
    assert np.array_equal(applied[n:], commanded[:-n])
    assert np.array_equal(applied[:n], np.zeros((n, session.robot.nv)))
    # and the plant's steps and periods add up: 1 period + 20 steps is 2 periods
    _, commanded2, applied2 = _closed_loop(
        ["plant.command_delay.periods=1", f"plant.command_delay.steps={STEPS_PER_TICK}"], 30
    )
    assert np.array_equal(applied2[n:], commanded2[:-n])


def test_the_default_servo_is_the_declared_pd_bit_for_bit():
    """No ``plant.servo``, an explicit pd with the robot's gains, and a zero delay: same bits."""
    runs = [
        _closed_loop([], 40)[1],
        _closed_loop(["plant.servo={type: pd, kp: 400.0, kd: 40.0}"], 40)[1],
        _closed_loop(["plant.command_delay={periods: 0, steps: 0}"], 40)[1],
    ]
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])


def test_every_servo_has_a_build_time_stability_check(panda):
    stable = {
        "pd": {},
        "computed_torque": {"bandwidth_hz": 20.0},
        "velocity": {"bandwidth_hz": 5.0},
    }
    assert set(stable) == set(SERVOS.names())
    for name, params in stable.items():
        servo = build_servo(panda.model, ServoSpec(type=name, **params), DT)
        assert 0.0 <= servo.spectral_radius() < 1.0
    # a 400 Hz position loop: kd dt = 5 > 2 at 1 ms
    with pytest.raises(ValueError, match=r"unstable at the plant step dt = 0.001 s"):
        build_servo(panda.model, ServoSpec(type="computed_torque", bandwidth_hz=400.0), DT)


@pytest.mark.parametrize(
    ("servo", "message"),
    [
        ("{type: velocity}", r"servo velocity needs bandwidth_hz"),
        ("{type: velocity, bandwidth_hz: 5.0, kp: 100.0}", r"not kp / kd"),
        ("{type: pd, bandwidth_hz: 5.0}", r"not bandwidth_hz"),
        ("{type: computed_torque, bandwidth_hz: 5.0, kd: 3.0}", r"not both"),
        ("{type: velocty, bandwidth_hz: 5.0}", r"velocity"),
        ("{type: computed_torque, bandwidth_hz: 400.0}", r"unstable at the plant step"),
    ],
)
def test_bad_servo_declarations_name_the_place(servo, message):
    with pytest.raises(ScenarioError, match=message) as err:
        Session(load_scenario("free_space_circle", [f"plant.servo={servo}"]))
    assert "plant.servo" in str(err.value)
