"""Solanes et al. 2018: the measures behind the rows of 6.2, 6.5, 7.2, 7.3, 7.5 and 4.6.3.

The studies (``wbc study run solanes2018_obstacle_position``, ``_switching_laws``,
``_lifted_target``, ``_cac_large_gains``, ``_bandwidths``, ``_active_phases``) run at full
length; here their measures are checked against signals whose answer is known, the declared
bandwidths against the frequency response they stand for, the CAC rows chosen as "large"
against the loop model, and level 2's closed loop against its declared gains in one short run.
"""

import math
import re

import numpy as np
import pytest

from wbc.papers.solanes2018 import cac
from wbc.papers.solanes2018.studies import active_phases, bandwidths, cac_large_gains, switching
from wbc.runs.scenario import load_scenario
from wbc.studies.compare import run_variants
from wbc.studies.registry import STUDIES

T_S = 0.02  # [s]


def ticks(n: int) -> np.ndarray:
    return np.arange(n) * T_S


def test_a_force_changing_sign_every_tick_switches_at_the_sliding_mode_frequency():
    t = ticks(500)
    x = np.where(np.arange(500) % 2 == 0, 1.0, -1.0)  # +1, -1, ...: the ideal sliding mode
    s = switching.switching_stats(t, x, 0.0)
    assert s["mean_run_ticks"] == 1.0
    assert s["crossings_hz"] == pytest.approx(499 / (500 * T_S))
    assert s["dominant_hz"] == pytest.approx(1.0 / (2.0 * T_S))  # 25 Hz
    assert s["share_above"] == 0.5 and s["share_above_band"] == pytest.approx(1.0)
    assert s["rms"] == pytest.approx(1.0) and s["p99_abs"] == pytest.approx(1.0)
    assert switching.switches_around_reference(s)


def test_a_force_beside_its_reference_does_not_switch_around_it():
    t = ticks(500)
    slow = 0.5 + 0.2 * np.sin(2 * math.pi * 0.5 * t)  # always above: no crossing
    s = switching.switching_stats(t, slow, 0.0)
    assert s["crossings_hz"] == 0.0 and s["share_above"] == 1.0
    assert s["dominant_hz"] == pytest.approx(0.5)
    assert s["share_above_band"] < 1e-6
    assert not switching.switches_around_reference(s)


def test_similar_magnitude_is_a_ratio_of_rms_within_the_factor():
    t = ticks(400)
    x = np.sin(2 * math.pi * 3.0 * t)
    a = switching.switching_stats(t, x, 0.0)
    assert switching.similar_magnitude(a, switching.switching_stats(t, 1.9 * x, 0.0))
    assert not switching.similar_magnitude(a, switching.switching_stats(t, 2.1 * x, 0.0))


def test_a_window_too_short_is_refused_with_its_bounds():
    with pytest.raises(ValueError, match=r"window \[5, 6\) s holds 0 samples"):
        switching.switching_stats(ticks(100), np.ones(100), 5.0, 6.0)


@pytest.mark.parametrize("kp, kv", [(3.0, 5.0), (1.0, 0.5), (6.76, 5.05), (0.5, 5.0)])
def test_second_order_bandwidth_is_where_the_response_falls_by_3_db(kp, kv):
    f = bandwidths.second_order_bandwidth_hz(kp, kv)
    w = 2 * math.pi * f
    gain = abs(kp / complex(kp - w * w, kv * w))
    assert gain == pytest.approx(1 / math.sqrt(2), rel=1e-9)


def test_first_order_bandwidth_of_the_sliding_surface():
    # phi = sigma + K sigma' = 0: sigma decays at 1 / K; K = 0.15 s: 1.06 Hz
    assert bandwidths.first_order_bandwidth_hz(0.15) == pytest.approx(1 / (2 * math.pi * 0.15))


def test_step_times_match_an_integration_of_the_loop():
    kp, kv, dt = 3.0, 5.0, 1e-4
    e, v, t, half = 1.0, 0.0, 0.0, None
    while e >= 0.1:
        v += -(kv * v + kp * e) * dt
        e += v * dt
        t += dt
        if half is None and e < 0.5:
            half = t
    model_half, model_tenth = bandwidths.step_times(kp, kv)
    assert model_half == pytest.approx(half, abs=2e-3)
    assert model_tenth == pytest.approx(t, abs=2e-3)


def test_every_declared_kinematic_bandwidth_is_a_tenth_of_the_switching_frequency_or_less():
    declared = bandwidths.declared_bandwidths()
    f_sm = declared["switching_frequency_hz"]
    assert f_sm == pytest.approx(25.0)
    found = []
    for law in ("asmc", "cac"):
        for task in declared[law].values():
            rows = task.values() if "bandwidth_hz" not in task else [task]
            found += [r["bandwidth_hz"] for r in rows]
    assert len(found) == 4 + 7  # ASMC: 2 constraints, tracking, posture; CAC: 6 rows, posture
    assert max(found) < f_sm / 10


def test_decay_rate_of_an_exponential():
    t = ticks(400)
    assert bandwidths.decay_rate(t, 0.02 * np.exp(-0.7 * t), 0.02) == pytest.approx(0.7, rel=1e-6)
    assert bandwidths.decay_rate(t, np.full(400, 0.02), 0.02) is None


def test_activations_closer_than_the_gap_are_one_phase():
    t = ticks(20)
    on = np.zeros(20, bool)
    on[[2, 3, 5, 6, 15]] = True  # two ticks apart, then 0.18 s later
    expected = {
        0.0: [(0.04, 0.06), (0.1, 0.12), (0.3, 0.3)],
        0.05: [(0.04, 0.12), (0.3, 0.3)],
        0.2: [(0.04, 0.3)],
    }
    for gap, phases in expected.items():
        np.testing.assert_allclose(active_phases.active_phases(t, on, gap), phases, atol=1e-12)
    assert active_phases.active_phases(t, np.zeros(20, bool), 1.0) == []


def test_the_large_cac_rows_are_the_model_s_fastest_and_its_edge():
    rows = cac_large_gains.z_rows()
    paper, fastest, edge = rows["paper"], rows["fastest"], rows["edge"]
    assert paper["mass_kg"] == 48.0 and paper["damping_N_s_m"] == 240.0
    assert edge["radius_model"] == pytest.approx(cac_large_gains.EDGE_RADIUS, abs=1e-4)
    assert edge["scale"] < fastest["scale"] < paper["scale"]  # larger gains than the paper's
    assert fastest["radius_model"] < min(paper["radius_model"], edge["radius_model"])
    for row in rows.values():  # C_d / M_d kept at the paper's 5 1/s
        assert row["damping_N_s_m"] / row["mass_kg"] == pytest.approx(5.0, rel=1e-3)
    plant = cac.loop_plant(load_scenario(cac_large_gains.SCENARIO))
    below = cac.PAPER_Z_ROW.scaled(0.9 * edge["scale"])
    assert cac.spectral_radius(below, plant) > cac_large_gains.EDGE_RADIUS


def test_level_2_closes_its_step_as_its_declared_gains_say(tmp_path):
    """The tracking loop's error halves within a third of the linear model's half-time.

    Over the first half of the 20 mm step ``K_T,p e`` >= 0.03 m/s^2, and level 2's switching
    term ``u_T+ = 0.01`` m/s^2 moves the error's acceleration by at most a third of that.
    """
    variants = [v for v in bandwidths.step_variants(4.0) if v.label == "step_pd"]
    (result,) = run_variants(variants, tmp_path, jobs=1, progress=False, artifacts=False)
    assert result.stop_reason is None
    measured = bandwidths.step_result(result.columns)
    model_half, _ = bandwidths.step_times(3.0, 5.0)
    print(f"half-time {measured['half_s']} s, the linear model's {model_half:.3f} s")
    assert measured["initial_error_mm"] == pytest.approx(1e3 * bandwidths.STEP, rel=1e-3)
    assert measured["half_s"] == pytest.approx(model_half, rel=1 / 3)


ROW_STUDIES = (
    "solanes2018_obstacle_position",
    "solanes2018_switching_laws",
    "solanes2018_lifted_target",
    "solanes2018_cac_large_gains",
    "solanes2018_bandwidths",
    "solanes2018_active_phases",
)


@pytest.mark.parametrize("name", ROW_STUDIES)
def test_every_row_study_declares_units_and_builds_distinct_runs(name):
    study = STUDIES.get(name)
    assert study.name == name and study.description
    for param, info in study.Params.model_fields.items():
        assert re.match(r"\[[^\]]+\] ", info.description or ""), (name, param)
    variants = study().variants(study.Params())
    labels = [v.label for v in variants]
    assert labels and len(set(labels)) == len(labels)
    for v in variants:  # every run's scenario loads with its overrides
        load_scenario(v.scenario, list(v.overrides))
