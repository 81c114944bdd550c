"""The compiled cooperative_force task and parameter_adaptation step (CooperativeForceCore).

Its signals over several ticks (filters included), its friction columns, rows and adaptation step
against the law written here in NumPy (Gierlak 2021, (5)-(39)), and its Jacobian (A3) against
central differences of point D along the motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from wbc._core import CooperativeForceCore, gierlak_regressors

from wbc.papers.gierlak2021 import model as gk
from wbc.papers.gierlak2021 import regressor as gr
from wbc.papers.gierlak2021.cooperative_force import CooperativeForce
from wbc.papers.gierlak2021.parameter_adaptation import ParameterAdaptation
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

S = np.array([1.0, 1.0, -1.0])  # task axes (x, y, -z) from world axes
T = gk.paper_from_pin_matrix()
RTOL = 1e-12  # the same operations as the NumPy law, in another summation order at most


TASK = "controller.stack.levels[0].tasks[0]"


def session_of(coordinates: str) -> Session:
    s = Session(
        load_scenario(
            "gierlak2021_depression",
            [
                "duration=0.2",
                f"{TASK}.friction_coordinates={coordinates}",
            ],
        )
    )
    s.reset()
    return s


def law(session: Session) -> CooperativeForce:
    return next(t for t in session.stack.tasks if isinstance(t, CooperativeForce))


def snapshots(session: Session, n: int, seed: int) -> list:
    """Consecutive snapshots near the working configurations, pressing on the tool."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        q2 = rng.uniform(0.4, 1.0)
        q = np.array([rng.uniform(-0.5, 0.5), q2, -q2 + rng.uniform(-0.2, 0.2)])
        wrench = np.array([*rng.uniform(-0.5, 0.5, 2), rng.uniform(-12.0, -2.0), 0.0, 0.0, 0.0])
        qd = gk.pin_from_paper_v(rng.uniform(-0.3, 0.3, 3))
        out.append(session.robot.snapshot(gk.pin_from_paper_q(q), qd, 12.0 + 1e-3 * k, wrench))
    return out


class NumpyFilter:
    """The state-variable differentiator, written out: x <- e^(A dt) x + b u."""

    def __init__(self, cutoff_hz: float, dt: float):
        w = 2.0 * math.pi * cutoff_hz
        e = math.exp(-w * dt)
        self.ad = np.array([[(1 + w * dt) * e, dt * e], [-w * w * dt * e, (1 - w * dt) * e]])
        self.bd = np.array([1 - (1 + w * dt) * e, w * w * dt * e])
        self.x = None

    def step(self, u: float) -> float:
        self.x = np.array([u, 0.0]) if self.x is None else self.ad @ self.x + self.bd * u
        return float(self.x[1])


@pytest.mark.parametrize("coordinates", ["paper", "joints"])
def test_signals_rows_and_adaptation_follow_the_law_in_numpy(coordinates):
    session = session_of(coordinates)
    task = law(session)
    updater = next(u for u in session.controller.updaters if isinstance(u, ParameterAdaptation))
    task.reset()
    updater.reset()
    p, m, dt = task.params, task.model, task.ctx.dt
    force_filter = NumpyFilter(p.force_filter_hz, dt)
    accel_filter = NumpyFilter(p.acceleration_filter_hz, dt)
    lam_tau, w, lam_n = np.array(p.lambda_tangential), p.w_delta, p.lambda_normal
    for snap in snapshots(session, 6, seed=31):
        p_tau, p_n = task.p_hat_tau.copy(), task.p_hat_n.copy()
        updater.update(snap, None)
        task.compute(snap)
        sg = task.signals(snap)
        # measurements: (A2)-(A3) in task axes, Lambda, the filters
        q = T @ snap.q
        qd = T @ snap.v
        J = S[:, None] * gk.tip_jacobian(q, m)
        np.testing.assert_allclose(sg.q, q, rtol=RTOL)
        np.testing.assert_allclose(sg.c, S * gk.tip_position(q, m), rtol=RTOL)
        np.testing.assert_allclose(sg.jacobian, J, rtol=RTOL, atol=1e-15)
        c_dot = J @ qd
        np.testing.assert_allclose(sg.c_dot, c_dot, rtol=RTOL, atol=1e-15)
        lam = S * (snap.rotation_tool_to_world @ snap.wrench_in_tool[:3])
        np.testing.assert_allclose(sg.lam, lam, rtol=RTOL)
        f_en = -lam[2]
        f_en_dot = force_filter.step(f_en)
        c_n_ddot = accel_filter.step(c_dot[2])
        assert sg.force == pytest.approx(f_en, rel=RTOL)
        assert sg.force_dot == pytest.approx(f_en_dot, rel=1e-9, abs=1e-9)
        # errors (5)-(7), (9)-(10), (14)
        ref, ref_d, ref_dd = task.path.evaluate(snap.t)
        f_end, f_end_d, f_end_dd = task.force.evaluate(snap.t)
        e_tau, e_tau_dot = ref[:2] - sg.c[:2], ref_d[:2] - c_dot[:2]
        delta = sg.c[2] + ref[2] - f_end / p.stiffness
        delta_dot = c_dot[2] + ref_d[2] - f_end_d / p.stiffness
        delta_ddot = c_n_ddot + ref_dd[2] - f_end_dd / p.stiffness
        e_f, e_f_dot = f_end - f_en, f_end_d - f_en_dot
        s = [*(e_tau_dot + lam_tau * e_tau), e_f_dot - w * delta_dot + lam_n * (e_f - w * delta)]
        np.testing.assert_allclose(sg.s, s, rtol=1e-9, atol=1e-9)
        v = [*(ref_d[:2] + lam_tau * e_tau), f_end_d - w * delta_dot + lam_n * (e_f - w * delta)]
        v_dot = [
            *(ref_dd[:2] + lam_tau * e_tau_dot),
            f_end_dd - w * delta_ddot + lam_n * (e_f_dot - w * delta_dot),
        ]
        np.testing.assert_allclose(sg.v, v, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(sg.v_dot, v_dot, rtol=1e-9, atol=1e-6)
        if coordinates == "joints":  # columns p8..p13: J^-T T^-T e_i times v_pin_i, tanh(...)
            B = np.linalg.inv(J).T @ np.linalg.inv(T).T
            switch = np.tanh(snap.v / p.coulomb_smoothing)
            np.testing.assert_allclose(sg.y_tau[:, 13:16], B[:2] * snap.v, rtol=1e-10)
            np.testing.assert_allclose(sg.y_tau[:, 16:19], B[:2] * switch, rtol=1e-10)
            np.testing.assert_allclose(sg.y_n[0, 9:11], B[2, 1:] * snap.v[1:], rtol=1e-10)
            np.testing.assert_allclose(sg.y_n[0, 11:13], B[2, 1:] * switch[1:], rtol=1e-10)
        # (38)-(39), one Euler step from the estimates before the tick
        s = sg.s
        rate_tau = updater.gamma_tau * (
            sg.y_tau.T @ s[:2] - updater.params.k_tau * np.linalg.norm(s[:2]) * p_tau
        )
        rate_n = updater.gamma_n * (sg.y_n[0] * s[2] - updater.params.k_n * abs(s[2]) * p_n)
        np.testing.assert_allclose(task.p_hat_tau, p_tau + dt * rate_tau, rtol=RTOL, atol=1e-300)
        np.testing.assert_allclose(task.p_hat_n, p_n + dt * rate_n, rtol=RTOL, atol=1e-300)
        # (17) and the rows tau = T^T J^T U
        norm = math.sqrt(s[0] ** 2 + s[1] ** 2 + p.robust_width_tangential**2)
        r = [*(-p.robust_tangential * s[:2] / norm)]
        r.append(-p.robust_normal * math.tanh(s[2] / p.robust_width_normal))
        kd = np.array([*p.kd_tangential, p.kd_normal])
        f_hat = np.concatenate([sg.y_tau @ task.p_hat_tau, sg.y_n @ task.p_hat_n])
        U = kd * s + f_hat - lam - np.array(r)
        np.testing.assert_allclose(task.b, T.T @ (J.T @ U), rtol=1e-10)
        np.testing.assert_array_equal(task.A[:, task.ctx.formulation.tau], np.eye(3))
        assert task.error[2] == pytest.approx(e_f - w * delta, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("smoothing", [0.0, 0.01])
def test_regressors_are_the_symbolic_ones(smoothing):
    """(A1)-(A10) written out in C++ against the CasADi derivation (23)-(24), x y z axes."""
    m = gk.TABLE_A1
    geometry = np.array([m.l1, m.l2, m.l3, m.gravity])
    rng = np.random.default_rng(33)
    for _ in range(50):
        q2 = rng.uniform(0.4, 1.0)
        q = np.array([rng.uniform(-0.5, 0.5), q2, -q2 + rng.uniform(-0.2, 0.2)])
        qd, v, vd = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-10, 10, 3)
        y_tau_t, y_n = gierlak_regressors(q, qd, v, vd, geometry, smoothing)
        ref_tau, ref_n = gr.regressors(q, qd, v, vd, m, smoothing)
        scale = max(1.0, np.abs(ref_tau).max(), np.abs(ref_n).max())  # [N per unit of p_i]
        np.testing.assert_allclose(y_tau_t.T, ref_tau, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(y_n, ref_n[0], rtol=0, atol=1e-13 * scale)


def test_a_singular_jacobian_is_refused():
    """Links 2 and 3 aligned (q3 = q2, equal lengths): two equal columns of (A3)."""
    q = np.array([0.3, 0.7, 0.7])
    geometry = np.array([gk.TABLE_A1.l1, 0.25, 0.25, gk.TABLE_A1.gravity])  # [m, m, m, m/s^2]
    with pytest.raises(ValueError, match="gierlak_regressors: singular configuration"):
        gierlak_regressors(q, np.zeros(3), np.zeros(3), np.zeros(3), geometry, 0.01)


def test_jacobian_against_central_differences_of_point_d():
    """dc/dt = J q' along q_pin(t) = q_pin + v_pin t, c from (A2) at the measured joints."""
    session = session_of("paper")
    task = law(session)
    h = 1e-5  # [s]: truncation ~ h^2 |c'''| ~ 1e-11 m/s, round-off ~ 1e-16 / h
    for snap in snapshots(session, 5, seed=32):
        sg = task.signals(snap)
        c_dot = sg.c_dot.copy()
        plus, _ = task._kinematics(T @ (snap.q + h * snap.v))
        minus, _ = task._kinematics(T @ (snap.q - h * snap.v))
        np.testing.assert_allclose(c_dot, (plus - minus) / (2 * h), atol=1e-9)


def test_bad_arrays_are_refused_with_the_argument_named():
    session = session_of("paper")
    core = law(session).core
    z3 = np.zeros(3)
    with pytest.raises(ValueError, match="measure: rotation must have shape"):
        core.measure(z3, z3, np.eye(2), np.zeros(6), z3, z3, z3, 0.0, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="compute: b must have 3 values"):
        core.compute(1.0, np.zeros((3, 3)), np.zeros(4))
    with pytest.raises(ValueError, match="CooperativeForceCore: p_hat_n0 must have 13 values"):
        CooperativeForceCore(
            [0.35, 0.026, 0.2, 0.2, 0.16, 9.81], 1e4, [3, 3], 3.5, [1, 1, 1], [0, 0, 1, 1], 0.01,
            False, 1e-3, 20.0, 20.0, [0.0] * 19, [0.0] * 12,
        )  # fmt: skip
