"""Gierlak (2021) law: filters, regressors in task axes, the law's rows, adaptation, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbc.core.errors import ScenarioError, WbcError
from wbc.papers.gierlak2021 import model as gk
from wbc.papers.gierlak2021 import regressor as gr
from wbc.papers.gierlak2021.cooperative_force import CooperativeForce, StateVariableDifferentiator
from wbc.papers.gierlak2021.parameter_adaptation import (
    GAMMA_N_A31,
    GAMMA_TAU_A30,
    ParameterAdaptation,
)
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

TASK = "controller.stack.levels[0].tasks[0]"
S = np.diag([1.0, 1.0, -1.0])  # task axes (x, y, -z) from world axes


@pytest.fixture(scope="module")
def session() -> Session:
    s = Session(load_scenario("gierlak2021_depression", ["duration=0.2"]))
    s.reset()
    return s


def law(session: Session) -> CooperativeForce:
    return next(t for t in session.stack.tasks if isinstance(t, CooperativeForce))


def random_snapshot(session: Session, rng: np.random.Generator, wrench=None):
    """A snapshot near the working configurations (paper q2 in 0.4..1.0, q3 = -q2 + noise)."""
    q2 = rng.uniform(0.4, 1.0)
    q = np.array([rng.uniform(-0.5, 0.5), q2, -q2 + rng.uniform(-0.2, 0.2)])
    qd = rng.uniform(-0.3, 0.3, 3)
    w = np.zeros(6) if wrench is None else wrench
    return session.robot.snapshot(gk.pin_from_paper_q(q), gk.pin_from_paper_v(qd), 12.0, w)


# -- filters ---------------------------------------------------------------------------------


def test_differentiator_tracks_a_ramp_and_a_slow_sine():
    dt = 1e-3
    f = StateVariableDifferentiator(20.0, dt)
    t = np.arange(0.0, 1.0, dt)
    out = np.array([f.step(3.0 * s + 1.0) for s in t])
    # a ramp is followed with a lag 2 / omega, up to the sample-and-hold (within one period)
    lag = 2.0 / (2.0 * math.pi * 20.0)
    assert out[-1, 1] == pytest.approx(3.0, rel=2.0 * math.pi * 20.0 * dt / 2)
    assert out[-1, 0] == pytest.approx(3.0 * (t[-1] - lag) + 1.0, abs=3.0 * dt)
    f.reset()
    omega = 2.0 * math.pi * 0.5  # far below the cut-off: small amplitude and phase errors
    rates = np.array([f.step(math.sin(omega * s))[1] for s in np.arange(0.0, 4.0, dt)])
    expected = omega * np.cos(omega * (np.arange(0.0, 4.0, dt) - lag))
    assert np.max(np.abs(rates[2000:] - expected[2000:])) < 0.01 * omega


# -- regressors ------------------------------------------------------------------------------


def test_smoothed_regressors_reproduce_f_and_the_fast_evaluator_matches():
    rng = np.random.default_rng(21)
    p_tau, p_n = gr.parameters_tau(), gr.parameters_n()
    evaluator = gr.RegressorEvaluator(smoothing=0.01)
    function = gr._regressor_function()
    geometry = [gk.TABLE_A1.l1, gk.TABLE_A1.l2, gk.TABLE_A1.l3, gk.TABLE_A1.gravity]
    for _ in range(10):
        q2 = rng.uniform(0.2, 1.0)
        q = np.array([rng.uniform(-1, 1), q2, q2 + rng.uniform(-2.0, -0.4)])
        qd = rng.uniform(-0.05, 0.05, 3)  # inside the tanh band of 0.01 rad/s and beyond
        v, vd = rng.normal(size=3) * [0.1, 0.1, 50.0], rng.normal(size=3) * [0.1, 0.1, 50.0]
        y_tau, y_n = evaluator(q, qd, v, vd)
        slow_tau, slow_n = (np.asarray(m) for m in function(q, qd, v, vd, geometry, 0.01))
        np.testing.assert_allclose(y_tau, slow_tau, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(y_n, slow_n, rtol=1e-14, atol=1e-14)
        f = gr.compensation_term(q, qd, v, vd, smoothing=0.01)
        scale = max(1.0, np.abs(f).max())
        np.testing.assert_allclose(y_tau @ p_tau, f[:2], atol=1e-9 * scale)
        np.testing.assert_allclose(y_n @ p_n, f[2:], atol=1e-9 * scale)


@pytest.mark.parametrize("coordinates", ["paper", "joints"])
def test_task_regressors_give_f_in_task_axes(coordinates):
    """Y p of the task equals A E v' + H E v + B for the friction of its coordinates (A1)."""
    s = Session(
        load_scenario("gierlak2021_depression", [f"{TASK}.friction_coordinates={coordinates}"])
    )
    s.reset()
    task = law(s)
    rng = np.random.default_rng(22)
    params = gk.TABLE_A1
    T = gk.paper_from_pin_matrix()
    p_tau, p_n = gr.parameters_tau(params), gr.parameters_n(params)
    for _ in range(8):
        snap = random_snapshot(s, rng)
        sg = task.signals(snap)
        q, qd = sg.q, sg.qd
        A, H, _ = gk.task_space_dynamics(q, qd, params)
        J = gk.tip_jacobian(q, params)
        if coordinates == "paper":
            friction = gk.friction(qd, params, smoothing=0.01)
        else:
            v_pin = snap.v
            f_pin = [params.p8, params.p9, params.p10] * v_pin
            f_pin += [params.p11, params.p12, params.p13] * np.tanh(v_pin / 0.01)
            friction = np.linalg.solve(T.T, f_pin)
        B = np.linalg.solve(J.T, friction + gk.gravity(q, params))
        E = np.diag([1.0, 1.0, params.compliance])
        v_xyz, vd_xyz = S @ sg.v, S @ sg.v_dot
        f_c = S @ (A @ E @ vd_xyz + H @ E @ v_xyz + B)
        scale = max(1.0, np.abs(f_c).max())
        np.testing.assert_allclose(sg.y_tau @ p_tau, f_c[:2], atol=1e-9 * scale)
        np.testing.assert_allclose(sg.y_n @ p_n, f_c[2:], atol=1e-9 * scale)


# -- the law ---------------------------------------------------------------------------------


def test_rows_realise_17_as_joint_torques(session):
    task = law(session)
    task.reset()
    rng = np.random.default_rng(23)
    wrench = np.array([0.3, -0.2, -8.0, 0.0, 0.0, 0.0])  # pressing: F_z < 0 in the tool frame
    snap = random_snapshot(session, rng, wrench)
    task.compute(snap)
    sg = task.signals(snap)
    p = task.params
    # measured force on the robot in task axes and the pressing force
    force_world = snap.rotation_tool_to_world @ wrench[:3]
    np.testing.assert_allclose(sg.lam, S @ force_world)
    assert sg.force == pytest.approx(force_world[2])
    # (17) assembled by hand
    kd = np.array([*p.kd_tangential, p.kd_normal])
    f_hat = np.concatenate([sg.y_tau @ task.p_hat_tau, sg.y_n @ task.p_hat_n])
    s = sg.s
    r_tau = -p.robust_tangential * s[:2] / math.sqrt(s[0] ** 2 + s[1] ** 2 + 1e-8)
    r_n = -p.robust_normal * math.tanh(s[2] / p.robust_width_normal)
    U = kd * s + f_hat - sg.lam - np.array([*r_tau, r_n])
    np.testing.assert_allclose(task.u_pd + task.u_comp + task.u_force + task.u_robust, U)
    # U = J^-T u (A1) and tau_pin = T^T u
    u = sg.jacobian.T @ U
    tau_pin = gk.pin_from_paper_tau(u)
    nv = 3
    np.testing.assert_allclose(task.A[:, nv:], np.eye(3))
    np.testing.assert_allclose(task.A[:, :nv], 0.0)
    np.testing.assert_allclose(task.b, tau_pin, rtol=1e-12)
    # power: the joint torques do the same work as U on the tip velocity
    assert tau_pin @ snap.v == pytest.approx(U @ sg.c_dot, rel=1e-9)


def test_filtered_errors_are_9_and_10(session):
    task = law(session)
    task.reset()
    rng = np.random.default_rng(24)
    snap = random_snapshot(session, rng, np.array([0.0, 0.0, -6.0, 0.0, 0.0, 0.0]))
    sg = task.signals(snap)
    p = task.params
    ref, ref_d, _ = task.path.evaluate(snap.t)
    f_end, f_end_d, _ = task.force.evaluate(snap.t)
    c = S @ gk.tip_position(sg.q)
    np.testing.assert_allclose(sg.c, c)
    e = ref[:2] - c[:2]
    e_d = ref_d[:2] - sg.c_dot[:2]
    np.testing.assert_allclose(sg.s[:2], e_d + np.array(p.lambda_tangential) * e)  # (9)
    delta = c[2] - (-ref[2]) - f_end / p.stiffness  # (7), c_n_nom = -w in task axes
    assert sg.delta == pytest.approx(delta)
    # first sample: the differentiator starts at rest, so F_en' = 0
    e_f, e_f_d = f_end - sg.force, f_end_d - 0.0
    w = p.w_delta
    s_n = e_f_d - w * sg.delta_dot + p.lambda_normal * (e_f - w * delta)  # (10)
    assert sg.s[2] == pytest.approx(s_n)
    # v = theta' + s, (12)-(14): the tangential part is the reference velocity
    np.testing.assert_allclose(sg.v[:2] - sg.s[:2], sg.c_dot[:2])
    assert sg.v[2] - sg.s[2] == pytest.approx(f_end_d - e_f_d)


def test_adaptation_step_is_38_and_39(session):
    task = law(session)
    task.reset()
    updater = next(u for u in session.controller.updaters if isinstance(u, ParameterAdaptation))
    rng = np.random.default_rng(25)
    snap = random_snapshot(session, rng, np.array([0.1, 0.0, -5.0, 0.0, 0.0, 0.0]))
    before_tau, before_n = task.p_hat_tau.copy(), task.p_hat_n.copy()
    updater.update(snap, None)
    sg = task.signals(snap)
    dt, k = updater.dt, 0.01
    s_tau, s_n = sg.s[:2], sg.s[2]
    g_tau, g_n = np.array(GAMMA_TAU_A30), np.array(GAMMA_N_A31)
    rate_tau = g_tau * (sg.y_tau.T @ s_tau) - k * np.linalg.norm(s_tau) * g_tau * before_tau
    rate_n = g_n * (sg.y_n[0] * s_n) - k * abs(s_n) * g_n * before_n
    np.testing.assert_allclose(task.p_hat_tau, before_tau + dt * rate_tau, rtol=1e-12)
    np.testing.assert_allclose(task.p_hat_n, before_n + dt * rate_n, rtol=1e-12)
    task.reset()
    np.testing.assert_array_equal(task.p_hat_tau, task.p_hat_tau0)


def test_initial_estimates_follow_table_a1_and_the_stiffness_guess():
    s = Session(
        load_scenario(
            "gierlak2021_depression",
            [f"{TASK}.estimate_scale=0.5", f"{TASK}.estimate_stiffness=2000"],
        )
    )
    task = law(s)
    guess = gk.GierlakParameters(
        **{f"p{i}": 0.5 * getattr(gk.TABLE_A1, f"p{i}") for i in range(1, 14)}, k_e=2000.0
    )
    np.testing.assert_allclose(task.p_hat_tau, gr.parameters_tau(guess))
    np.testing.assert_allclose(task.p_hat_n, gr.parameters_n(guess))


# -- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["robot=panda"], "written for Gierlak's 3-DOF arm"),
        (["controller.stack.formulation=acceleration"], "needs the torque formulation"),
        ([f"{TASK}.force=nowhere"], "nowhere"),
        ([f"{TASK}.force=path"], "is not a scalar"),
        ([f"{TASK}.kd_tangential=[1.0, 0.0]"], "gains must be > 0"),
        ([f"{TASK}.friction_coordinates=world"], "paper"),
        (["controller.updaters[0].gamma_n=[1.0, 2.0]"], "gamma_n needs 13 entries"),
        (["controller.updaters[0].gamma_tau=" + str([1.0] * 18 + [-1.0])], "must be > 0"),
    ],
)
def test_bad_configuration_names_the_cause(overrides, message):
    with pytest.raises(ScenarioError, match=message):
        Session(load_scenario("gierlak2021_depression", overrides))


def test_adaptation_needs_a_cooperative_task():
    with pytest.raises(WbcError, match="no parameter estimates"):
        Session(
            load_scenario("gierlak2021_depression", ["controller.updaters[0].task=torque_limits"])
        )


def test_force_only_scenario_is_the_depression_scenario_with_w_delta_zero():
    base = load_scenario("gierlak2021_depression", [f"{TASK}.w_delta=0.0"]).raw
    other = load_scenario("gierlak2021_force_only").raw
    for raw in (base, other):
        raw.pop("name")
        raw.pop("description")
        raw["controller"]["stack"].pop("name")
    assert base == other
