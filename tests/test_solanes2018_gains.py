"""Solanes et al. 2018, 6.2-6.4: the adaptive inequality gain (eq. 22) over seven laps.

Fig. 3: the gain converges to one value from the initial values 0.165, 0.225 and 0.069;
Fig. 2: the obstacle at the mid-point (the larger tracking error) ends with the higher gain;
Fig. 4: the adaptive gain (ASG) is smoother than a fixed one (FSG) started from the same value.
The converged value is read as the mean over the last two laps (the discrete law keeps cycling
by a few steps of T_s mu_in around it).
"""

import numpy as np
import pytest

from wbc.compare import Variant, run_variants

LAST_LAPS = 55.0  # [s] the last two laps of the 75 s runs

VARIANTS = [
    Variant("mid_0165", "solanes2018_initial_gain_0165"),
    Variant("mid_0225", "solanes2018_initial_gain_0225"),
    Variant("mid_0069", "solanes2018_initial_gain_0069"),
    Variant("fsg_0069", "solanes2018_fsg"),
    Variant("three_quarters", "solanes2018_obstacle_three_quarters", ("duration=75",)),
]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("solanes2018_gains")
    results = run_variants(VARIANTS, out, jobs=2, progress=False, artifacts=False)
    for r in results:
        assert r.stop_reason is None, f"{r.variant.label}: {r.stop_reason}"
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


def test_obstacle_at_mid_point_ends_with_a_higher_gain_than_at_three_quarters(runs):
    mid = np.mean([converged(runs[k], "u_x_plus") for k in ("mid_0165", "mid_0225", "mid_0069")])
    quarter = converged(runs["three_quarters"], "u_y_plus")
    print(f"converged gain: mid-point {mid:.4f}, three quarters {quarter:.4f} m/s^2")
    assert mid > quarter


def test_adaptive_gain_is_smoother_than_the_fixed_one(runs):
    """Fig. 4: ASG lowers the switching amplitude at the obstacle and the tool's pitch deviation.

    The chattering index of the whole command is printed, not asserted: it is dominated by the
    torque equalities (F_alpha, F_beta), the same in both runs, and differs by well under 1 %.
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
    assert g_asg < 0.75 * g_fsg
    assert p_asg < p_fsg
