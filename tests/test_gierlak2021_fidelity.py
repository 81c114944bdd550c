r"""Gierlak (2021) claims beyond the identified arm: defects, a wrong K_e, a disturbance, Fig. 10.

Shortened runs of the fidelity scenarios (the full ones: :mod:`wbc.papers.gierlak2021.studies`,
quoted in the Fidelity table). As in ``test_gierlak2021_scenarios.py``, the runs with the paper's
gains use a 250 Hz controller and 4 ms plant steps, and the defects are moved so that the path
crosses them from t = 12 s to 20 s instead of 30 s to 45 s (the same cap of the circle beyond the
chord between the path's points at those times, the same flanks): the force has settled by 10 s, so
nothing but the time of the crossing changes. The runs with a larger robust gain or without
estimates keep the scenarios' 1 kHz: their loops are faster.

Tolerances
----------
- Steady normal force: the closed-form prediction of
  :func:`wbc.papers.gierlak2021.claims.normal_force_error` assumes ``s_n = 0``; the transient of
  ``F~ - w delta`` decays as ``exp(-Lambda_n t)`` (below 1e-3 of the step after 2 s) and what is
  left is the compensation's residual, which keeps ``|F_en - F_end|`` below 0.2 N on the flat
  surface (``test_gierlak2021_scenarios``): 0.25 N.
- On the tilted patch the height under the tip changes (at ``|h'|``, measured along the run)
  and the deviation follows it with the lag ``1 / Lambda_n`` of (10), a force lag of at most
  ``w K_e / (K_e + w) max |h'| / Lambda_n``, added to the 0.25 N above.
- Robust term: in the band of the smoothed signum the quasi-static bounds of
  :func:`~wbc.papers.gierlak2021.claims.robust_band_normal` and ``..._tangential`` with the
  disturbance's bound measured along the run (``||J^-T xi||``).
- Fig. 12b, d: (10) is ``s_n = g' + Lambda_n g`` for ``g = F~_en - w_delta delta`` up to the
  differentiator of ``F_en`` (``F_en'`` is the derivative of its output ``y``, which lags
  ``F_en`` by at most ``(2 / omega) max |y'|``, ``omega = 2 pi 20 Hz``); so over a span
  ``|g| <= |g(t0)| + max |s_n| / Lambda_n + 2 (2 / omega) max |y'|``.
- Remark 1 (tanh against sign): with ``tanh`` the robust term is Lipschitz in ``s``, so its
  total variation is at most ``K_n / epsilon_n`` times that of ``s_n`` (and ``K_tau /
  epsilon_tau`` times that of ``s_tau``); the signum switches by ``2 K_n`` at every change of
  ``sign(s_n)``. Both are checked on three seeds of the disturbance's phases.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc.papers.gierlak2021 import claims as claims
from wbc.papers.gierlak2021 import regressor as gr
from wbc.papers.gierlak2021 import studies as studies
from wbc.papers.gierlak2021.cooperative_force import CooperativeForce
from wbc.papers.gierlak2021.parameter_adaptation import GAMMA_N_A31, GAMMA_TAU_A30
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.studies.compare import Variant, run_variants

TASK = "controller.stack.levels[0].tasks[0]"
FAST = ("plant.dt=0.004", "controller.rate_hz=250")
EARLY = (
    "plant.surface.defects[0].center=[0.44147, -0.05312]",
    "plant.surface.defects[0].direction=1.1",
)
"""The defects' cap moved to the chord between the path at t = 12 s and t = 20 s [m, rad]."""
K_E, W_DELTA, F_END, LAMBDA_N = 1.0e4, 1.0e4, 10.0, 3.5  # [N/m], [N/m], [N], [1/s]
SPEED = 0.01  # [m/s] c'_d max, Table A2
RESIDUAL = 0.25  # [N] see the module docstring
BASELINE = (9.0, 11.5)  # [s] settled, before the early crossing
CROSSING = (11.5, 21.0)  # [s]
FLAT = (16.0, 18.5)  # [s] on the flat bottom (top) of the early defect, settled
BEFORE_EARLY = (9.0, 11.0)  # [s] reference height of D before the early crossing
FIG14_W_DELTA = (0.0, 2.5e3, 5.0e3, 2.0e4, 4.0e4)  # [N/m] besides the depression's 1e4
DIFFERENTIATOR_LAG = 2.0 / (2.0 * np.pi * 20.0)  # [s] 2 / omega of the F_en' filter (20 Hz)
REMARK1_SEEDS = (0, 1, 2)
DISTURBANCE_SETTLED = (7.0, 12.0)  # [s]


def fig14_variant(w_delta: float) -> Variant:
    overrides = (*FAST, *EARLY, "duration=19", f"{TASK}.w_delta={w_delta:g}")
    return Variant(f"w_delta={w_delta:g}", "gierlak2021_depression", overrides)


def remark1_variants() -> list[Variant]:
    """The disturbance with the smoothed and the plain signum, per seed (seed 0 tanh exists)."""
    out = []
    for seed in REMARK1_SEEDS:
        base = ("duration=12", f"seed={seed}")
        if seed:
            out.append(Variant(f"tanh_seed{seed}", "gierlak2021_disturbance", base))
        out.append(Variant(f"sign_seed{seed}", "gierlak2021_disturbance", (*studies.SIGN, *base)))
    return out


VARIANTS = [
    Variant("depression", "gierlak2021_depression", (*FAST, *EARLY, "duration=21")),
    Variant("flat", "gierlak2021_depression", (*FAST, "plant.surface.defects=[]", "duration=21")),
    Variant("bump", "gierlak2021_bump", (*FAST, *EARLY, "duration=19")),
    Variant("tilt", "gierlak2021_tilt", (*FAST, *EARLY, "duration=21")),
    Variant("stiffness_low", "gierlak2021_stiffness_low", (*FAST, "duration=14")),
    Variant("stiffness_high", "gierlak2021_stiffness_high", (*FAST, "duration=14")),
    Variant("disturbance", "gierlak2021_disturbance", ("duration=12",)),
    Variant("disturbance_no_robust", "gierlak2021_disturbance_no_robust", ("duration=12",)),
    Variant("adaptation_zero", "gierlak2021_adaptation_zero", ("duration=18",)),
    Variant("gravity_gains", "gierlak2021_adaptation_zero_gravity_gains", ("duration=18",)),
    *[fig14_variant(w) for w in FIG14_W_DELTA],
    *remark1_variants(),
]


@pytest.fixture(scope="module")
def runs() -> dict[str, dict[str, np.ndarray]]:
    results = run_variants(VARIANTS, None, jobs=2, progress=False, artifacts=False)
    for r in results:
        assert r.stop_reason is None, (r.variant.label, r.stop_reason)
    return {r.variant.label: r.columns for r in results}


def window(c: dict[str, np.ndarray], span: tuple[float, float]) -> np.ndarray:
    return (c["t"] >= span[0]) & (c["t"] <= span[1])


def surface_of(label: str) -> Surface:
    variant = next(v for v in VARIANTS if v.label == label)
    spec = load_scenario(variant.scenario, list(variant.overrides)).raw["plant"]["surface"]
    return Surface(SurfaceSpec.model_validate(spec))


# -- defects -----------------------------------------------------------------------------------


@pytest.mark.parametrize(("label", "h"), [("depression", -1.0e-3), ("bump", 1.0e-3)])
def test_flat_part_of_a_defect_gives_the_series_spring_force(runs, label, h):
    c = runs[label]
    flat = window(c, FLAT)
    predicted = F_END - claims.normal_force_error(W_DELTA, K_E, F_END, h=h)  # 5 N or 15 N
    assert np.max(np.abs(c["force_n"][flat] - predicted)) < RESIDUAL
    # the tip follows K_e h / (K_e + w) of the defect: delta = c_n - c_n_nom - delta_0
    assert np.mean(c["delta"][flat]) == pytest.approx(-K_E * h / (K_E + W_DELTA), rel=0.05)


def test_tilted_patch_force_follows_the_height_under_the_tip(runs):
    c = runs["tilt"]
    surface = surface_of("tilt")
    t = c["t"]
    h = surface.height_offset(np.column_stack([c["c_tau_1"], c["c_tau_2"]]))  # under D [m]
    crossing = window(c, CROSSING)
    assert np.ptp(h[crossing]) > 0.4e-3  # the tip meets the tilted plane, not only its flanks
    predicted = F_END - np.array([claims.normal_force_error(W_DELTA, K_E, F_END, h=x) for x in h])
    # a first-order lag 1 / Lambda_n behind an input of bounded rate |h'| stays within
    # |h'|_max / Lambda_n of it: the force lag w K_e / (K_e + w) |h'|_max / Lambda_n
    rate = np.max(np.abs(np.gradient(h, t)[crossing]))  # [m/s]
    lag = W_DELTA * K_E / (K_E + W_DELTA) * rate / LAMBDA_N  # [N]
    assert np.max(np.abs(c["force_n"] - predicted)[crossing]) < RESIDUAL + lag
    # the force does move with the height: the test can tell a tilt from a flat surface
    assert np.ptp(c["force_n"][crossing]) > 2.0 * RESIDUAL + 2.0 * lag


# -- knowledge of K_e --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("label", "k_nominal"), [("stiffness_low", 5.0e3), ("stiffness_high", 2.0e4)]
)
def test_wrong_nominal_stiffness_is_stable_with_the_predicted_offset(runs, label, k_nominal):
    c = runs[label]
    settled = window(c, (11.0, 14.0))
    offset = claims.normal_force_error(W_DELTA, K_E, F_END, k_nominal=k_nominal)  # -5 N, +2.5 N
    assert abs(offset) > 2.0  # a visible offset, the law's, not a tracking failure
    assert np.max(np.abs(F_END - c["force_n"][settled] - offset)) < RESIDUAL
    # stable: the tangential tracking is that of the identified arm
    assert np.max(np.hypot(c["e_tau_1"][settled], c["e_tau_2"][settled])) < 1e-3  # [m]


def test_force_control_needs_no_stiffness_at_all():
    # w_delta = 0: the offset of (10) vanishes whatever K_e_nom (the law's claim in full)
    for k_nominal in (5.0e3, 2.0e4):
        assert claims.normal_force_error(0.0, K_E, F_END, k_nominal=k_nominal) == 0.0


# -- bounded disturbance and the robust term ---------------------------------------------------


def disturbance_bounds(c: dict[str, np.ndarray], mask: np.ndarray) -> tuple[float, float]:
    """(b_tau, b_n) [N]: largest ||Psi_tau||, |Psi_n| of Psi = J^-T xi (A1) along the run."""
    scenario = load_scenario("gierlak2021_disturbance", ["duration=0.01"])
    session = Session(scenario)
    session.reset()
    task = next(t for t in session.stack.tasks if isinstance(t, CooperativeForce))
    xi = session.sim._build_disturbance()  # the plant's xi(t) [N m], seeded phases
    b_tau = b_n = 0.0
    for k in np.nonzero(mask)[0][::10]:
        q = np.array([c["q1"][k], c["q2"][k], c["q2"][k] + c["q3"][k]])
        _, jac = task._kinematics(q)  # dc/dq (paper q), task axes
        psi = np.linalg.solve((jac @ task.T).T, xi.torque(float(c["t"][k])))  # J_pin^-T xi_pin
        b_tau, b_n = max(b_tau, float(np.hypot(psi[0], psi[1]))), max(b_n, abs(float(psi[2])))
    return b_tau, b_n


def test_robust_term_keeps_the_filtered_errors_in_its_band(runs):
    on, off = runs["disturbance"], runs["disturbance_no_robust"]
    settled = window(on, (7.0, 12.0))
    b_tau, b_n = disturbance_bounds(on, settled)
    p = load_scenario("gierlak2021_disturbance").raw["controller"]["stack"]["levels"][0]["tasks"][0]
    assert p["robust_tangential"] > b_tau and p["robust_normal"] > b_n  # Assumption 4
    band_tau = claims.robust_band_tangential(
        b_tau, p["robust_tangential"], p["robust_width_tangential"]
    )
    band_n = claims.robust_band_normal(b_n, p["robust_normal"], p["robust_width_normal"])
    s_tau_on = np.hypot(on["s_tau_1"], on["s_tau_2"])[settled]
    s_n_on, s_n_off = np.abs(on["s_n"][settled]), np.abs(off["s_n"][settled])
    # bounded: inside the band of the smoothed signum, the errors within band / Lambda (9)-(10)
    assert np.max(s_tau_on) < band_tau
    assert np.max(s_n_on) < band_n
    e_on = np.hypot(on["e_tau_1"], on["e_tau_2"])[settled]
    e_off = np.hypot(off["e_tau_1"], off["e_tau_2"])[settled]
    assert np.max(e_on) < band_tau / 3.0  # Lambda_tau = 3 1/s
    # smaller than without it: in the band the normal loop's gain is K_Dn + K_n / epsilon_n,
    # (0.002 + 0.01) s against K_Dn = 0.002 s, so a disturbance the PD part alone balances
    # leaves a 6 times smaller s_n; the adaptation takes part of it in both runs: at least 2.
    assert np.max(s_n_on) < 0.5 * np.max(s_n_off)
    f_on = np.abs(on["force_n"] - on["force_end"])[settled]
    f_off = np.abs(off["force_n"] - off["force_end"])[settled]
    assert np.max(f_on) < np.max(f_off)
    # the tangential part of Psi is taken by the fast friction columns of the adaptation in
    # both runs (Gamma_tau of p8..p10, (A30)): no worse with the robust term
    assert np.max(e_on) < 1.1 * np.max(e_off)


# -- adaptation from unknown estimates ---------------------------------------------------------


def test_adaptation_from_zero_learns_the_weight_and_the_tracking_in_the_first_lap(runs):
    """From p_hat(0) = 0 the arm first rests its weight on the surface (11.7 N at F_end = 0).

    The normal channel learns it within seconds (Gamma_n of (A31)) and the fast friction
    columns of (38) take the tangential load: by 15 s the tangential error is that of the
    identified arm (1 mm) and the force error is below 20 % of the weight. (Over the whole
    70 s run the estimates then drift and diverge, a whole-run study and not a test:
    ``wbc study run gierlak2021_adaptation``, the Fidelity table.)
    """
    c = runs["adaptation_zero"]
    start, late = window(c, (0.0, 4.0)), window(c, (15.0, 18.0))
    weight = float(np.max(c["force_n"][start]))  # [N] the arm resting on the surface
    assert weight > 8.0  # no compensation at the start: the test starts where it should
    assert np.max(np.abs(c["force_n"] - c["force_end"])[late]) < 0.2 * weight
    assert np.max(np.hypot(c["e_tau_1"], c["e_tau_2"])[late]) < 1e-3  # [m]


def test_fast_gravity_gains_keep_the_gravity_load_out_of_the_friction_columns(runs):
    """The mechanism of the whole-run divergence (README, Fidelity), in its first 18 s.

    With the gravity entries p1, p2 of (A30) chosen slow (the text does not show them), the
    Coulomb column p13 of joint 3 takes the tangential gravity load: its estimate overshoots the
    true value (4.3 times it at most, in the first 18 s). With them 1e5 times faster
    (gravity_gains) p13 stays below a seventh of its true value, and the tangential error is that
    of the identified arm all the same.
    """
    p13 = float(gr.parameters_tau()[gr.TAU_PARAMETER_NAMES.index("p13")])  # [N m], Table A1
    slow, fast = runs["adaptation_zero"], runs["gravity_gains"]
    key = f"p_hat_tau_{gr.TAU_PARAMETER_NAMES.index('p13') + 1}"
    assert np.max(slow[key]) > 2.0 * p13
    assert np.max(np.abs(fast[key])) < p13
    late = window(fast, (15.0, 18.0))
    assert np.max(np.hypot(fast["e_tau_1"], fast["e_tau_2"])[late]) < 1e-3  # [m]


@pytest.mark.parametrize(
    ("name", "scale"),
    [
        ("gierlak2021_adaptation_zero_gamma_ratio", 0.0),
        ("gierlak2021_adaptation_half_gamma_ratio", 0.5),
    ],
)
def test_gamma_ratio_scenarios_read_the_head_of_a30_as_1000_times_a31(name, scale):
    """The unreadable head of (A30) at 1000 times the gains chosen from (A31), the ratio the
    readable tail has to (A31) for p9, p10, p12, p13 (within 2 %: 18.2 / 0.018 = 1011)."""
    raw = load_scenario(name).raw
    gamma = np.array(raw["controller"]["updaters"][0]["gamma_tau"])
    chosen = np.array(GAMMA_TAU_A30)
    assert np.allclose(gamma[:9], 1.0e3 * chosen[:9], rtol=1e-12, atol=0.0)
    assert np.array_equal(gamma[9:], chosen[9:])  # the readable tail as printed
    tau, n = gr.TAU_PARAMETER_NAMES, gr.N_PARAMETER_NAMES
    for p in ("p9", "p10", "p12", "p13"):
        assert gamma[tau.index(p)] / GAMMA_N_A31[n.index(p)] == pytest.approx(1.0e3, rel=0.02)
    assert raw["controller"]["stack"]["levels"][0]["tasks"][0]["estimate_scale"] == scale


# -- Fig. 9-10 ---------------------------------------------------------------------------------


def depression_changes(runs) -> dict[str, float]:
    return claims.part_changes(runs["depression"], runs["flat"], CROSSING)


def test_fig10_normal_force_compensation_changes_most_and_the_normal_control_drops(runs):
    changes = depression_changes(runs)
    ranked = sorted(changes, key=changes.get, reverse=True)
    assert ranked[0] == "u_force_3", changes  # Fig. 10f: -Lambda_3 = F_en, by about 5 N
    predicted = claims.normal_force_error(W_DELTA, K_E, F_END, h=-1.0e-3)  # 5 N
    assert changes["u_force_3"] == pytest.approx(predicted, abs=RESIDUAL)
    # Fig. 9: the total normal control drops, the end-effector presses less in the depression
    c = runs["depression"]
    flat, base = window(c, FLAT), window(c, BASELINE)
    total = sum(c[f"{k}_3"] for k in ("u_pd", "u_comp", "u_force", "u_robust"))
    assert np.mean(total[flat]) < np.mean(total[base]) - 2.0  # [N], about 5 N predicted


@pytest.mark.xfail(
    strict=True,
    reason="the normal PD part K_Dn s_n changes by about 1 mN here: the normal loop keeps "
    "s_n near 0 through the crossing (README, Fidelity); the paper's Fig. 10b is not available",
)
def test_fig10_normal_pd_part_is_the_second_largest_change(runs):
    changes = depression_changes(runs)
    ranked = sorted(changes, key=changes.get, reverse=True)
    assert set(ranked[:2]) == {"u_pd_3", "u_force_3"}, changes


# -- Fig. 12b, d and 14 ------------------------------------------------------------------------


def test_fig12_force_error_and_deviation_grow_together_while_s_n_stays_small(runs):
    """Fig. 12b, 11d, 12d: in the depression F~_en and w_delta delta rise to the law's 5 N
    together, and their difference, which s_n drives through (10), stays within its bound."""
    c = runs["depression"]
    cross = window(c, CROSSING)
    f_err = (c["force_end"] - c["force_en"])[cross]
    w_delta_delta = W_DELTA * c["delta"][cross]
    law = claims.normal_force_error(W_DELTA, K_E, F_END, h=-1.0e-3)  # 5 N
    assert np.max(f_err) > law - RESIDUAL  # the force error grows (Fig. 12b) ...
    assert np.max(w_delta_delta) > law - RESIDUAL  # ... and the deviation with it (Fig. 11d)
    g = f_err - w_delta_delta
    s_n = np.max(np.abs(c["s_n"][cross]))
    lag = 2.0 * DIFFERENTIATOR_LAG * np.max(np.abs(c["force_en_dot"][cross]))  # [N]
    bound = abs(g[0]) + s_n / LAMBDA_N + lag
    assert np.max(np.abs(g)) < bound
    assert bound < 0.2 * law  # s_n small: the two errors balance (Fig. 12d)


@pytest.mark.parametrize("w_delta", [*FIG14_W_DELTA, W_DELTA])
def test_fig14_force_and_descent_on_the_bottom_are_the_series_spring(runs, w_delta):
    """Fig. 14: 10 / 8 / 6.67 / 5 / 3.33 / 2 N at w_delta = 0 ... 40 kN/m, the tip down by
    K_e h / (K_e + w_delta)."""
    c = runs["depression" if w_delta == W_DELTA else f"w_delta={w_delta:g}"]
    flat = window(c, FLAT)
    predicted = F_END - claims.normal_force_error(w_delta, K_E, F_END, h=-1.0e-3)
    assert np.max(np.abs(c["force_n"][flat] - predicted)) < RESIDUAL
    descent = np.mean(c["z_d"][window(c, BEFORE_EARLY)]) - np.mean(c["z_d"][flat])  # [m]
    assert descent == pytest.approx(K_E * 1.0e-3 / (K_E + w_delta), rel=0.05)


# -- Remark 1: tanh against sign ---------------------------------------------------------------


def remark1_run(runs, shape: str, seed: int) -> dict[str, np.ndarray]:
    return runs["disturbance" if (shape, seed) == ("tanh", 0) else f"{shape}_seed{seed}"]


def total_variation(x: np.ndarray) -> float:
    return float(np.sum(np.abs(np.diff(x))))


@pytest.mark.parametrize("seed", REMARK1_SEEDS)
def test_robust_term_with_zero_widths_is_the_signum(runs, seed):
    c = remark1_run(runs, "sign", seed)
    p = load_scenario("gierlak2021_disturbance").raw["controller"]["stack"]["levels"][0]["tasks"][0]
    moving = np.abs(c["s_n"]) > 0.0
    assert np.array_equal(
        c["u_robust_3"][moving], p["robust_normal"] * np.sign(c["s_n"][moving])
    )  # -r_n = K_n sign(s_n), (35)
    s_tau = np.hypot(c["s_tau_1"], c["s_tau_2"])
    r_tau = np.hypot(c["u_robust_1"], c["u_robust_2"])
    assert np.allclose(r_tau[s_tau > 0.0], p["robust_tangential"], rtol=1e-12, atol=0.0)  # (34)


@pytest.mark.parametrize("seed", REMARK1_SEEDS)
def test_remark1_tanh_is_lipschitz_in_s_and_the_signum_chatters(runs, seed):
    """The robust term with tanh moves no faster than K / epsilon times s; the signum switches
    by 2 K_n at every change of sign(s_n), and in its sliding band that is on most ticks."""
    p = load_scenario("gierlak2021_disturbance").raw["controller"]["stack"]["levels"][0]["tasks"][0]
    smooth, plain = remark1_run(runs, "tanh", seed), remark1_run(runs, "sign", seed)
    w = window(smooth, DISTURBANCE_SETTLED)
    lipschitz_n = p["robust_normal"] / p["robust_width_normal"]  # [s]
    assert total_variation(smooth["u_robust_3"][w]) <= (1 + 1e-9) * lipschitz_n * (
        total_variation(smooth["s_n"][w])
    )
    w = window(plain, DISTURBANCE_SETTLED)
    flips = np.count_nonzero(np.diff(np.sign(plain["s_n"][w])) != 0)
    assert total_variation(plain["u_robust_3"][w]) == pytest.approx(
        2.0 * p["robust_normal"] * flips, rel=1e-9
    )
    assert flips > 0.25 * np.count_nonzero(w)  # it switches on more than a quarter of the ticks
    # the chattering reaches the command: the torques vary at least 100 times more per second
    torque_tv = {
        name: sum(total_variation(c[f"cmd{j}"][window(c, DISTURBANCE_SETTLED)]) for j in (1, 2, 3))
        for name, c in (("tanh", smooth), ("sign", plain))
    }
    assert torque_tv["sign"] > 100.0 * torque_tv["tanh"], torque_tv
