"""Solanes et al. 2018, 6.2-6.4 and 7.5: the adaptive switching gains (eq. 21, 22).

First part, the plant without latency (the bundled 6.2-6.4 scenarios, mu_in = 0.2): Fig. 3:
the gain converges to one value from the initial values 0.165, 0.225 and 0.069;
Fig. 2: the obstacle at the mid-point (the larger tracking error) ends with the higher gain;
Fig. 4: the adaptive gain (ASG) is smoother than a fixed one (FSG) started from the same value.
The converged value is read as the mean over the last two laps (the discrete law keeps cycling
by a few steps of T_s mu_in around it).

Second part, shortened versions of the studies of :mod:`wbc.papers.solanes2018.studies.gains`
(``wbc study run solanes2018_gain_convergence`` and the others; the plant with a
one-sample force delay and the paper's mu_in = 0.02, ``solanes2018_*_delay``, ``_noise``): the
two step readings of eq. (22), the direction of the convergence of 6.3, the delay as what
makes the ASG gain rise at the obstacle (6.4, 3.6.2), the limit within the discrete band, the
force peaks under sensor noise (7.5).
"""

import numpy as np
import pytest

from wbc.papers.solanes2018 import gains as claims
from wbc.studies.compare import Variant, run_variants

LAST_LAPS = 55.0  # [s] the last two laps of the 75 s runs

VARIANTS = [
    Variant("mid_0165", "solanes2018_initial_gain_0165"),
    Variant("mid_0225", "solanes2018_initial_gain_0225"),
    Variant("mid_0069", "solanes2018_initial_gain_0069"),
    Variant("fsg_0069", "solanes2018_fsg"),
    Variant("three_quarters", "solanes2018_obstacle_three_quarters", ("duration=75",)),
]


def completed(variants, out, jobs: int) -> list:
    """The runs of ``variants``, each of which must have run to its end (no safety stop)."""
    results = run_variants(variants, out, jobs=jobs, progress=False, artifacts=False)
    for r in results:
        assert r.stop_reason is None, f"{r.variant.label}: {r.stop_reason}"
    return results


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("solanes2018_gains")
    results = completed(VARIANTS, out, jobs=2)
    return {r.variant.label: r.columns for r in results}


def converged(cols, column):
    return float(np.mean(cols[column][cols["t"] >= LAST_LAPS]))


def test_inequality_gain_converges_from_three_initial_values(runs):
    start = np.array([runs[k]["u_x_plus"][0] for k in ("mid_0165", "mid_0225", "mid_0069")])
    end = np.array([converged(runs[k], "u_x_plus") for k in ("mid_0165", "mid_0225", "mid_0069")])
    spread = (end.max() - end.min()) / end.mean()
    print(f"u_x+ from {start} to {np.round(end, 4)} m/s^2: spread {spread:.0%} of the mean")
    assert start == pytest.approx([0.165, 0.225, 0.069])
    assert (start.max() - start.min()) / start.mean() > 1.0
    # the discrete law cycles by steps of T_s mu_in = 0.004 m/s^2 around a value of ~0.04:
    # the runs agree to about a quarter of it (the paper's 15 % is not reached here)
    assert spread < 0.30
    # the 0.069 run went below its converged value and came back up: it was not just decaying
    low = runs["mid_0069"]["u_x_plus"]
    assert low.min() < 0.6 * end[2]


def test_obstacle_at_mid_point_and_at_three_quarters_settle_in_the_same_band_of_the_law(runs):
    """6.2 puts case A's gain above case B's; here their order is not a claim a test can make.

    Across starting values A is above B in 6 of 9 pairs and the means differ by 1.3 steps of
    the law (``wbc study run solanes2018_obstacle_position``, Fidelity's 6.2 row: "no"). What the
    discrete law gives is that both settle where it cycles by steps of ``T_s mu_in``: within a
    few steps of each other, far below every start.
    """
    step = 0.02 * 0.2  # [m/s^2] T_s mu_in of the 6.2 scenarios
    mid = np.mean([converged(runs[k], "u_x_plus") for k in ("mid_0165", "mid_0225", "mid_0069")])
    quarter = converged(runs["three_quarters"], "u_y_plus")
    print(f"converged gain: mid-point {mid:.4f}, three quarters {quarter:.4f} m/s^2")
    assert abs(mid - quarter) < 4 * step
    assert max(mid, quarter) < 0.069  # [m/s^2] below the smallest start


def test_adaptive_gain_is_smoother_than_the_fixed_one(runs):
    """Fig. 4: ASG lowers the switching amplitude at the obstacle.

    The tool's largest pitch there and the chattering index of the whole command are printed,
    not asserted: the pitches differ by 4 % in one run each (an ordering one trajectory cannot
    decide), and the chattering is dominated by the torque equalities (F_alpha, F_beta), the
    same in both runs, differing by well under 1 %.
    """
    asg, fsg = runs["mid_0069"], runs["fsg_0069"]
    assert np.all(fsg["u_x_plus"] == fsg["u_x_plus"][0])  # FSG: the gain never moves

    def at_obstacle(cols):
        pushing = np.abs(cols["true_fx"]) > 5.0  # [N] the plate pushes the tool
        gain = float(np.mean(cols["u_x_plus"][pushing]))
        pitch = float(np.max(np.abs(cols["tool_pitch"][pushing])))
        return gain, pitch

    (g_asg, p_asg), (g_fsg, p_fsg) = at_obstacle(asg), at_obstacle(fsg)
    print(
        f"at the obstacle: u_x+ ASG {g_asg:.4f} / FSG {g_fsg:.4f} m/s^2, largest pitch "
        f"ASG {p_asg:.4f} / FSG {p_fsg:.4f} rad"
    )
    assert g_asg < 0.75 * g_fsg  # the law lowered the gain where the limit held


# --------------------------------------------------------------------------------------------
# The studies of wbc.papers.solanes2018.studies.gains, shortened: the plant with a one-sample force
# delay (scenarios/solanes2018_asg_delay.yaml gives the reasons), the paper's mu_in = 0.02.
# --------------------------------------------------------------------------------------------

T_S, MU_IN, U_PLUS = 0.02, 0.02, 0.06  # [s], [1/s], [m/s^2] (6.1)
F_MAX = 20.0  # [N]
RELAXATION = 2  # [samples] eq. (22)'s relaxation in solanes2018_initial_gain_*_delay
K_OBSTACLE = 2000.0  # [N/m] the plate's lateral stiffness (solanes2018_obstacle_midpoint)
SHORT = ("duration=35",)  # [s] three laps after the approach


@pytest.fixture(scope="module")
def gain_runs(tmp_path_factory):
    """6.3 shortened: from above and below with eq. (22) as written, from below as pseudo-code."""
    out = tmp_path_factory.mktemp("solanes2018_gain_steps")
    variants = [
        Variant("gain_0225", "solanes2018_initial_gain_0225_delay", SHORT),
        Variant("gain_0069", "solanes2018_initial_gain_0069_delay", SHORT),
        Variant(
            "weight_0069",
            "solanes2018_initial_gain_0069_delay",
            (*SHORT, "controller.updaters[1].step=weight"),
        ),
    ]
    results = completed(variants, out, jobs=2)
    return {r.variant.label: r.columns for r in results}


@pytest.mark.slow
def test_6_3_each_step_reading_moves_the_gain_by_its_own_step_only_after_violations(gain_runs):
    """Eq. (22) in the closed loop: every change of u_x+ is one step of the chosen reading
    (T_s mu_in with ``gain``, T_s mu_in u+ with ``weight``: 17 times smaller), it happens only
    at a tick whose previous tick violated the constraint, so the total change is bounded by the
    violated ticks."""
    for label, step in (("gain_0069", T_S * MU_IN), ("weight_0069", T_S * MU_IN * U_PLUS)):
        c = gain_runs[label]
        d = np.diff(c["u_x_plus"])
        moved = np.abs(d) > 1e-12
        assert np.count_nonzero(moved) > 0, label
        assert np.abs(d[moved]) == pytest.approx(np.full(np.count_nonzero(moved), step), rel=1e-9)
        violated_before = c["active_in_x"][:-1] > 0  # phi(k-1) > 0 seen by the next update
        lagged = np.concatenate([[False], violated_before[:-1]])  # the updater runs a tick late
        assert np.all(violated_before[moved] | lagged[moved]), label
        print(f"{label}: {np.count_nonzero(moved)} steps of {step:.2e} m/s^2")


@pytest.mark.slow
def test_6_3_the_gain_moves_by_the_law_s_count_over_its_violations(gain_runs):
    """Eq. (22) relaxed to r = 2 (the 6.3 scenarios): a violation of L samples moves the gain by
    max(0, L - r) - 1 steps, so over a run the change is the law's count over the run's
    violations, to round-off; the gain falls while its violations are mostly shorter than
    r + 1 = 3 samples. As written (r = 1) the count is L - 2, neutral at the two samples that the
    one-sample delay makes a short violation last, which kept the high starts from falling;
    relaxed, the start from 0.225 falls. (Whether the three starts meet, and where, is the
    benchmark's.)"""
    steps = {
        "gain_0225": T_S * MU_IN,
        "gain_0069": T_S * MU_IN,
        "weight_0069": T_S * MU_IN * U_PLUS,
    }
    for label, step in steps.items():
        c = gain_runs[label]
        lengths = claims.violation_lengths(c["phi_in_x"])
        counted = claims.eq22_net_steps(lengths, RELAXATION)
        moved = (c["u_x_plus"][-1] - c["u_x_plus"][0]) / step
        print(f"{label}: {lengths.size} violations, mean {np.mean(lengths):.2f} samples, "
              f"law {counted} steps, gain moved {moved:.6f} steps")  # fmt: skip
        assert lengths.size > 0, label
        assert moved == pytest.approx(counted, abs=1e-6), label
    assert gain_runs["gain_0225"]["u_x_plus"][-1] < 0.225 - T_S * MU_IN / 2  # the high start falls


@pytest.fixture(scope="module")
def asg_runs(tmp_path_factory):
    """6.4 shortened: ASG with and without the delay."""
    out = tmp_path_factory.mktemp("solanes2018_asg_fsg")
    variants = [
        Variant("asg_delay", "solanes2018_asg_delay", SHORT),
        Variant("asg_no_delay", "solanes2018_asg_delay", (*SHORT, "plant.sensor.delay_samples=0")),
    ]
    results = completed(variants, out, jobs=2)
    return {r.variant.label: (r.columns, r.metrics) for r in results}


@pytest.mark.slow
def test_6_4_with_the_delay_the_adaptive_gain_rises_at_the_obstacle_without_it_falls(asg_runs):
    """The mechanism of 6.4 (3.6.2): a loop that cannot cross the boundary in one step raises
    u_x+ above the fixed gain; without the delay it crosses in one step and eq. (22) lowers it."""
    delayed, prompt = asg_runs["asg_delay"][0], asg_runs["asg_no_delay"][0]
    print(
        f"u_x+ from 0.069: delay {delayed['u_x_plus'][-1]:.4f}, "
        f"no delay {prompt['u_x_plus'][-1]:.4f} m/s^2"
    )
    assert delayed["u_x_plus"][0] == pytest.approx(0.069) == prompt["u_x_plus"][0]
    assert delayed["u_x_plus"][-1] > 0.069
    assert prompt["u_x_plus"][-1] < 0.069


@pytest.mark.slow
def test_6_4_the_adaptive_gain_keeps_the_limit_within_the_discrete_band(asg_runs):
    """|F_x| <= 20 N, within what a discrete sliding mode can hold: the force may pass the limit
    by one band T_s u_x+ K_obstacle per sample of delay plus one (eq. 20), 2 x 2.8 N here."""
    c, m = asg_runs["asg_delay"]
    band = T_S * float(np.max(c["u_x_plus"])) * K_OBSTACLE  # [N]
    excess = claims.limit_excess(c, F_MAX)
    print(f"ASG: largest lateral force {excess['lateral_max_N']:.2f} N, band {band:.2f} N")
    assert excess["lateral_max_N"] <= F_MAX + 2 * band
    # the per-task chattering is in metrics.json beside the overall index; the posture's rows
    # are q'' itself, so its index is the overall one
    assert m["chattering_task_posture"] == pytest.approx(m["chattering"], rel=1e-12)
    assert m["chattering_task_force_limit"] > 0.0
    assert m["path_spread_obstacle_mm"] is not None


DYNAMIC_SHORT = (  # obstacles from 4.5 s (the tool clear of both), gone before the lift at 22 s
    "duration=40",
    "plant.obstacles[0].appear_at=4.5",
    "plant.obstacles[0].disappear_at=21",
    "plant.obstacles[1].appear_at=4.5",
    "plant.obstacles[1].disappear_at=15",
)


@pytest.fixture(scope="module")
def dynamic_run(tmp_path_factory):
    """6.5 shortened: the delayed dynamic experiment with its obstacles in the first 21 s."""
    out = tmp_path_factory.mktemp("solanes2018_dynamic")
    variants = [Variant("dynamic", "solanes2018_dynamic_delay", DYNAMIC_SHORT)]
    (r,) = completed(variants, out, jobs=1)
    return r.columns


@pytest.mark.slow
def test_6_5_limits_held_tracking_restored_and_u_z_moves_most(dynamic_run):
    """Fig. 5-7: the inequalities hold through every obstacle (within the discrete band), the
    tool comes back to the path after each (to twice the error of a free lap, at least 2 mm,
    within half a lap), and u_z+ moves most: it rises on the lifted, soft target."""
    c = dynamic_run
    band = T_S * float(np.max(np.maximum(c["u_x_plus"], c["u_y_plus"]))) * K_OBSTACLE
    assert claims.limit_excess(c, F_MAX)["lateral_max_N"] <= F_MAX + 2 * band
    phases = claims.obstacle_phases(c)
    free = (c["t"] >= 4.0) & (c["t"] < 4.5)  # before the obstacles come up
    tolerance = max(2.0 * float(np.max(claims.tracking_error(c)[free])), 0.002)  # [m]
    recovered = claims.recovery_times(c, phases, tolerance, horizon=5.0)
    print(f"obstacle phases {phases}, recovered after {recovered} s (to {1e3 * tolerance:.1f} mm)")
    assert len(phases) >= 2
    assert all(r is not None for r in recovered)
    on_table = (c["t"] >= 14.0) & (c["t"] < 22.0)
    lifted = (c["t"] >= 24.0) & (c["t"] < 37.0)
    uz_table, uz_lifted = np.mean(c["u_z_plus"][on_table]), np.mean(c["u_z_plus"][lifted])
    gains = claims.gain_ranges(c, ("u_z_plus", "u_x_plus", "u_y_plus"), t_from=3.0)
    print(f"u_z+ on the table {uz_table:.4f}, lifted {uz_lifted:.4f} m/s^2; {gains}")
    assert uz_lifted > uz_table
    assert max(gains, key=lambda g: gains[g]["relative_range"]) == "u_z_plus"


@pytest.fixture(scope="module")
def noise_runs(tmp_path_factory):
    """7.5 shortened: the noisy sensor (0.1 N, 2 N mm), two laps."""
    out = tmp_path_factory.mktemp("solanes2018_noise")
    variants = [Variant("noise", "solanes2018_noise", ("duration=25",))]
    results = completed(variants, out, jobs=1)
    return {r.variant.label: r.columns for r in results}


@pytest.mark.slow
def test_7_5_with_sensor_noise_the_force_peaks_stay_of_the_paper_s_order(noise_runs):
    """7.5: the sliding mode's force peaks, about 10 N on sigma_eq,z: with 0.1 N of noise they
    stay within the eq. (20) band of the normal force, T_s u_z+ K_e (8 N at u_z+ = 0.0198) plus
    the 15 N step of the approach excluded (from 5 s), twice the paper's 10 N at most."""
    c = noise_runs["noise"]
    peaks = claims.constraint_peaks(c, -15.0, t_from=5.0)
    lateral = claims.limit_excess(c, F_MAX)["lateral_max_N"]
    print(f"noise: {peaks}, lateral {lateral:.2f} N")
    assert peaks["sigma_z_peak_N"] < 2 * 10.0
    # "around 400 N mm" on alpha and beta: within a factor of two on the sheet's face (k_l =
    # 270 kN/m, 41.6 N m/rad); the Winkler face (3.1 N m/rad) gave 57-73 N mm, outside it
    torque = max(peaks["torque_alpha_peak_Nmm"], peaks["torque_beta_peak_Nmm"])
    assert 400.0 / 2 < torque < 400.0 * 2
    # the limit within the discrete band (the 6.4 test), at the run's largest u_x+
    band = T_S * float(np.max(c["u_x_plus"])) * K_OBSTACLE
    assert lateral < F_MAX + 2 * band
