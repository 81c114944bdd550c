r"""Solanes et al. (2018) Section 7 and 4.6.3 claims as measures of a run's time series.

The fidelity studies (:mod:`wbc.papers.solanes2018.studies.fidelity`) and their shortened tests
(``tests/test_solanes2018_fidelity.py``) score each run with these functions:

- 7.4, "stable": :func:`keeps_contact_and_limits`: no safety stop, no tick without contact
  force once the tool has settled on the target, ``|F_x|, |F_y|`` within ``F_max``;
- 7.2, tracking: :func:`tracking_rms` of x, y against the path;
- 7.3 and Fig. 12, re-orientation: :func:`misalignment` of the tool's face against the target
  and :func:`realign_time` after each turn of the target;
- 4.6.3, the filter: :func:`filter_gain` of the sensor's first-order low-pass at the
  sliding-mode frequency ``1 / (2 T_s)``, and :func:`force_band` of the run;
- 7.5, the torque peaks against the face's contact: :func:`face_rotational_stiffness`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from wbc.model import rpy

__all__ = [
    "face_rotational_stiffness",
    "filter_gain",
    "force_band",
    "keeps_contact_and_limits",
    "misalignment",
    "realign_time",
    "tracking_rms",
    "window",
]


def window(columns: Mapping[str, np.ndarray], start: float, end: float = math.inf) -> np.ndarray:
    """Mask of the ticks with ``start <= t <= end`` [s]."""
    t = columns["t"]
    return (t >= start) & (t <= end)


def keeps_contact_and_limits(
    columns: Mapping[str, np.ndarray],
    stop_reason: str | None,
    settled_from: float,
    f_max: float,
) -> dict:
    """Whether a run kept contact and the lateral limits (the "stable" of 7.4).

    Args:
        columns: the run's time series.
        stop_reason: its safety stop (None: completed).
        settled_from: time from which the tool rests on the target [s] (the approach's bounce
            before it is not a loss of contact).
        f_max: the lateral limit ``F_x,max = F_y,max`` [N].

    Returns:
        ``ok`` (bool), ``completed``, ``contact_loss_s`` [s] (ticks without normal force after
        ``settled_from``, times T_s), ``lateral_max_N`` [N] (true, tool frame, whole run),
        ``force_band_N`` [N] (largest ``|F_n - F_n,ref|`` after ``settled_from``).
    """
    t = columns["t"]
    completed = stop_reason is None
    sel = window(columns, settled_from)
    period = float(t[1] - t[0]) if t.size > 1 else 0.0
    loss = float(np.count_nonzero(columns["force_n"][sel] <= 0.0) * period)
    lateral = float(np.max(np.maximum(np.abs(columns["true_fx"]), np.abs(columns["true_fy"]))))
    band = force_band(columns, settled_from) if np.any(sel) else math.inf
    ok = completed and loss == 0.0 and lateral <= f_max and bool(t.size and t[-1] > settled_from)
    return {
        "ok": bool(ok),
        "completed": completed,
        "contact_loss_s": loss,
        "lateral_max_N": lateral,
        "force_band_N": band,
    }


def force_band(columns: Mapping[str, np.ndarray], start: float, end: float = math.inf) -> float:
    """Largest ``|F_n - F_n,ref|`` [N] (true normal force) over ``[start, end]`` [s]."""
    sel = window(columns, start, end)
    return float(np.max(np.abs(columns["force_n"][sel] - columns["force_n_ref"][sel])))


def tracking_rms(columns: Mapping[str, np.ndarray], start: float, end: float = math.inf) -> float:
    """RMS [m] of the x, y distance between the tool and the path reference over a window."""
    sel = window(columns, start, end)
    e = np.hypot(
        columns["tool_x"][sel] - columns["ref_x"][sel],
        columns["tool_y"][sel] - columns["ref_y"][sel],
    )
    return float(np.sqrt(np.mean(e**2)))


def misalignment(columns: Mapping[str, np.ndarray], surface) -> np.ndarray:
    """Angle [rad] between the tool's z axis and the target's inward normal, per tick.

    Args:
        columns: the run's time series (``tool_roll``, ``tool_pitch``, ``tool_yaw``, eq. 4).
        surface: the run's :class:`wbc.sim.surface.Surface` (its pose over time).
    """
    out = np.empty(columns["t"].size)
    for k, t in enumerate(columns["t"]):
        angles = np.array(
            [columns["tool_roll"][k], columns["tool_pitch"][k], columns["tool_yaw"][k]]
        )
        z_tool = rpy.rotation_from_rpy(angles)[:, 2]
        normal = surface.state(float(t))[0][:, 2]
        out[k] = math.acos(float(np.clip(-z_tool @ normal, -1.0, 1.0)))
    return out


def realign_time(
    t: np.ndarray, angle: np.ndarray, turn_end: float, threshold: float, until: float
) -> float:
    """Time [s] after ``turn_end`` from which ``angle`` stays below ``threshold`` until ``until``.

    Returns:
        ``inf`` if it is not below the threshold at ``until``.
    """
    sel = (t >= turn_end) & (t <= until)
    ts, above = t[sel], angle[sel] >= threshold
    if not ts.size or above[-1]:
        return math.inf
    idx = np.flatnonzero(above)
    return 0.0 if not idx.size else float(ts[idx[-1] + 1] - turn_end)


def filter_gain(cutoff_hz: float, frequency_hz: float) -> float:
    """``|H(j 2 pi f)| = 1 / sqrt(1 + (f / f_c)^2)`` [-] of a first-order low-pass."""
    return 1.0 / math.sqrt(1.0 + (frequency_hz / cutoff_hz) ** 2)


def face_rotational_stiffness(tool, k_face: float) -> tuple[float, float]:
    r"""Stiffness [N m/rad] of a flat face against small tilts about the tool's x and y axes.

    Each face point ``i`` at ``(x_i, y_i)`` presses through ``k_face w_i``; a tilt ``theta``
    about x changes its penetration by ``-y_i theta`` (about y: ``x_i theta``), so the torque is
    ``k_face sum_i w_i y_i^2 theta`` (``sum_i w_i x_i^2`` about y): :math:`k a^2 / 12` for a
    square face of side ``a``. ``k_face`` is ``K_e`` on a Winkler surface and the local
    stiffness ``k_l`` on a sheet (:mod:`wbc.sim.sheet`), whose deflection a tilt about the
    face's centre leaves unchanged.

    Args:
        tool: a :class:`~wbc.model.tool_shape.ToolGeometry` (its face points and weights).
        k_face: stiffness per unit weight of the face points [N/m].

    Returns:
        ``(k_alpha, k_beta)`` about the tool's x and y axes [N m/rad].
    """
    pts, w = tool.face_points_in_tool, tool.face_weights
    return (
        k_face * float(np.dot(w, pts[:, 1] * pts[:, 1])),
        k_face * float(np.dot(w, pts[:, 0] * pts[:, 0])),
    )
