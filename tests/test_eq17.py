"""The eq. (17) monitor (wbc.papers.solanes2018.eq17): the gain each level-1 row needs against the
others' switching through a Jacobian error, as columns and metrics of a run."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wbc.core.errors import WbcError
from wbc.core.registry import Registry
from wbc.core.timeseries import Column, TimeSeries
from wbc.model.robot import load_robot
from wbc.papers.solanes2018 import eq17
from wbc.papers.solanes2018.cac import jacobian_stiffness_factor, sign_pattern
from wbc.runs import metrics as metrics_mod
from wbc.runs.metric_registry import MetricSource
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

SCENARIO = "solanes2018_asmc_jacobian_error"
EPS = np.finfo(float).eps
ROWS = [
    eq17.SlidingRow("z", "eq", 0.15),
    eq17.SlidingRow("alpha", "eq", 0.15),
    eq17.SlidingRow("beta", "eq", 0.15),
    eq17.SlidingRow("x", "in", 0.15),
    eq17.SlidingRow("y", "in", 0.15),
]
GAINS = np.array([0.33, 16.0, 16.0, 2.3, 2.3]) * 0.06  # W u+ of the bundled stack [m/s^2]


@pytest.fixture(scope="module")
def panda():
    return load_robot(load_scenario(SCENARIO).spec.robot)


def _configurations(robot, n: int = 5) -> list[np.ndarray]:
    """The home pose and random ones within the joint limits (fixed seed)."""
    rng = np.random.default_rng(11)
    lo, hi = robot.q_min, robot.q_max
    return [robot.q_home] + [lo + (hi - lo) * rng.uniform(0.2, 0.8, robot.nv) for _ in range(n)]


def test_coupling_and_needed_gains_match_a_dense_reference():
    """G = A_true A_est^T (A_est A_est^T)^-1 and n_i = sum_j!=i |G_ij| g_j / G_ii, by hand."""
    a_est = np.array([[1.0, 0.2, 0.0, 0.5], [0.0, 1.0, 0.3, 0.0], [0.4, 0.0, 1.0, 0.1]])
    a_true = a_est + np.array([[0.1, -0.2, 0.0, 0.05], [0.0, 0.1, -0.3, 0.2], [-0.1, 0.0, 0.1, 0]])
    g = np.array([0.02, 0.96, 0.5])
    G_ref = a_true @ a_est.T @ np.linalg.inv(a_est @ a_est.T)
    n_ref = [
        sum(abs(G_ref[i, j]) * g[j] for j in range(3) if j != i) / G_ref[i, i] for i in range(3)
    ]
    G = eq17.coupling_matrix(a_true, a_est)
    np.testing.assert_allclose(G, G_ref, rtol=0, atol=1e3 * EPS)  # cond(A_est) ~ 3: round-off
    np.testing.assert_allclose(eq17.needed_gains(G, g), n_ref, rtol=1e3 * EPS)
    # a row whose own switching pushes the wrong way (G_ii <= 0) can have no gain that suffices
    flipped = G * np.array([[-1.0], [1.0], [1.0]])
    assert eq17.needed_gains(flipped, g)[0] == np.inf


def test_without_a_jacobian_error_the_coupling_is_the_identity_and_the_cross_talk_zero(panda):
    for q in _configurations(panda):
        a_true, a_est = eq17.level_matrices(eq17.tool_jacobian(panda, q), None, ROWS)
        G = eq17.coupling_matrix(a_true, a_est)
        tol = 1e3 * EPS * np.linalg.cond(a_est)  # round-off of one pseudoinverse
        np.testing.assert_allclose(G, np.eye(len(ROWS)), rtol=0, atol=tol)
        assert np.all(eq17.needed_gains(G, GAINS) <= tol * GAINS.sum())
    # the run's path without an error computes no Jacobian: exactly zero, all rows authority 1
    q = np.array(_configurations(panda, 2))
    active = np.ones((len(q), len(ROWS)), bool)
    active[1, 3:] = False
    cols = eq17.eq17_columns(panda, ROWS, None, q, np.tile(GAINS, (len(q), 1)), active)
    assert np.all(cols["eq17_needed_z"] == 0.0) and np.all(cols["eq17_authority_z"] == 1.0)
    assert np.array_equal(cols["eq17_margin_z"], np.full(len(q), GAINS[0]))
    assert cols["eq17_needed_x"][0] == 0.0 and np.isnan(cols["eq17_needed_x"][1])


def test_a_uniform_error_scales_every_row_alike_and_sends_no_cross_talk(panda):
    """J_e = (1 - j_e) J: G = I / (1 - j_e), every row's own authority, nothing between rows."""
    error = np.full((6, panda.nv), -0.15)
    for q in _configurations(panda, 3):
        G = eq17.coupling_matrix(*eq17.level_matrices(eq17.tool_jacobian(panda, q), error, ROWS))
        tol = 1e3 * EPS
        np.testing.assert_allclose(G, np.eye(len(ROWS)) / 0.85, rtol=0, atol=tol)
        assert np.all(eq17.needed_gains(G, GAINS) <= tol * GAINS.sum())


def test_the_contact_stiffness_and_the_limit_signs_cancel_and_k_enters_as_ratios(panda):
    """L_g phi_i = -K_s,i c_i J_i: a row's factor multiplies its own term and its cross-talk."""
    error = 0.15 * sign_pattern(7, panda.nv)
    q = _configurations(panda)[2]
    J = eq17.tool_jacobian(panda, q)
    a_true, a_est = eq17.level_matrices(J, error, ROWS)
    base = eq17.needed_gains(eq17.coupling_matrix(a_true, a_est), GAINS)
    # the contact's stiffness per row (N/m, N m/rad) on the true rows, sign(F_i) in both c_i
    stiffness = np.array([20000.0, 41.6, 41.6, 20000.0, 20000.0])[:, None]
    sign = np.array([1.0, 1.0, 1.0, -1.0, 1.0])[:, None]
    scaled = eq17.coupling_matrix(stiffness * sign * a_true, sign * a_est)
    atol = (
        1e3 * EPS * GAINS.sum()
    )  # seed 7's x row is uniformly scaled: no cross-talk but round-off
    np.testing.assert_allclose(eq17.needed_gains(scaled, GAINS), base, rtol=1e-12, atol=atol)
    # different K per row: n_i = sum_j |K_i / K_j| |M_ij| g_j / M_ii with M of equal K's
    ks = [0.15, 0.3, 0.1, 0.2, 0.15]
    rows_k = [eq17.SlidingRow(r.axis, r.kind, k) for r, k in zip(ROWS, ks, strict=True)]
    M = eq17.coupling_matrix(a_true, a_est)
    ratio = np.abs(np.array(ks)[:, None] / np.array(ks)[None, :])
    expected = ((ratio * np.abs(M)) * (1 - np.eye(5))) @ GAINS / np.diag(M)
    a_true_k, a_est_k = eq17.level_matrices(J, error, rows_k)
    got = eq17.needed_gains(eq17.coupling_matrix(a_true_k, a_est_k), GAINS)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=atol)


def test_over_all_six_rows_the_coupling_is_the_cac_models(panda):
    """The CAC's admittance solves all six rows: its G_zz (cac.jacobian_stiffness_factor)."""
    six = [eq17.SlidingRow(a, "eq", 0.15) for a in ("x", "y", "z", "alpha", "beta", "gamma")]
    for seed in (1, 3):
        error = 0.15 * sign_pattern(seed, panda.nv)
        J = eq17.tool_jacobian(panda, panda.q_home)
        G = eq17.coupling_matrix(*eq17.level_matrices(J, error, six))
        assert G[2, 2] == pytest.approx(jacobian_stiffness_factor(J, error), rel=1e-12)


def test_the_tool_jacobian_is_the_derivative_of_the_tool_pose_by_finite_differences(panda):
    """J_n: central differences of log6(T(q)^-1 T(q + h dq)) on the manifold, rows x..gamma."""
    model, data = panda.model, panda.model.createData()
    rng = np.random.default_rng(3)
    h = 1e-6  # truncation h^2 |d2T| ~ 1e-12, round-off eps / h ~ 1e-10 [m, rad]

    def pose(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[panda.tool_frame_id].copy()

    for q in _configurations(panda, 3):
        dq = rng.normal(size=panda.nv)
        T0 = pose(q)
        plus = pin.log6(T0.actInv(pose(pin.integrate(model, q, h * dq)))).vector
        minus = pin.log6(T0.actInv(pose(pin.integrate(model, q, -h * dq)))).vector
        np.testing.assert_allclose(
            eq17.tool_jacobian(panda, q) @ dq, (plus - minus) / (2 * h), rtol=0, atol=1e-7
        )


def test_the_monitor_sees_the_controllers_jacobian_and_the_recorded_state(panda):
    """The error drawn as the run's assembly draws it; the snapshot's J_e from the recorded q."""
    scenario = load_scenario(
        SCENARIO,
        ["plant.model_error.jacobian_error=0.15", "plant.model_error.jacobian_sign_seed=3"],
    )
    session = Session(scenario)
    session.reset()
    for _ in range(3):
        assert session.step()
    error = 0.15 * sign_pattern(3, panda.nv)
    assert np.array_equal(session.controller.jacobian_error, error)
    cols = session.recorder.columns()
    q = np.array([cols[f"q{j + 1}"][-1] for j in range(panda.nv)])
    snap = session.robot.snapshot(q, np.zeros(panda.nv), jacobian_error=error)
    J = eq17.tool_jacobian(panda, q)
    np.testing.assert_allclose(snap.jacobian_tool_local, J * (1.0 + error), rtol=0, atol=1e-14)
    assert eq17.level_rows(scenario.stack) == ROWS


@pytest.mark.parametrize("error", [0.0, 0.15])
def test_a_run_gets_the_columns_and_metrics_and_keeps_its_own_columns_bit_for_bit(error):
    overrides = [
        "duration=0.5",
        f"plant.model_error.jacobian_error={error}",
        "plant.model_error.jacobian_sign_seed=3",
    ]
    scenario = load_scenario(SCENARIO, overrides)
    record = run(scenario, progress=False)
    session = Session(scenario)  # the same loop without the monitor
    session.reset()
    while session.tick_index < session.n_ticks and session.step():
        pass
    own = session.recorder.columns()
    for name, values in own.items():
        if not name.endswith("_us"):  # the wall times of the ticks differ run to run
            assert np.array_equal(values, record.columns[name], equal_nan=True), name
    for axis in ("z", "alpha", "beta", "x", "y"):
        assert record.columns.unit(f"eq17_needed_{axis}") == "m/s^2"
        margin = record.columns[f"u_{axis}_plus"] - record.columns[f"eq17_needed_{axis}"]
        assert np.array_equal(record.columns[f"eq17_margin_{axis}"], margin, equal_nan=True)
    needed_z = record.columns["eq17_needed_z"]
    m = record.metrics
    if error == 0.0:
        assert np.all(needed_z == 0.0)
        assert m["eq17_exceeded_fraction"] == 0.0 and m["eq17_leak_max_z"] == 0.0
    else:  # this pattern's alpha/beta rows leak into z beyond its own authority (measured ~4)
        assert np.all(np.isfinite(needed_z)) and m["eq17_leak_max_z"] > 1.0
    assert m["eq17_ticks"] > 0
    assert set(k for k in m if k.startswith("eq17_")) <= set(eq17.INFO)


def test_a_pack_column_must_be_declared_new_and_one_per_tick(monkeypatch):
    registry: Registry[MetricSource] = Registry("metric source")
    monkeypatch.setattr(metrics_mod, "METRICS", registry)
    derived: dict = {}
    registry.register("probe")(
        MetricSource({}, lambda c, s: {}, [Column("probe", "N", "a probe")], lambda r: derived)
    )

    class Record:
        columns = TimeSeries({"t": np.zeros(3)}, {"t": "s"})

    for bad, why in (
        ({"other": np.zeros(3)}, "undeclared columns"),
        ({"probe": np.zeros(2)}, "not one value per tick"),
    ):
        derived.clear()
        derived.update(bad)
        with pytest.raises(WbcError, match=why):
            metrics_mod.add_pack_columns(Record())
    derived.clear()
    derived["probe"] = np.ones(3)
    record = Record()
    metrics_mod.add_pack_columns(record)
    assert record.columns.unit("probe") == "N" and np.all(record.columns["probe"] == 1.0)
    with pytest.raises(WbcError, match="columns the run has"):
        metrics_mod.add_pack_columns(record)
