r"""Solanes et al. (2018) sliding-mode gain claims (6.3, 6.4, 6.5, 7.5) as numbers read from runs.

The measures below read a run's time series (the columns of :mod:`wbc.control.controller`, the force
tasks and the adaptive laws of :mod:`wbc.control.updaters.switching_gain`); the shortened tests
(``tests/test_solanes2018_gains.py``) and the pack's studies
(:mod:`wbc.papers.solanes2018.studies.gains`) hold the runs against the paper's statements:

- 3.6.1, eq. (21): the equality gain's drift from the sign runs of its sliding variable, neutral
  at a mean run of 2 ticks: :func:`sign_runs`, :func:`eq21_pairs`, :func:`eq21_gain_change`;
- 6.3: the inequality gain :math:`u_x^+ = \overline W_{in,x} u^+` started from 0.165, 0.225
  and 0.069 converges to one value (about 0.138 m/s^2): :func:`lap_means`,
  :func:`relative_spread`, :func:`convergence_lap`, :func:`laps_to_converge`, and under the
  one-sample delay the law's count per violation: :func:`violation_lengths`,
  :func:`eq22_net_steps`;
- 6.4: the adaptive gain (ASG) keeps :math:`|F_x| \le 20` N where a fixed one (FSG) breaks it,
  and is smoother: :func:`limit_excess`, the per-task chattering and the path spread of
  :mod:`wbc.runs.metrics`, :func:`largest_pitch_at_obstacle`;
- 6.5: limits held, tracking restored after each obstacle, which gains move most:
  :func:`obstacle_phases`, :func:`recovery_times`, :func:`gain_ranges`;
- 7.5: the force and torque peaks of the constraint functions with and without sensor noise:
  :func:`constraint_peaks`.
"""

from __future__ import annotations

import numpy as np

PUSH_FORCE = 5.0
"""[N] The obstacle pushes the tool when the true lateral force is above this (a quarter of
F_max = 20 N; the tool's friction on the target is mu F_n = 0.3 N)."""


def lap_means(t: np.ndarray, x: np.ndarray, t0: float, period: float) -> np.ndarray:
    """Mean of ``x`` over each complete lap ``[t0 + k P, t0 + (k + 1) P)`` [unit of x]."""
    n = int(np.floor((t[-1] - t0) / period))
    out = np.full(n, np.nan)
    for k in range(n):
        w = (t >= t0 + k * period) & (t < t0 + (k + 1) * period)
        if np.any(w):
            out[k] = float(np.mean(x[w]))
    return out


def relative_spread(values: np.ndarray) -> float:
    """``(max - min) / mean`` of the values [-] (the paper's "converge to one value")."""
    v = np.asarray(values, float)
    return float((np.max(v) - np.min(v)) / np.mean(v))


def convergence_lap(per_lap: np.ndarray, tolerance: float) -> int | None:
    """First lap from which the runs' lap means stay within ``tolerance`` of their mean.

    Args:
        per_lap: (runs, laps) lap means of the gain of each run.
        tolerance: largest :func:`relative_spread` [-] (the claim's 15 %: 0.15).

    Returns:
        The lap index (from 0), or None if the spread is above the tolerance at the last lap.
    """
    spread = (per_lap.max(axis=0) - per_lap.min(axis=0)) / per_lap.mean(axis=0)
    inside = spread <= tolerance
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return int(outside[-1] + 1) if outside.size else 0


def laps_to_converge(
    per_lap: np.ndarray, tolerance: float, fit_laps: int, max_laps: int = 100_000
) -> tuple[int | None, float]:
    """Laps from the start until the runs' gains are within ``tolerance`` at their measured rates.

    Each run's rate is the slope of a straight line through its last ``fit_laps`` lap means
    [unit per lap]. The run with the smallest ``|rate|`` has settled; the others are taken to move
    at their rates towards its last value and to stop there (the law keeps a gain where its
    violations are, on average, neutral). The answer is the first lap at which the
    :func:`relative_spread` of the gains so extrapolated is within ``tolerance``.

    Args:
        per_lap: (runs, laps) lap means of the gain of each run (over the laps all completed).
        tolerance: largest relative spread [-] (the claim's 15 %: 0.15).
        fit_laps: how many of the last laps give each run's rate.
        max_laps: the longest horizon searched [laps].

    Returns:
        ``(laps, settled value)``: the lap count from the first lap (None if a run moves away
        from the settled value, or the spread stays above ``tolerance`` up to ``max_laps``) and
        the settled run's last value [unit of the gain].
    """
    n_runs, n = per_lap.shape
    fit = min(fit_laps, n)
    if fit < 2:
        raise ValueError(f"laps_to_converge needs two laps to fit a rate, got {n}")
    lap = np.arange(n - fit, n, dtype=float)
    rates = np.array([np.polyfit(lap, per_lap[i, n - fit :], 1)[0] for i in range(n_runs)])
    last = per_lap[:, -1]
    settled = float(last[np.argmin(np.abs(rates))])
    gap = last - settled  # [unit] each run's distance to the settled value
    if np.any(gap * rates > 0.0):  # a run moving away from it
        return None, settled
    ahead = np.arange(0, max_laps - n + 1, dtype=float)
    left = np.maximum(np.abs(gap)[:, None] - np.abs(rates)[:, None] * ahead[None, :], 0.0)
    values = settled + np.sign(gap)[:, None] * left
    spread = (values.max(axis=0) - values.min(axis=0)) / values.mean(axis=0)
    inside = np.flatnonzero(spread <= tolerance)
    return (int(n + ahead[inside[0]]) if inside.size else None), settled


def violation_lengths(phi: np.ndarray) -> np.ndarray:
    """Lengths [ticks] of the runs of consecutive violated ticks (``phi > 0``) of a constraint."""
    return sign_runs(np.where(np.asarray(phi) > 0.0, 1.0, 0.0))


def eq22_net_steps(lengths: np.ndarray, relaxation: int) -> int:
    r"""Net steps of eq. (22) over violations of the given lengths [ticks], relaxation ``r``.

    A violation of :math:`L` samples raises the gain at each of its samples after the first ``r``
    (:math:`\max(0, L - r)` steps) and lowers it once when it ends: :math:`\max(0, L - r) - 1`
    net steps, so the gain falls while its violations are mostly shorter than :math:`r + 1`
    samples (``r = 1``, the law as written: neutral at 2, the length a one-sample delay gives a
    short violation).
    """
    lengths = np.asarray(lengths, dtype=int)
    return int(np.sum(np.maximum(0, lengths - relaxation) - 1))


def limit_excess(cols: dict, f_max: float, t_from: float = 0.0) -> dict:
    """How far and how long the true lateral force went beyond ``f_max`` [N], from ``t_from``.

    Returns:
        ``lateral_max_N`` (largest ``|F_x|`` or ``|F_y|``), ``excess_N`` (how far above),
        ``time_over_s`` (at the controller's rate).
    """
    t = cols["t"]
    w = t >= t_from
    lateral = np.maximum(np.abs(cols["true_fx"][w]), np.abs(cols["true_fy"][w]))
    dt = float(np.median(np.diff(t)))
    return {
        "lateral_max_N": float(np.max(lateral)),
        "excess_N": float(max(0.0, np.max(lateral) - f_max)),
        "time_over_s": float(np.count_nonzero(lateral > f_max) * dt),
    }


def largest_pitch_at_obstacle(cols: dict) -> float:
    """Largest ``|tool pitch|`` [rad] while the obstacle pushes the tool (Fig. 4a's beta)."""
    pushing = np.maximum(np.abs(cols["true_fx"]), np.abs(cols["true_fy"])) > PUSH_FORCE
    return float(np.max(np.abs(cols["tool_pitch"][pushing]))) if np.any(pushing) else 0.0


def obstacle_phases(cols: dict, min_gap: float = 1.0) -> list[tuple[float, float]]:
    """Intervals [s] during which an obstacle pushes the tool (lateral force > PUSH_FORCE).

    Pushes less than ``min_gap`` [s] apart are one phase (the sliding mode lets go and comes
    back at the boundary).
    """
    t = cols["t"]
    on = np.maximum(np.abs(cols["true_fx"]), np.abs(cols["true_fy"])) > PUSH_FORCE
    idx = np.flatnonzero(on)
    if idx.size == 0:
        return []
    phases = []
    start = prev = idx[0]
    for i in idx[1:]:
        if t[i] - t[prev] > min_gap:
            phases.append((float(t[start]), float(t[prev])))
            start = i
        prev = i
    phases.append((float(t[start]), float(t[prev])))
    return phases


def tracking_error(cols: dict) -> np.ndarray:
    """Tool position error in the surface plane, ``|p_xy - p_ref,xy|`` [m], per tick."""
    return np.hypot(cols["tool_x"] - cols["ref_x"], cols["tool_y"] - cols["ref_y"])


def recovery_times(
    cols: dict, phases: list[tuple[float, float]], tolerance: float, horizon: float
) -> list[float | None]:
    """Time [s] after each obstacle phase until the tracking error is back within ``tolerance``.

    Args:
        cols: the time series.
        phases: :func:`obstacle_phases`.
        tolerance: tracking error [m] counted as restored.
        horizon: longest wait [s] (also bounded by the next phase and the run's end).

    Returns:
        Per phase, the time from its end to the first tick within tolerance, or None if the
        error stays beyond it until the horizon.
    """
    t = cols["t"]
    e = tracking_error(cols)
    out: list[float | None] = []
    for k, (_, end) in enumerate(phases):
        stop = end + horizon
        if k + 1 < len(phases):
            stop = min(stop, phases[k + 1][0])
        w = np.flatnonzero((t >= end) & (t <= stop) & (e <= tolerance))
        out.append(float(t[w[0]] - end) if w.size else None)
    return out


def gain_ranges(cols: dict, names: tuple[str, ...], t_from: float = 0.0) -> dict:
    """How much each gain column moved: "which gains move most" (6.5).

    Returns:
        Per column: its initial value, its range (max - min) after ``t_from`` [its unit] and
        that range relative to the initial value [-].
    """
    w = cols["t"] >= t_from
    out = {}
    for n in names:
        g = cols[n]
        rng = float(np.max(g[w]) - np.min(g[w]))
        out[n] = {"initial": float(g[0]), "range": rng, "relative_range": rng / float(g[0])}
    return out


def constraint_peaks(cols: dict, f_ref: float, t_from: float) -> dict:
    """Largest values of the equality constraint functions from ``t_from`` (7.5, Fig. 5).

    ``sigma_eq,z = F_z - F_z,ref`` [N] and ``sigma_eq,alpha``, ``sigma_eq,beta`` (the torques
    about the tool's x and y axes) [N mm], on the *true* wrench (the measured one carries the
    sensor noise).
    """
    w = cols["t"] >= t_from
    return {
        "sigma_z_peak_N": float(np.max(np.abs(cols["true_fz"][w] - f_ref))),
        "torque_alpha_peak_Nmm": 1e3 * float(np.max(np.abs(cols["true_tx"][w]))),
        "torque_beta_peak_Nmm": 1e3 * float(np.max(np.abs(cols["true_ty"][w]))),
        "torque_p99_Nmm": 1e3
        * float(
            np.percentile(np.maximum(np.abs(cols["true_tx"][w]), np.abs(cols["true_ty"][w])), 99)
        ),
    }


def sign_runs(x: np.ndarray) -> np.ndarray:
    """Lengths [ticks] of the maximal runs of one sign in ``x`` (zeros end a run and count none)."""
    s = np.sign(np.asarray(x, dtype=float))
    lengths, run, last = [], 0, 0.0
    for v in s:
        if v != 0.0 and v == last:
            run += 1
        else:
            if run:
                lengths.append(run)
            run = 1 if v != 0.0 else 0
        last = v
    if run:
        lengths.append(run)
    return np.asarray(lengths, dtype=int)


def eq21_pairs(phi: np.ndarray) -> tuple[int, int]:
    r"""Consecutive pairs of eq. (21): ``(same, changed)``.

    The ticks where :math:`\mathrm{sign}(\phi_k)\,\mathrm{sign}(\phi_{k-1})` is +1 and -1.
    """
    s = np.sign(np.asarray(phi, dtype=float))
    prod = s[1:] * s[:-1]
    return int(np.sum(prod > 0)), int(np.sum(prod < 0))


def eq21_gain_change(phi: np.ndarray, step: float) -> float:
    r"""The change of the gain that eq. (21) makes over ``phi``: ``step (same - changed)``.

    With relaxation 1 the gain moves up one step at every pair of one sign and down one at every
    change, so over ``N`` ticks in ``R`` runs it moves by ``step (N - 2 R)`` (away from zero):
    the law is neutral at a mean run length ``N / R`` of 2 ticks, raises the gain above it and
    lowers it below (:func:`eq21_neutral_run_length`).
    """
    same, changed = eq21_pairs(phi)
    return step * (same - changed)


def eq21_neutral_run_length() -> float:
    """The mean sign-run length [ticks] at which eq. (21) keeps its gain: (L - 1) - 1 = 0."""
    return 2.0
