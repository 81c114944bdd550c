r"""What "the forces switch around the reference" and "with a similar magnitude" measure.

Solanes et al. (2018) describe the contact forces of both laws in words (7.2: "in both cases the
forces are switching with a similar magnitude around the reference values", Fig. 10a-b; 7.3:
the CAC's forces "are not properly switching around the reference values", Fig. 11a; 7.5: a
continuous law with large gains and noise "present a similar switching behavior"). The studies
:mod:`.switching_laws`, :mod:`.lifted_target` and :mod:`.cac_large_gains` read those words as
numbers of the normal-force error :math:`e = F_n - F_{n,ref}` [N] over a window, and the same
of the torques :math:`F_\alpha`, :math:`F_\beta` about the tool's x and y axes (the lines
Fig. 10 and 11 name; their reference is zero), :func:`contact_switching`:

- **magnitude**: its RMS about the reference and the 99th percentile of :math:`|e|`; two laws
  switch "with a similar magnitude" when their RMS are within :data:`SIMILAR_FACTOR` of each
  other (:func:`similar_magnitude`);
- **switching around the reference**: :math:`e` changes sign at least :data:`MIN_CROSSINGS_HZ`
  times a second and spends between :data:`BALANCE` of the ticks on each side of the
  reference (:func:`switches_around_reference`); the mean offset says by how much a law that
  does not switch around it sits beside it;
- **how it switches**: the crossings per second, the mean run of one sign [ticks] (1 tick: a
  change every sample, the sliding mode's ideal :math:`(2 T_s)^{-1}` = 25 Hz), the dominant
  frequency of :math:`e` and the share of its variance above :data:`SWITCHING_BAND_HZ`.
"""

from __future__ import annotations

import numpy as np

from wbc.papers.solanes2018.gains import sign_runs

SIMILAR_FACTOR = 2.0
"""[-] Two RMS values within this factor of each other are "a similar magnitude"."""

MIN_CROSSINGS_HZ = 1.0
"""[1/s] Fewer sign changes of ``F - F_ref`` a second than this is not switching."""

BALANCE = (0.3, 0.7)
"""[-] Share of the ticks above the reference of a force that switches around it."""

SWITCHING_BAND_HZ = 5.0
"""[Hz] Variance above this frequency is the switching's (the kinematic loops are below 1.1 Hz,
:mod:`.bandwidths`; the sliding mode switches at up to 25 Hz)."""


def force_error(columns: dict) -> np.ndarray:
    """``F_n - F_n,ref`` [N] per tick, the true normal force (no sensor noise in it)."""
    return np.asarray(columns["force_n"], float) - np.asarray(columns["force_n_ref"], float)


def switching_stats(t: np.ndarray, x: np.ndarray, start: float, end: float = np.inf) -> dict:
    """Magnitude and switching of a signal about zero over ``[start, end)`` [s].

    Args:
        t: times [s], uniformly sampled.
        x: the signal (a force error [N] or a torque [N m]) per tick.
        start: the window's first time [s].
        end: the window's end [s] (excluded).

    Returns:
        ``mean`` (offset), ``rms`` (about zero), ``p99_abs``, ``peak_abs`` [unit of x];
        ``share_above`` [-]; ``crossings_hz`` [1/s]; ``mean_run_ticks``; ``dominant_hz``;
        ``share_above_band`` (variance above :data:`SWITCHING_BAND_HZ`) [-].
    """
    t = np.asarray(t, float)
    sel = (t >= start) & (t < end)
    x = np.asarray(x, float)[sel]
    if x.size < 4:
        raise ValueError(f"window [{start:g}, {end:g}) s holds {x.size} samples, 4 needed")
    dt = float(np.median(np.diff(t[sel])))
    s = np.sign(x)
    nonzero = s[s != 0.0]
    crossings = int(np.count_nonzero(nonzero[1:] != nonzero[:-1]))
    power = np.abs(np.fft.rfft(x - x.mean())) ** 2
    freqs = np.fft.rfftfreq(x.size, dt)
    total = float(power[1:].sum())
    runs = sign_runs(x)
    return {
        "mean": float(x.mean()),
        "rms": float(np.sqrt(np.mean(x * x))),
        "p99_abs": float(np.percentile(np.abs(x), 99)),
        "peak_abs": float(np.max(np.abs(x))),
        "share_above": float(np.mean(x > 0.0)),
        "crossings_hz": crossings / (x.size * dt),
        "mean_run_ticks": float(runs.mean()) if runs.size else float("nan"),
        "dominant_hz": float(freqs[1 + int(np.argmax(power[1:]))]) if total > 0 else 0.0,
        "share_above_band": float(power[freqs > SWITCHING_BAND_HZ].sum() / total)
        if total > 0
        else 0.0,
    }


def switches_around_reference(stats: dict) -> bool:
    """Whether :func:`switching_stats` of ``F - F_ref`` shows a force switching around it."""
    lo, hi = BALANCE
    return stats["crossings_hz"] >= MIN_CROSSINGS_HZ and lo <= stats["share_above"] <= hi


def similar_magnitude(a: dict, b: dict, factor: float = SIMILAR_FACTOR) -> bool:
    """Whether two :func:`switching_stats` have RMS values within ``factor`` of each other."""
    small, large = sorted((a["rms"], b["rms"]))
    return bool(small > 0 and large / small <= factor)


def contact_switching(columns: dict, start: float, end: float = np.inf) -> dict:
    """:func:`switching_stats` of ``F_n - F_ref`` [N] and of the torques about the tool's x, y axes.

    The torques ``F_alpha``, ``F_beta`` [N mm] (true wrench) are the lines Fig. 10 and 11 name;
    their reference is zero (eq. 29-30). Each with :func:`switches_around_reference`.
    """
    t = columns["t"]
    signals = {
        "force_error_N": force_error(columns),
        "torque_alpha_Nmm": 1e3 * np.asarray(columns["true_tx"], float),
        "torque_beta_Nmm": 1e3 * np.asarray(columns["true_ty"], float),
    }
    out = {}
    for name, x in signals.items():
        stats = switching_stats(t, x, start, end)
        out[name] = {**rounded(stats), "switches": switches_around_reference(stats)}
    return out


def rounded(stats: dict, digits: int = 3) -> dict:
    """``stats`` with its floats rounded for a study's numbers."""
    return {k: round(v, digits) if isinstance(v, float) else v for k, v in stats.items()}
