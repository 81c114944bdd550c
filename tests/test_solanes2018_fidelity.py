r"""Solanes et al. (2018) Section 7 and 4.6.3: the CAC loop's model, the plant profile, the claims.

The model tests check :mod:`wbc.papers.solanes2018.cac` against closed forms and against
itself (no simulation). The closed-loop tests are shortened versions of the studies of
:mod:`wbc.papers.solanes2018.studies.fidelity` (``wbc study run solanes2018_cac_tune`` and the
others; the full ones are quoted in the Fidelity table): shorter runs, fewer sign patterns.

Tolerances
----------
- Discretisation: the model steps the plant by semi-implicit Euler at ``dt``; a held
  acceleration moves the tool by ``a T (T + dt) / 2`` instead of ``a T^2 / 2`` over a period, a
  relative error ``dt / T`` on the position kick, and so an error ``O(dt / T)`` on the radius
  (about ``1e-3 K_e T^2 / (2 M_d)``): at ``dt = T / 200`` the exact zero-order hold is matched
  within 5e-4.
- Decay per period in closed loop: measured from the RMS of ``F_n - F_ref`` over two 3-s
  windows 7 s apart while the tool holds a point; the faster modes (radius <= 0.98) have
  decayed by ``0.98^150 < 0.05`` by the first window, the windows' own ripple and the nonlinear
  contact (friction, the tool's tilt) shift the estimate. A 10 % tolerance on the decay rate
  ``ln(rho)`` is asked.
- Re-orientation (Fig. 12): the CAC's torque rows ``M_d a + C_d w = F_alpha`` against the
  face's rotational stiffness ``K_e s^2 / 12`` = 3.1 N m/rad (the 43 mm face on 20 kN/m) have
  the slow pole ``-0.74 1/s``: from 10 deg to 1 deg takes ``ln(10) / 0.74 = 3.1 s``, longer
  than the 2.5 s the target holds still after a turn; the ASMC's torque equalities are driven
  to their sliding band in finite time.
- Jacobian error (7.4): the one-axis model at the home pose predicts the CAC's z row unstable
  when the pattern's stiffness factor ``G`` exceeds the largest stable stiffness ratio (1.16
  for the re-tuned row); the patterns tested sit at least 7 % of ``G`` away from it, more than
  the model's error on the decay (the 10 % on ``ln(rho)`` above is 0.1 % on ``rho``).
- Lateral forces (7.2): the tool's friction ``mu F_n`` = 0.02 * 15 = 0.3 N along the path,
  fed back as a "soft obstacle" into the x, y rows of stiffness ``K_d`` = 250 N/m, holds the
  tool ``mu F_n / K_d`` = 1.2 mm behind the reference; without it the CAC tracks within a
  few tenths of a millimetre. Asked: at least twice the error without the feedback, and the
  difference within half of 1.2 mm (the friction's direction is the tool's velocity, not
  exactly the reference's).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from wbc.model.robot import load_robot
from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec
from wbc.papers.solanes2018 import cac as cac
from wbc.papers.solanes2018 import claims as claims
from wbc.runs.scenario import load_scenario
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.studies.compare import Variant, run_variants

T_S = 0.02  # [s]
K_E = 20000.0  # [N/m] target of the bundled Solanes scenarios
PROFILE_CAC = (
    "solanes2018_cac_profile",
    "solanes2018_cac_jacobian_error",
    "solanes2018_cac_target_motion",
    "solanes2018_cac_point_reorient",
)


# --- the model ------------------------------------------------------------------------------


def test_ideal_servo_matches_the_zero_order_hold_of_a_double_integrator():
    row = cac.PAPER_Z_ROW
    m, c, k, T = row.mass, row.damping, K_E, T_S
    # x+ = x + T v + T^2/2 a, v+ = v + T a, a = -(k x + c v) / m held over the period
    A = np.array([[1 - k * T * T / (2 * m), T - c * T * T / (2 * m)], [-k * T / m, 1 - c * T / m]])
    exact = float(np.max(np.abs(np.linalg.eigvals(A))))
    plant = cac.LoopPlant(target_damping=0.0, sensor_cutoff_hz=None, dt=T / 200)
    assert cac.spectral_radius(row, plant) == pytest.approx(exact, abs=5e-4)


def test_computed_torque_servo_is_the_ideal_one_and_the_pd_servo_a_series_spring():
    row, plant = cac.PAPER_Z_ROW, cac.LoopPlant()
    ideal = cac.spectral_radius(row, plant)
    ct = cac.spectral_radius(row, replace(plant, servo="computed_torque"))
    assert ct == pytest.approx(ideal, abs=1e-9)  # the load fed forward: eq. (5) exactly
    # pd: the arm's 1.7 kN/m spring in series with the target dominates whatever K_e
    radii = [
        cac.spectral_radius(row, replace(plant, servo="pd", target_stiffness=k))
        for k in (5e3, 1e4, 2e4, 4e4)
    ]
    assert max(radii) - min(radii) < 2e-3
    assert max(radii) < ideal


def test_velocity_servo_tends_to_the_ideal_one_delayed_by_one_plant_step():
    # the servo integrates the command after using it: an infinitely fast loop follows the
    # integral of the commands up to the previous plant step
    row, plant = cac.PAPER_Z_ROW, cac.LoopPlant()
    fast = cac.spectral_radius(row, replace(plant, servo="velocity", bandwidth_hz=1e6))
    one_step = cac.spectral_radius(row, replace(plant, command_delay_steps=1))
    assert fast == pytest.approx(one_step, abs=1e-6)
    slow = [
        cac.spectral_radius(row, replace(plant, servo="velocity", bandwidth_hz=f))
        for f in (200.0, 50.0, 25.0)
    ]
    assert slow[0] < slow[1] < slow[2]  # a slower velocity loop, less margin


def test_delays_cost_the_paper_gains_their_stability():
    row, plant = cac.PAPER_Z_ROW, cac.LoopPlant()
    assert cac.spectral_radius(row, plant) < 1.0
    assert cac.spectral_radius(row, replace(plant, command_delay_steps=20)) > 1.0
    assert cac.spectral_radius(row, replace(plant, sensor_delay_samples=1)) > 1.0


def test_max_stable_stiffness_and_fastest_scale_sit_on_their_boundaries():
    row, plant = cac.PAPER_Z_ROW, cac.LoopPlant(servo="velocity", bandwidth_hz=50.0)
    k = cac.max_stable_stiffness(row, plant)
    assert cac.spectral_radius(row, replace(plant, target_stiffness=0.999 * k)) < 1.0
    assert cac.spectral_radius(row, replace(plant, target_stiffness=1.001 * k)) > 1.0
    s = cac.fastest_stable_scale(row, plant, 0.995)
    assert cac.spectral_radius(row.scaled(s), plant) == pytest.approx(0.995, abs=1e-6)
    assert cac.spectral_radius(row.scaled(0.99 * s), plant) > 0.995


def test_jacobian_stiffness_factor_of_a_uniform_error_and_of_the_gain_model():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 7))
    assert cac.jacobian_stiffness_factor(J, np.zeros((6, 7))) == pytest.approx(1.0)
    assert cac.jacobian_stiffness_factor(J, np.full((6, 7), 0.05)) == pytest.approx(1 / 1.05)
    # the gain model: a Jacobian gain g is the target seen as the spring K_e / (1 + g)
    row, plant = cac.PAPER_Z_ROW, cac.LoopPlant()
    g = -0.1
    assert cac.spectral_radius(row, replace(plant, jacobian_gain=g)) == pytest.approx(
        cac.spectral_radius(
            row, replace(plant, target_stiffness=K_E / (1 + g), target_damping=20.0 / (1 + g))
        ),
        abs=1e-9,
    )


def test_tipping_error_of_a_uniform_pattern():
    # S = -1 everywhere: J_e = (1 - j_e) J, G = 1 / (1 - j_e) reaches 1.1 at j_e = 1 - 1/1.1
    J = np.random.default_rng(1).normal(size=(6, 7))
    signs = -np.ones((6, 7))
    assert cac.tipping_error(J, signs, 1.1) == pytest.approx(1 - 1 / 1.1, abs=1e-3)
    assert cac.tipping_error(J, -signs, 1.1) == math.inf  # G < 1 for any positive error


def test_claim_measures_on_known_signals():
    assert claims.filter_gain(25.0, 25.0) == pytest.approx(1 / math.sqrt(2))
    t = np.arange(0.0, 5.0, T_S)
    angle = np.where(t < 2.0, 0.1, 0.0) + np.where((t > 3.0) & (t < 3.1), 0.1, 0.0)
    assert claims.realign_time(t, angle, 1.0, 0.05, 5.0) == pytest.approx(3.1 - 1.0, abs=T_S)
    assert claims.realign_time(t, angle, 1.0, 0.05, 3.05) == math.inf
    assert claims.realign_time(t, angle, 4.0, 0.05, 5.0) == 0.0
    columns = {
        "t": t,
        "force_n": np.where(t > 4.0, 0.0, 15.0),
        "force_n_ref": np.full(t.size, 15.0),
        "true_fx": np.zeros(t.size),
        "true_fy": np.full(t.size, 21.0),
    }
    score = claims.keeps_contact_and_limits(columns, None, 3.0, 20.0)
    assert not score["ok"]
    assert score["contact_loss_s"] == pytest.approx(np.count_nonzero(t > 4.0) * T_S)
    assert score["lateral_max_N"] == 21.0 and score["force_band_N"] == 15.0


# --- the profile and the re-tune (7.1) ------------------------------------------------------


def test_profile_scenarios_run_on_the_profile_and_carry_the_retune():
    profile = cac.loop_plant(load_scenario("solanes2018_profile"))
    assert profile.servo == "velocity" and profile.command_delay_steps == 0
    paper = cac.PAPER_Z_ROW
    target = cac.spectral_radius(paper, replace(profile, servo="ideal"))  # eq. (5)'s margin
    scale = cac.fastest_stable_scale(paper, profile, target)
    assert cac.spectral_radius(paper, profile) > 1.0  # the paper's gains: unstable here
    for name in PROFILE_CAC:
        scenario = load_scenario(name)
        assert cac.loop_plant(scenario) == profile, name
        row = cac.cac_z_row(scenario.stack)
        # the scenario's rounded gains: within 0.1 % of the re-tune, the paper's ratio kept
        assert row.mass == pytest.approx(paper.mass * scale, rel=1e-3), name
        assert row.damping / row.mass == pytest.approx(paper.damping / paper.mass, rel=1e-9)
    for name in ("solanes2018_asmc_jacobian_error", "solanes2018_asmc_target_motion"):
        assert cac.loop_plant(load_scenario(name)) == profile, name
    # the main job keeps its plant (the default pd servo)
    assert cac.loop_plant(load_scenario("solanes2018_obstacle_midpoint")).servo == "pd"


# --- closed loop: shortened studies ---------------------------------------------------------

TASK = "controller.stack.levels[0].tasks[0]"
POINT = "references.path={type: fixed}"
SETTLED = 3.0  # [s] the tool rests on the target
F_MAX = 20.0  # [N]
PAPER_GAINS = (f"{TASK}.mass=[37, 37, 48, 1, 1, 1]", f"{TASK}.damping=[187, 187, 240, 5, 5, 5]")
NO_ERROR = "plant.model_error.jacobian_error=0.0"

VARIANTS = [
    # 7.1: the CAC holding a point on the profile, the paper's and the re-tuned z row
    Variant("tune_paper", "solanes2018_cac_profile", (POINT, "duration=14", *PAPER_GAINS)),
    Variant("tune_retuned", "solanes2018_cac_profile", (POINT, "duration=14")),
    # Fig. 12: the first fast turn of the target and the 2.5 s it then holds still
    Variant("fast_asmc", "solanes2018_asmc_point_reorient", ("duration=7",)),
    Variant("fast_cac", "solanes2018_cac_point_reorient", ("duration=7",)),
    # 4.6.3: the ASMC on the profile with the sensor's cut-off at 73, 25 and 6 Hz
    *(
        Variant(
            f"filter_{fc:g}",
            "solanes2018_asmc_jacobian_error",
            (NO_ERROR, f"plant.sensor.cutoff_hz={fc}", "duration=12"),
        )
        for fc in (73.0, 25.0, 6.0)
    ),
    # 7.4: the CAC at 5 % and 15 % with the patterns 2 and 7 (the z row's G: 1.08 and 0.93 at
    # 5 %, 1.28 and 0.82 at 15 %, against the largest stable stiffness ratio 1.16)
    *(
        Variant(
            f"je{round(je * 100)}_s{seed}",
            "solanes2018_cac_jacobian_error",
            (
                f"plant.model_error.jacobian_error={je}",
                f"plant.model_error.jacobian_sign_seed={seed}",
                "duration=12",
            ),
        )
        for je in (0.05, 0.15)
        for seed in (2, 7)
    ),
    # 7.5 and the profile's face: the ASMC without error on a Winkler face and on the sheet
    *(
        Variant(
            f"face_{label}",
            "solanes2018_asmc_jacobian_error",
            (NO_ERROR, f"plant.surface.local_stiffness={k}", "duration=10"),
        )
        for label, k in (("winkler", "null"), ("sheet", "270000.0"))
    ),
    # 7.2: before the obstacles come up (12 s), the CAC with and without F_x, F_y fed back
    Variant("lat_cac", "solanes2018_cac_obstacles", ("duration=12",)),
    Variant(
        "lat_cac_no_lateral",
        "solanes2018_cac_obstacles",
        ("duration=12", f"{TASK}.use_lateral_forces=false"),
    ),
]


@pytest.fixture(scope="module")
def runs():
    results = run_variants(VARIANTS, None, jobs=2, progress=False, artifacts=False)
    return {r.variant.label: r for r in results}


def _decay_per_period(columns, first, second):
    def rms(a, b):
        sel = claims.window(columns, a, b)
        return np.sqrt(np.mean((columns["force_n"][sel] - columns["force_n_ref"][sel]) ** 2))

    periods = ((second[0] + second[1]) - (first[0] + first[1])) / 2.0 / T_S
    return float((rms(*second) / rms(*first)) ** (1.0 / periods))


@pytest.mark.slow
def test_retuned_cac_is_stable_on_the_profile_and_decays_as_the_model_says(runs):
    profile = cac.loop_plant(load_scenario("solanes2018_profile"))
    paper = claims.keeps_contact_and_limits(runs["tune_paper"].columns, None, SETTLED, F_MAX)
    retuned = runs["tune_retuned"]
    score = claims.keeps_contact_and_limits(retuned.columns, retuned.stop_reason, SETTLED, F_MAX)
    assert cac.spectral_radius(cac.PAPER_Z_ROW, profile) > 1.0
    assert paper["contact_loss_s"] > 0.0  # the paper's gains bounce off the target here
    assert score["ok"], score
    row = cac.cac_z_row(load_scenario("solanes2018_cac_profile").stack)
    rho = cac.spectral_radius(row, profile)
    measured = _decay_per_period(retuned.columns, (4.0, 7.0), (10.0, 13.0))
    assert math.log(measured) == pytest.approx(math.log(rho), rel=0.10)


@pytest.mark.slow
def test_cac_realigns_with_a_fast_turning_target_slower_than_asmc(runs):
    surface = Surface(
        SurfaceSpec.model_validate(
            load_scenario("solanes2018_asmc_point_reorient").raw["plant"]["surface"]
        )
    )
    one_degree = math.radians(1.0)
    realign = {}
    for law in ("asmc", "cac"):
        r = runs[f"fast_{law}"]
        assert claims.keeps_contact_and_limits(r.columns, r.stop_reason, SETTLED, F_MAX)["ok"]
        angle = claims.misalignment(r.columns, surface)
        realign[law] = claims.realign_time(r.columns["t"], angle, 4.5, one_degree, 7.0)
    # the turn ends at 4.5 s, the target then holds still to 7 s (module docstring)
    assert realign["asmc"] < 2.5
    assert math.isinf(realign["cac"])


@pytest.mark.slow
def test_a_filter_that_attenuates_the_switching_frequency_destabilises_asmc(runs):
    f_sm = 1.0 / (2.0 * T_S)  # [Hz] 4.6.3
    assert claims.filter_gain(73.0, f_sm) > 0.9 > claims.filter_gain(25.0, f_sm)
    scores = {
        fc: claims.keeps_contact_and_limits(
            runs[f"filter_{fc}"].columns, runs[f"filter_{fc}"].stop_reason, SETTLED, F_MAX
        )
        for fc in ("73", "25", "6")
    }
    assert scores["73"]["ok"], scores["73"]
    assert not scores["6"]["completed"]  # a safety stop: the force runs away
    assert scores["25"]["force_band_N"] > 1.5 * scores["73"]["force_band_N"]


@pytest.mark.slow
def test_cac_loses_contact_exactly_for_the_patterns_the_model_predicts(runs):
    scenario = load_scenario("solanes2018_cac_jacobian_error")
    robot_model = load_robot(scenario.spec.robot)
    J = robot_model.snapshot(robot_model.q_home, np.zeros(robot_model.nv), 0.0).jacobian_tool_local
    plant = cac.loop_plant(scenario)
    ratio = cac.max_stable_stiffness(cac.cac_z_row(scenario.stack), plant) / plant.target_stiffness
    verdicts = {}
    for je in (0.05, 0.15):
        for seed in (2, 7):
            G = cac.jacobian_stiffness_factor(J, je * cac.sign_pattern(seed, robot_model.nv))
            assert abs(G / ratio - 1.0) > 0.07  # clear of the model's boundary
            r = runs[f"je{round(je * 100)}_s{seed}"]
            ok = claims.keeps_contact_and_limits(r.columns, r.stop_reason, SETTLED, F_MAX)["ok"]
            verdicts[(je, seed)] = (ratio > G, ok)
    assert all(predicted == ok for predicted, ok in verdicts.values()), verdicts
    assert not verdicts[(0.15, 2)][1]  # the paper's claim: some error tips the CAC


@pytest.mark.slow
def test_cac_reads_the_tools_friction_as_a_soft_obstacle(runs):
    mu, f_n, k_d = 0.02, 15.0, 250.0  # [-], [N], [N/m] (6.1, 7.1)
    lag = mu * f_n / k_d  # [m]
    with_lateral = claims.tracking_rms(runs["lat_cac"].columns, 4.0, 12.0)
    without = claims.tracking_rms(runs["lat_cac_no_lateral"].columns, 4.0, 12.0)
    assert with_lateral > 2.0 * without
    assert with_lateral - without == pytest.approx(lag, abs=0.5 * lag)


@pytest.mark.slow
def test_the_torque_peaks_grow_with_the_face_s_rotational_stiffness(runs):
    """Eq. (20): the torque rows chatter in a band ``T_s u_alpha+ k_rot``. The sheet's face
    (k_l = 270 kN/m) is 13.5 times stiffer against tilts than the Winkler face (K_e = 20 kN/m),
    with the same normal stiffness: its torque peaks grow by that factor, corrected for the
    gains eq. (21) reached (within 30 %: the peaks are single samples of a chattering signal),
    and it keeps contact (the paper's 400 N mm: the 7.5 test's longer run)."""
    tool = ToolGeometry(ToolShapeSpec.model_validate(load_robot("panda").spec.tool.shape))
    k_rot = {
        "winkler": claims.face_rotational_stiffness(tool, 20000.0)[0],
        "sheet": claims.face_rotational_stiffness(tool, 270000.0)[0],
    }
    peak, band = {}, {}
    for face in k_rot:
        r = runs[f"face_{face}"]
        score = claims.keeps_contact_and_limits(r.columns, r.stop_reason, SETTLED, F_MAX)
        assert score["ok"], (face, score)
        c = r.columns
        sel = claims.window(c, SETTLED)
        peak[face] = max(np.max(np.abs(c["true_tx"][sel])), np.max(np.abs(c["true_ty"][sel])))
        u = max(np.max(c["u_alpha_plus"][sel]), np.max(c["u_beta_plus"][sel]))
        band[face] = T_S * u * k_rot[face]  # [N m]
    print(f"face: torque peaks {peak}, bands {band} [N m]")
    assert k_rot["sheet"] / k_rot["winkler"] == pytest.approx(13.5)
    assert peak["sheet"] / peak["winkler"] == pytest.approx(
        band["sheet"] / band["winkler"], rel=0.3
    )
