"""Gierlak (2021) 3-DOF arm: Pinocchio model vs the paper's (A2)-(A10), URDF, regressors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from wbc.papers.gierlak2021 import model as gk
from wbc.papers.gierlak2021 import regressor as gr

REPO_URDF = Path(__file__).resolve().parents[1] / "robots" / "gierlak3dof.urdf"
N_STATES = 20


def random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Paper q, qd away from the singularities of (A3): reach > 0.09 m, |sin(q3 - q2)| > 0.38."""
    q2 = rng.uniform(0.2, 1.0)
    q = np.array([rng.uniform(-np.pi, np.pi), q2, q2 + rng.uniform(-2.0, -0.4)])
    return q, rng.uniform(-2.0, 2.0, 3)


def states(seed: int, n: int = N_STATES):
    rng = np.random.default_rng(seed)
    return [random_state(rng) for _ in range(n)]


def full_mass_matrix(model: pin.Model, data: pin.Data, q_pin: np.ndarray) -> np.ndarray:
    M = pin.crba(model, data, q_pin)
    return np.triu(M) + np.triu(M, 1).T


def with_fitted(params: gk.GierlakParameters) -> gk.GierlakParameters:
    """The table with p1..p7 replaced by what the fitted rigid bodies give."""
    fitted = gk.fit_inertial_parameters(params).base_parameters
    return dataclasses.replace(params, **{f"p{i + 1}": float(v) for i, v in enumerate(fitted)})


# -- inertial fit ----------------------------------------------------------------------------


def test_fit_of_table_a1_is_exact_and_physically_consistent():
    fit = gk.fit_inertial_parameters()
    assert fit.exact
    report = gk.fit_report()
    assert list(report) == [f"p{i}" for i in range(1, 8)]
    assert max(abs(v) for v in report.values()) < 1e-12
    for body in dataclasses.astuple(fit.inertial, tuple_factory=list):
        inertial = gk.BodyInertial(*body)
        assert inertial.is_physically_consistent()
        assert np.all(np.linalg.eigvalsh(np.diag(inertial.inertia)) > 0.0)
    # p3 = p6 in Table A1 forces I2yy = I2xx + I2zz: link 2 sits on the triangle inequality.
    i2xx, i2yy, i2zz = fit.inertial.link2.inertia
    assert i2xx + i2zz == pytest.approx(i2yy, rel=1e-14)


def test_unreachable_table_gives_closest_valid_set_and_reports_it():
    params = dataclasses.replace(gk.TABLE_A1, p3=0.70)  # p3 > p6 would need I2xx + I2zz < I2yy
    fit = gk.fit_inertial_parameters(params)
    assert not fit.exact
    assert fit.method == "least squares"
    bodies = (fit.inertial.link1, fit.inertial.link2, fit.inertial.link3, fit.inertial.tip)
    assert all(b.is_physically_consistent() for b in bodies)
    report = gk.fit_report(params)
    target = params.base_parameters[:7]
    np.testing.assert_allclose(
        list(report.values()), (fit.base_parameters - target) / target, rtol=0, atol=1e-15
    )
    assert report["p3"] < -1e-3 and report["p6"] > 1e-3  # the conflict is split between both
    assert max(abs(report[k]) for k in ("p1", "p2", "p4", "p7")) < 1e-9
    # The Pinocchio model is then exactly the paper form with the fitted p_i.
    model = gk.build_model(params)
    data = model.createData()
    for q, _ in states(seed=5, n=5):
        M_paper = gk.paper_from_pin_joint_matrix(
            full_mass_matrix(model, data, gk.pin_from_paper_q(q))
        )
        np.testing.assert_allclose(M_paper, gk.mass_matrix(q, with_fitted(params)), atol=1e-12)


# -- Pinocchio model vs the paper's dynamics -------------------------------------------------


def test_pinocchio_dynamics_match_paper_form():
    params = gk.TABLE_A1
    deviation = max(abs(v) for v in gk.fit_report(params).values())
    model = gk.build_model(params)
    data = model.createData()
    assert (model.nq, model.nv) == (3, 3)
    for q, qd in states(seed=1):
        q_pin, v_pin = gk.pin_from_paper_q(q), gk.pin_from_paper_v(qd)
        M = gk.paper_from_pin_joint_matrix(full_mass_matrix(model, data, q_pin))
        C = gk.paper_from_pin_joint_matrix(pin.computeCoriolisMatrix(model, data, q_pin, v_pin))
        g = gk.paper_from_pin_tau(pin.computeGeneralizedGravity(model, data, q_pin))
        M_ref = gk.mass_matrix(q, params)
        C_ref = gk.coriolis_matrix(q, qd, params)
        g_ref = gk.gravity(q, params)
        # Each entry is a sum of p_i times factors of order one (|l_i| < 1 m, |qd| <= 2 rad/s).
        tol = max(1e-9, 10.0 * deviation * np.abs(params.base_parameters[:7]).sum() * 4.0)
        np.testing.assert_allclose(M, M_ref, rtol=0, atol=tol)
        np.testing.assert_allclose(C, C_ref, rtol=0, atol=tol)
        np.testing.assert_allclose(g, g_ref, rtol=0, atol=tol * params.gravity)
        # and the whole inverse dynamics, friction excluded
        qdd = np.random.default_rng(0).uniform(-1.0, 1.0, 3)
        tau_pin = pin.rnea(model, data, q_pin, v_pin, gk.pin_from_paper_v(qdd))
        tau_ref = M_ref @ qdd + C_ref @ qd + g_ref
        np.testing.assert_allclose(gk.paper_from_pin_tau(tau_pin), tau_ref, atol=10 * tol)


def test_paper_mass_matrix_is_positive_definite_and_christoffel_consistent():
    params = gk.TABLE_A1
    h = 1e-6
    for q, qd in states(seed=2):
        M = gk.mass_matrix(q, params)
        assert np.all(np.linalg.eigvalsh(M) > 0.0)
        M_dot = (gk.mass_matrix(q + h * qd, params) - gk.mass_matrix(q - h * qd, params)) / (2 * h)
        N = M_dot - 2.0 * gk.coriolis_matrix(q, qd, params)
        np.testing.assert_allclose(N, -N.T, atol=1e-8)


def test_coordinate_maps_are_inverse_and_preserve_power():
    rng = np.random.default_rng(3)
    T = gk.paper_from_pin_matrix()
    np.testing.assert_array_equal(T, [[1, 0, 0], [0, 1, 0], [0, 1, 1]])
    for _ in range(5):
        q_pin, v_pin, tau = rng.normal(size=(3, 3))
        q = gk.paper_from_pin_q(q_pin)
        assert q[2] == pytest.approx(q_pin[1] + q_pin[2])  # q3 is absolute
        np.testing.assert_allclose(gk.pin_from_paper_q(q), q_pin, atol=1e-15)
        np.testing.assert_allclose(gk.pin_from_paper_v(gk.paper_from_pin_v(v_pin)), v_pin)
        np.testing.assert_allclose(gk.paper_from_pin_tau(gk.pin_from_paper_tau(tau)), tau)
        qd = gk.paper_from_pin_v(v_pin)
        assert gk.pin_from_paper_tau(tau) @ v_pin == pytest.approx(tau @ qd, rel=1e-14)


# -- URDF ------------------------------------------------------------------------------------


@pytest.mark.parametrize("source", ["written", "repository"])
def test_urdf_model_equals_built_model(tmp_path, source):
    path = gk.write_urdf(tmp_path / "gierlak3dof.urdf") if source == "written" else REPO_URDF
    from_urdf = pin.buildModelFromUrdf(str(path))
    built = gk.build_model()
    assert from_urdf.names.tolist() == built.names.tolist() == ["universe", *gk.JOINT_NAMES]
    assert [f.name for f in from_urdf.frames] == [f.name for f in built.frames]
    assert from_urdf.frames[1].name == "base"
    for field in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit"):
        np.testing.assert_allclose(getattr(from_urdf, field), getattr(built, field))
    np.testing.assert_allclose(from_urdf.upperPositionLimit, np.pi)
    np.testing.assert_allclose(from_urdf.effortLimit, 100.0)
    np.testing.assert_allclose(from_urdf.velocityLimit, 3.0)
    data_urdf, data_built = from_urdf.createData(), built.createData()
    for q, qd in states(seed=4):
        q_pin, v_pin = gk.pin_from_paper_q(q), gk.pin_from_paper_v(qd)
        np.testing.assert_allclose(
            full_mass_matrix(from_urdf, data_urdf, q_pin),
            full_mass_matrix(built, data_built, q_pin),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(from_urdf, data_urdf, q_pin),
            pin.computeGeneralizedGravity(built, data_built, q_pin),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            pin.nonLinearEffects(from_urdf, data_urdf, q_pin, v_pin),
            pin.nonLinearEffects(built, data_built, q_pin, v_pin),
            atol=1e-12,
        )
        pin.framesForwardKinematics(from_urdf, data_urdf, q_pin)
        pin.framesForwardKinematics(built, data_built, q_pin)
        for name in ("tip", "flange"):
            placement_urdf = data_urdf.oMf[from_urdf.getFrameId(name)]
            placement_built = data_built.oMf[built.getFrameId(name)]
            np.testing.assert_allclose(
                placement_urdf.homogeneous, placement_built.homogeneous, atol=1e-12
            )


# -- kinematics of point D -------------------------------------------------------------------


def test_tip_frame_is_point_d_of_a2():
    params = gk.TABLE_A1
    model = gk.build_model(params)
    data = model.createData()
    tip = model.getFrameId("tip")
    # Stretched horizontally: D = (l1 + l2 + l3, 0, d1 - d5).
    np.testing.assert_allclose(gk.tip_position(np.zeros(3)), [0.466, 0.0, 0.19], atol=1e-15)
    for q, _ in states(seed=6):
        pin.framesForwardKinematics(model, data, gk.pin_from_paper_q(q))
        np.testing.assert_allclose(data.oMf[tip].translation, gk.tip_position(q), atol=1e-14)


def test_tip_jacobian_matches_a3_and_finite_differences():
    params = gk.TABLE_A1
    model = gk.build_model(params)
    data = model.createData()
    tip = model.getFrameId("tip")
    h = 1e-6
    for q, qd in states(seed=7):
        J = gk.tip_jacobian(q, params)
        J_fd = np.column_stack(
            [
                (gk.tip_position(q + h * e, params) - gk.tip_position(q - h * e, params)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(J, J_fd, atol=1e-9)  # central differences: O(h^2 |c'''|)
        J_pin = pin.computeFrameJacobian(
            model, data, gk.pin_from_paper_q(q), tip, pin.LOCAL_WORLD_ALIGNED
        )[:3]
        np.testing.assert_allclose(gk.paper_from_pin_jacobian(J_pin), J, atol=1e-14)
        J_dot_fd = (gk.tip_jacobian(q + h * qd, params) - gk.tip_jacobian(q - h * qd, params)) / (
            2 * h
        )
        np.testing.assert_allclose(gk.tip_jacobian_dot(q, qd, params), J_dot_fd, atol=1e-8)


def test_task_space_dynamics_of_a1():
    params = gk.TABLE_A1
    h = 1e-6
    for q, qd in states(seed=8):
        A, H, B = gk.task_space_dynamics(q, qd, params)
        J = gk.tip_jacobian(q, params)
        M = gk.mass_matrix(q, params)
        np.testing.assert_allclose(A, np.linalg.inv(J @ np.linalg.inv(M) @ J.T), rtol=1e-10)
        assert np.all(np.linalg.eigvalsh(0.5 * (A + A.T)) > 0.0)
        # Property 5 of [19]: A' - 2H is skew-symmetric.
        A_plus = gk.task_space_dynamics(q + h * qd, qd, params).A
        A_minus = gk.task_space_dynamics(q - h * qd, qd, params).A
        N = (A_plus - A_minus) / (2 * h) - 2.0 * H
        np.testing.assert_allclose(N, -N.T, atol=1e-5 * max(1.0, np.abs(N).max()))
        # Statics: B balances the joint-space friction and gravity through J^T.
        np.testing.assert_allclose(
            J.T @ B, gk.friction(qd, params) + gk.gravity(q, params), atol=1e-10
        )


# -- regressors ------------------------------------------------------------------------------


def random_auxiliary(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """v [m/s, m/s, N/s] and v' [m/s^2, m/s^2, N/s^2] of (14), force rates of tens of N/s."""
    scale = np.array([0.1, 0.1, 50.0])
    return scale * rng.normal(size=3), scale * rng.normal(size=3)


def test_regressors_reproduce_f():
    rng = np.random.default_rng(9)
    p_tau, p_n = gr.parameters_tau(), gr.parameters_n()
    assert p_tau.shape == (len(gr.TAU_PARAMETER_NAMES),) == (19,)
    assert p_n.shape == (len(gr.N_PARAMETER_NAMES),) == (13,)
    for q, qd in states(seed=10):
        v, vd = random_auxiliary(rng)
        Y_tau = gr.regressor_tau(q, qd, v, vd)
        Y_n = gr.regressor_n(q, qd, v, vd)
        assert Y_tau.shape == (2, 19) and Y_n.shape == (1, 13)
        f = gr.compensation_term(q, qd, v, vd)
        scale = max(1.0, np.abs(f).max())
        np.testing.assert_allclose(Y_tau @ p_tau, gr.f_tau(q, qd, v, vd), atol=1e-9 * scale)
        np.testing.assert_allclose(Y_n @ p_n, gr.f_n(q, qd, v, vd), atol=1e-9 * scale)
        np.testing.assert_allclose(np.concatenate([Y_tau @ p_tau, Y_n @ p_n]), f, atol=1e-9 * scale)


def test_regressors_do_not_depend_on_parameters():
    symbolic = gr.build_symbolic_regressor()
    unknowns = ca.vertcat(symbolic.p, symbolic.compliance)
    assert not ca.depends_on(symbolic.y_tau, unknowns)
    assert not ca.depends_on(symbolic.y_n, unknowns)
    assert ca.depends_on(symbolic.f, symbolic.p)
    # One regressor evaluation serves any parameter set, stiffness included.
    rng = np.random.default_rng(11)
    others = [
        dataclasses.replace(
            gk.TABLE_A1,
            k_e=float(rng.uniform(1e3, 1e5)),
            **{f"p{i}": float(v) for i, v in enumerate(rng.uniform(0.05, 2.0, 13), start=1)},
        )
        for _ in range(3)
    ]
    for q, qd in states(seed=12, n=5):
        v, vd = random_auxiliary(rng)
        Y_tau, Y_n = gr.regressors(q, qd, v, vd)
        for params in others:
            f = gr.compensation_term(q, qd, v, vd, params)
            scale = max(1.0, np.abs(f).max())
            np.testing.assert_allclose(Y_tau @ gr.parameters_tau(params), f[:2], atol=1e-9 * scale)
            np.testing.assert_allclose(Y_n @ gr.parameters_n(params), f[2:], atol=1e-9 * scale)


def test_paper_parameter_split_leaves_out_only_vanishing_coefficients():
    """(A28)-(A29) drop p5*Pe from f_tau and seven products from f_n: their columns are zero."""
    symbolic = gr.build_symbolic_regressor()
    coefficients = ca.Function(
        "coefficients",
        [symbolic.q, symbolic.qd, symbolic.v, symbolic.vd, symbolic.geometry, symbolic.smoothing],
        [symbolic.y_plain, symbolic.y_compliance],
    )
    geometry = [gk.TABLE_A1.l1, gk.TABLE_A1.l2, gk.TABLE_A1.l3, gk.TABLE_A1.gravity]
    all_names = [f"p{i}" for i in range(1, 14)] + [f"p{i}*Pe" for i in range(1, 14)]
    rng = np.random.default_rng(13)
    for q, qd in states(seed=14, n=10):
        v, vd = random_auxiliary(rng)
        plain, compliance = (np.asarray(m) for m in coefficients(q, qd, v, vd, geometry, 0.0))
        full = np.hstack([plain, compliance])  # 3 x 26, columns as all_names
        scale = np.abs(full).max()
        for rows, kept in (
            (slice(0, 2), gr.TAU_PARAMETER_NAMES),
            (slice(2, 3), gr.N_PARAMETER_NAMES),
        ):
            dropped = [all_names.index(n) for n in all_names if n not in kept]
            np.testing.assert_allclose(full[rows][:, dropped], 0.0, atol=1e-12 * scale)
