r"""Gierlak (2021) closed loop: tracking outside the depression, Fig. 14's trade-off, estimates.

The runs use a 250 Hz controller and 4 ms plant steps instead of the scenarios' 1 kHz / 1 ms, to
keep the suite short: the closed loop's dynamics are below 10 Hz, the stiffest plant mode (joint
friction's tanh band, about 360 1/s on the lightest joint) stays inside the semi-implicit
Euler's limit of 2 / dt = 500 1/s, and the results agree with the 1 kHz runs to a few mN and
micrometres. The speed of the 1 kHz scenario is measured by ``wbc bench``, not here. All runs
go through one pool of two worker processes, each only as long as its assertions need.

Steady state in the depression (flat bottom of depth ``h``, the path inside it from about
t = 31.5 s to 43.5 s): with ``s_n = 0`` and rates zero, (10) gives
``F_end - F_en = w_delta delta``, and the surface ``F_en = K_e (delta + F_end / K_e - h)``, so

.. math::  \delta = \frac{K_e h}{K_e + w_\delta}, \qquad
           F_{en} = F_{end} - \frac{w_\delta K_e h}{K_e + w_\delta},

the virtual spring ``w_delta`` in series with the surface: 1 mm and 10 N for ``w_delta = 0``,
0.5 mm and 5 N for ``w_delta = K_e``. ``delta`` is the tip's extra descent.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc.papers.gierlak2021 import model as gk
from wbc.papers.gierlak2021 import regressor as gr
from wbc.papers.gierlak2021.parameter_adaptation import ParameterAdaptationParams
from wbc.studies.compare import Variant, run_variants

TASK = "controller.stack.levels[0].tasks[0]"
FAST = ("plant.dt=0.004", "controller.rate_hz=250")
K_E, DEPTH, F_END = 1.0e4, 1.0e-3, 10.0  # [N/m], [m], [N]
OUTSIDE = (10.0, 28.0)  # [s] after the force ramp, before the depression
BEFORE = (20.0, 28.0)  # [s] reference height of D before the depression
BOTTOM = (35.0, 39.0)  # [s] on the flat bottom, settled


def sweep_variant(w_delta: float) -> Variant:
    return Variant(
        f"w_delta={w_delta:g}",
        "gierlak2021_depression",
        (*FAST, "duration=39", f"{TASK}.w_delta={w_delta}"),
    )


def stiffness_variant(label: str, k_e: float) -> Variant:
    """The same law with the surface's K_e changed; only delta_0 = F_end / K_e (7) follows."""
    overrides = (*FAST, "duration=16", f"plant.surface.stiffness={k_e}", f"{TASK}.stiffness={k_e}")
    return Variant(label, "gierlak2021_depression", overrides)


VARIANTS = [
    Variant("depression", "gierlak2021_depression", FAST),  # the whole 70 s
    Variant("force_only", "gierlak2021_force_only", (*FAST, "duration=39")),
    sweep_variant(5000.0),
    sweep_variant(40000.0),
    stiffness_variant("k_e_halved", 0.5 * K_E),
    stiffness_variant("k_e_doubled", 2.0 * K_E),
]


@pytest.fixture(scope="module")
def runs() -> dict[str, dict[str, np.ndarray]]:
    results = run_variants(VARIANTS, None, jobs=2, progress=False)
    for r in results:
        assert r.stop_reason is None, (r.variant.label, r.stop_reason)
    return {r.variant.label: r.columns for r in results}


def window(c: dict[str, np.ndarray], span: tuple[float, float]) -> np.ndarray:
    return (c["t"] >= span[0]) & (c["t"] <= span[1])


def force_error_max(c: dict[str, np.ndarray], span=OUTSIDE) -> float:
    """Largest |F_n - F_end| [N] of the true contact force over ``span``."""
    w = window(c, span)
    return float(np.max(np.abs(c["force_n"][w] - c["force_end"][w])))


def in_depression(c: dict[str, np.ndarray]) -> tuple[float, float]:
    """(mean force [N], extra descent of D [m]) on the flat bottom."""
    bottom, before = window(c, BOTTOM), window(c, BEFORE)
    descent = float(np.mean(c["z_d"][before]) - np.mean(c["z_d"][bottom]))
    return float(np.mean(c["force_n"][bottom])), descent


def predicted(w_delta: float) -> tuple[float, float]:
    delta = K_E * DEPTH / (K_E + w_delta)
    return F_END - w_delta * delta, delta


@pytest.mark.parametrize("label", ["depression", "force_only"])
def test_force_and_tangential_tracking_outside_the_depression(runs, label):
    c = runs[label]
    assert force_error_max(c) < 0.2  # [N]
    w = window(c, OUTSIDE)
    tangential = np.hypot(c["e_tau_1"][w], c["e_tau_2"][w])
    assert np.max(tangential) < 1e-3  # [m]
    # the tip sits at the predicted deformation delta_0 = F_end / K_e below the plane
    assert np.mean(c["z_d"][window(c, BEFORE)]) == pytest.approx(0.19 - F_END / K_E, abs=2e-5)


def test_force_control_follows_the_depression_down(runs):
    force, descent = in_depression(runs["force_only"])
    assert force == pytest.approx(F_END, abs=0.2)
    assert descent == pytest.approx(DEPTH, abs=0.05e-3)


def test_cooperation_lowers_the_force_and_the_descent(runs):
    force, descent = in_depression(runs["depression"])  # w_delta = 10000 N/m
    f_pred, d_pred = predicted(1.0e4)
    assert force < F_END - 2.0 and descent < 0.8 * DEPTH
    assert force == pytest.approx(f_pred, rel=0.05)
    assert descent == pytest.approx(d_pred, rel=0.05)
    assert np.mean(runs["depression"]["delta"][window(runs["depression"], BOTTOM)]) == (
        pytest.approx(d_pred, rel=0.05)
    )


def test_fig14_trade_off_is_monotonic_in_w_delta(runs):
    labels = {0.0: "force_only", 5000.0: "w_delta=5000", 1e4: "depression", 4e4: "w_delta=40000"}
    forces, descents = [], []
    for w_delta, label in sorted(labels.items()):
        force, descent = in_depression(runs[label])
        f_pred, d_pred = predicted(w_delta)
        assert force == pytest.approx(f_pred, rel=0.05), w_delta
        assert descent == pytest.approx(d_pred, rel=0.05), w_delta
        forces.append(force)
        descents.append(descent)
    assert np.all(np.diff(forces) < 0.0)
    assert np.all(np.diff(descents) < 0.0)
    assert all(0.0 < d < DEPTH * 1.05 for d in descents)


def test_force_recovers_after_the_depression(runs):
    c = runs["depression"]
    assert force_error_max(c, (50.0, 60.0)) < 0.2  # [N]


@pytest.mark.parametrize("label", ["k_e_halved", "k_e_doubled"])
def test_same_gains_work_with_another_stiffness(runs, label):
    assert force_error_max(runs[label], (10.0, 16.0)) < 0.5  # [N]


def test_estimates_stay_bounded_and_the_filtered_errors_within_the_proof(runs):
    c = runs["depression"]
    t = c["t"]
    p_tau_hat = np.array([c[f"p_hat_tau_{i + 1}"] for i in range(19)])
    p_n_hat = np.array([c[f"p_hat_n_{i + 1}"] for i in range(13)])
    assert np.all(np.isfinite(p_tau_hat)) and np.all(np.isfinite(p_n_hat))
    p_tau, p_n = gr.parameters_tau(), gr.parameters_n()
    # (57)-(58): the estimation errors stay within ||p||
    assert np.max(np.linalg.norm(p_tau_hat - p_tau[:, None], axis=0)) < np.linalg.norm(p_tau)
    assert np.max(np.linalg.norm(p_n_hat - p_n[:, None], axis=0)) < np.linalg.norm(p_n)
    # They move most while the force ramps up (5-10 s) and in the depression; at the end the
    # adaptation rate is well below its busiest 5 s window (Fig. 13: bounded, settling).
    for name in ("p_hat_tau_rate_norm", "p_hat_n_rate_norm"):
        rate = c[name]
        busiest = max(np.mean(rate[window(c, (a, a + 5.0))]) for a in np.arange(0.0, 65.0, 5.0))
        assert np.mean(rate[window(c, (60.0, 70.0))]) < 0.4 * busiest, name
    # (55)-(56): ultimate bounds k p_max^2 / (4 K_D) of the filtered errors, after the ramp
    adaptation = ParameterAdaptationParams(type="parameter_adaptation", task="x")
    b_s_tau = adaptation.k_tau * np.linalg.norm(p_tau) ** 2 / (4 * 1.0)  # [m/s]
    b_s_n = adaptation.k_n * np.linalg.norm(p_n) ** 2 / (4 * 0.002)  # [N/s]
    settled = t >= 10.0
    assert np.max(np.hypot(c["s_tau_1"][settled], c["s_tau_2"][settled])) < b_s_tau
    assert np.max(np.abs(c["s_n"][settled])) < b_s_n


def test_true_and_measured_forces_agree(runs):
    c = runs["depression"]
    w = window(c, OUTSIDE)
    assert np.max(np.abs(c["force_en"][w] - c["force_n"][w])) < 0.02  # [N] sensor lag only
    assert gk.TABLE_A1.k_e == K_E
