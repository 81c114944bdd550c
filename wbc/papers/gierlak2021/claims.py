r"""Gierlak's (2021) claims as numbers: what the law predicts, and the measures to compare.

The predictions state consequences of the law of
:mod:`wbc.papers.gierlak2021.cooperative_force` (errors
(5)-(7), filtered errors (9)-(10), the law (17), the robust term (34)-(35), the adaptation
(38)-(39)) in closed form, with the assumptions under which they hold; the measures
(:func:`settling_time`, :func:`part_changes`) read a run's time series. The fidelity tests and
the pack's studies (:mod:`wbc.papers.gierlak2021.studies`) hold the runs against them.

Steady state in the normal direction
------------------------------------
With ``s_n = 0`` and every rate zero, (10) reads ``F_end - F_en = w_delta delta``. A surface of
stiffness ``K_e`` whose height under the tip is ``h`` [m] above the nominal plane pushes with
``F_en = K_e (c_n - c_n_nom - h)`` (c_n into the surface), and (7) with the law's nominal
stiffness ``K_nom`` is ``delta = c_n - c_n_nom - F_end / K_nom``. Eliminating ``c_n``:

.. math::  F_{end} - F_{en} = \frac{w_\delta K_e}{K_e + w_\delta}\,(d_h - h), \qquad
           d_h = F_{end} \Bigl(\frac{1}{K_e} - \frac{1}{K_{nom}}\Bigr),

the virtual spring ``w_delta`` in series with the surface, loaded by the surface's error ``-h``
and by the error ``d_h`` [m] of the predicted deformation. With ``w_delta = 0`` (force control)
the force error is zero whatever ``h`` and ``K_nom``: "knowledge of K_e is not required" means
the loop stays stable and its error is this bounded offset, zero only for pure force control.
"""

from __future__ import annotations

import math

import numpy as np


def normal_force_error(
    w_delta: float, k_e: float, f_end: float, k_nominal: float | None = None, h: float = 0.0
) -> float:
    r"""Steady ``F_end - F_en`` [N] of the law on a surface of height ``h`` (module docstring).

    Args:
        w_delta: co-operation gain [N/m].
        k_e: the surface's true stiffness [N/m].
        f_end: desired force [N].
        k_nominal: the law's K_e of (7) [N/m] (None: the true one).
        h: height of the surface under the tip above the nominal plane [m] (< 0 in a
            depression).

    Returns:
        ``w K_e (d_h - h) / (K_e + w)`` [N].
    """
    k_nom = k_e if k_nominal is None else k_nominal
    dh = f_end * (1.0 / k_e - 1.0 / k_nom)
    return w_delta * k_e * (dh - h) / (k_e + w_delta)


def ultimate_bounds(
    p_tau: np.ndarray,
    p_n: np.ndarray,
    k_tau: float,
    k_n: float,
    kd_tau_min: float,
    kd_n: float,
) -> dict[str, float]:
    r"""The ultimate bounds (55)-(58) of Theorem 1 and what they imply for the errors.

    ``||s_tau|| <= k_tau p_tau,max^2 / (4 K_Dtau,min)`` (55), ``|s_n| <= k_n p_n,max^2 /
    (4 K_Dn)`` (56), ``||p~|| <= p_max`` (57)-(58), taking ``p_max = ||p||`` (Assumption 5).
    Since ``s = e' + Lambda e`` (9)-(10), an error driven by a bounded ``s`` ends within
    ``b_s / Lambda``: the tangential error within ``b_s_tau / Lambda_tau`` [m], the normal
    combination ``F~_en - w_delta delta`` within ``b_s_n / Lambda_n`` [N] (returned with
    ``Lambda = 1``; divide by the gains).

    Args:
        p_tau: the true parameter vector (A28).
        p_n: the true parameter vector (A29).
        k_tau: sigma-modification gain of (38) [-].
        k_n: sigma-modification gain of (39) [-].
        kd_tau_min: smallest entry of K_Dtau [kg/s].
        kd_n: K_Dn [s].

    Returns:
        ``b_s_tau`` [m/s], ``b_s_n`` [N/s], ``b_p_tau``, ``b_p_n`` (units of (A28)-(A29)).
    """
    p_tau_max = float(np.linalg.norm(p_tau))
    p_n_max = float(np.linalg.norm(p_n))
    return {
        "b_s_tau": k_tau * p_tau_max**2 / (4.0 * kd_tau_min),
        "b_s_n": k_n * p_n_max**2 / (4.0 * kd_n),
        "b_p_tau": p_tau_max,
        "b_p_n": p_n_max,
    }


def robust_band_tangential(bound: float, gain: float, width: float) -> float:
    r"""Largest ``||s_tau||`` [m/s] at which the smoothed (34) still balances ``||Psi_tau||``.

    ``K s / sqrt(s^2 + eps^2) = b`` at ``s = eps b / sqrt(K^2 - b^2)``: beyond it the robust
    term alone exceeds the disturbance (Assumption 4, ``K > b``), so a quasi-static ``s_tau``
    ends inside (the PD part only helps).

    Args:
        bound: b_tau >= ||Psi_tau|| [N].
        gain: K_tau [N].
        width: epsilon_tau [m/s].

    Raises:
        ValueError: ``K <= b`` (Assumption 4 does not hold).
    """
    if gain <= bound:
        raise ValueError(f"K_tau = {gain} N must exceed the bound b_tau = {bound} N")
    return width * bound / math.sqrt(gain**2 - bound**2)


def robust_band_normal(bound: float, gain: float, width: float) -> float:
    r"""Largest ``|s_n|`` [N/s] at which ``K_n tanh(s_n / eps_n)`` (35) still balances ``Psi_n``.

    ``s = eps atanh(b / K)``, for ``K > b`` (Assumption 4).

    Args:
        bound: b_n >= |Psi_n| [N].
        gain: K_n [N].
        width: epsilon_n [N/s].

    Raises:
        ValueError: ``K <= b``.
    """
    if gain <= bound:
        raise ValueError(f"K_n = {gain} N must exceed the bound b_n = {bound} N")
    return width * math.atanh(bound / gain)


def settling_time(t: np.ndarray, error: np.ndarray, threshold: float, mask: np.ndarray) -> float:
    """First time [s] from which ``|error|`` stays below ``threshold`` on every masked sample.

    Args:
        t: sample times [s].
        error: the error at those times (any unit).
        threshold: in the error's unit.
        mask: the samples that count (e.g. outside a defect and the force ramps).

    Returns:
        The time of the first masked sample after the last masked violation (``t[mask][0]`` if
        there is none), or ``inf`` if the last masked sample violates it.
    """
    tm, em = t[mask], np.abs(error[mask])
    bad = np.nonzero(em >= threshold)[0]
    if bad.size == 0:
        return float(tm[0])
    if bad[-1] == tm.size - 1:
        return math.inf
    return float(tm[bad[-1] + 1])


PART_COLUMNS = tuple(
    f"{name}_{i}" for name in ("u_pd", "u_comp", "u_force", "u_robust") for i in (1, 2, 3)
)
"""The per-term columns of (17) that Fig. 10 shows (``u_force`` is ``-Lambda``: (e) the
friction compensation in the tangential directions, (f) the normal-force compensation)."""


def part_changes(
    columns: dict[str, np.ndarray], reference: dict[str, np.ndarray], span: tuple[float, float]
) -> dict[str, float]:
    """Largest change [N] of each term of (17) that a defect causes over ``span``.

    The change is measured against the same run on the nominal surface (same path, same
    estimates' history up to the defect), so that what the terms do anyway along the circle
    (the compensation follows the configuration) is not counted as the defect's effect.

    Args:
        columns: a run's time series (``t`` and :data:`PART_COLUMNS`).
        reference: the same scenario without the defect, sampled at the same times.
        span: [s] the crossing of the defect.

    Returns:
        Column name -> ``max |u(t) - u_reference(t)|`` over ``span`` [N].
    """
    t = columns["t"]
    if reference["t"].shape != t.shape or not np.array_equal(reference["t"], t):
        raise ValueError("the reference run must be sampled at the same times")
    inside = (t >= span[0]) & (t <= span[1])
    return {
        k: float(np.max(np.abs(columns[k][inside] - reference[k][inside]))) for k in PART_COLUMNS
    }
