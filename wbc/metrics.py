"""Scored metrics of a run, written to ``metrics.json`` (units in the key or documented)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from wbc.controller import TASK_COMMAND_PREFIX
from wbc.references import Circle

GROUPS = ("outcome", "tracking", "force", "limits", "solver", "timing")
"""The groups of :data:`METRIC_INFO`, in the order they are shown."""


@dataclass(frozen=True)
class MetricInfo:
    """What one metric of ``metrics.json`` is.

    Attributes:
        unit: its unit (``m``, ``N``, ``rad``, ``s``, ``us``...; ``-`` for a pure number, ``''``
            for a value that is not a quantity: a text, a flag, a list, a mapping).
        meaning: one line saying what it is.
        group: one of :data:`GROUPS`.
    """

    unit: str
    meaning: str
    group: str


METRIC_INFO: dict[str, MetricInfo] = {
    # outcome
    "scenario": MetricInfo("", "the scenario's name", "outcome"),
    "solver": MetricInfo("", "the solver that ran", "outcome"),
    "completed": MetricInfo("", "the run reached its end without a safety stop", "outcome"),
    "stop_reason": MetricInfo("", "the safety stop that ended the run early, if any", "outcome"),
    "degraded": MetricInfo(
        "", "the task whose error stayed beyond its tolerance at the end, if any", "outcome"
    ),
    "warnings": MetricInfo("", "what the run did that a reader must know", "outcome"),
    "duration_s": MetricInfo("s", "simulated time", "outcome"),
    # tracking
    "tracking_rms": MetricInfo(
        "m", "RMS of the tool's position error from metrics.tracking_start", "tracking"
    ),
    "tracking_rms_reason": MetricInfo("", "why tracking_rms has no value", "tracking"),
    "tracking_axes": MetricInfo("", "the position axes tracking_rms is taken over", "tracking"),
    "path_laps": MetricInfo("laps", "complete laps of the circle after its ramp", "tracking"),
    "path_spread_mm": MetricInfo(
        "mm", "thickness of the drawn path: largest per-phase std over the laps", "tracking"
    ),
    "path_obstacle_bins": MetricInfo("bins", "phase bins at the obstacle", "tracking"),
    "path_spread_obstacle_mm": MetricInfo(
        "mm", "mean per-phase std of the path at the obstacle", "tracking"
    ),
    "path_range_obstacle_mm": MetricInfo(
        "mm", "largest per-phase range of the path at the obstacle", "tracking"
    ),
    # force
    "contact_start_s": MetricInfo(
        "s", "end of the approach: the normal force reaches 90 % of its reference", "force"
    ),
    "force_rms": MetricInfo("N", "RMS of the normal force error from contact_start_s", "force"),
    "force_peak": MetricInfo("N", "largest true normal force", "force"),
    "contact_loss_s": MetricInfo("s", "time without normal force after contact_start_s", "force"),
    "lateral_force_max": MetricInfo("N", "largest |F_x| or |F_y| (true, tool frame)", "force"),
    "lateral_limit": MetricInfo("N", "the lateral force limit F_max", "force"),
    "limit_excess_max": MetricInfo("N", "how far the lateral force went above F_max", "force"),
    "time_over_limit_s": MetricInfo("s", "time with the lateral force above F_max", "force"),
    # limits: what the plant did (the recorded joints), then what the solver's rows said
    "joint_limit_excess_max_rad": MetricInfo(
        "rad", "largest distance of a recorded joint position beyond its limit", "limits"
    ),
    "joint_limit_excess_joint": MetricInfo("", "the joint of that largest excess", "limits"),
    "joint_limit_excess_t_s": MetricInfo("s", "when that largest excess was recorded", "limits"),
    "joint_limit_excess_ticks": MetricInfo(
        "ticks", "ticks with some joint beyond its position limit", "limits"
    ),
    "joint_velocity_excess_max_rad_s": MetricInfo(
        "rad/s", "largest recorded joint speed above its limit", "limits"
    ),
    "joint_velocity_excess_joint": MetricInfo("", "the joint of that largest excess", "limits"),
    "joint_velocity_excess_t_s": MetricInfo("s", "when that largest excess was recorded", "limits"),
    "joint_velocity_excess_ticks": MetricInfo(
        "ticks", "ticks with some joint faster than its limit", "limits"
    ),
    "joint_torque_excess_max_nm": MetricInfo(
        "N m", "largest commanded torque above its limit (the plant saturates it)", "limits"
    ),
    "joint_torque_excess_joint": MetricInfo("", "the joint of that largest excess", "limits"),
    "joint_torque_excess_t_s": MetricInfo("s", "when that largest excess was commanded", "limits"),
    "joint_torque_excess_ticks": MetricInfo(
        "ticks", "ticks with some commanded torque above its limit", "limits"
    ),
    "hard_violation_max": MetricInfo(
        "row units", "largest norm of the violation of the solver's hard rows", "limits"
    ),
    "relaxed_ticks": MetricInfo(
        "ticks", "ticks at which the solver relaxed rows that could not all hold", "limits"
    ),
    # solver
    "level<k>_residual_max": MetricInfo(
        "row units", "largest equality residual of level k (its tasks' row units)", "solver"
    ),
    "chattering": MetricInfo(
        "cmd/s", "total variation of the command per second, summed over joints", "solver"
    ),
    "chattering_task_<task>": MetricInfo(
        "row units/s", "total variation per second of the task's own rows", "solver"
    ),
    # timing
    "wall_s": MetricInfo("s", "wall time of the control loop", "timing"),
    "task_wall_s": MetricInfo(
        "s", "wall time of the run on its worker, set-up and writing included", "timing"
    ),
    **{
        f"{part}_us_{stat}": MetricInfo("us", f"{what} per tick, {label}", "timing")
        for part, what in (
            ("tick", "controller time"),
            ("snapshot", "time of the snapshot"),
            ("tasks", "time of the tasks"),
            ("solve", "time of the solve"),
        )
        for stat, label in (("median", "median"), ("p99", "99th percentile"))
    },
}
"""Every metric a run writes into ``metrics.json``, in display order (grouped by
:data:`GROUPS`): name -> :class:`MetricInfo`. A name with ``<k>`` or ``<task>`` stands for a
family (``level2_residual_max``, ``chattering_task_posture``)."""

_FAMILIES = {
    name: re.compile("^" + re.escape(name).replace("<k>", r"\d+").replace("<task>", ".+") + "$")
    for name in METRIC_INFO
    if "<" in name
}


def _declared(name: str) -> str | None:
    if name in METRIC_INFO:
        return name
    return next((key for key, rx in _FAMILIES.items() if rx.match(name)), None)


def metric_info(name: str) -> MetricInfo | None:
    """The declaration of a metric of ``metrics.json`` (its family's), or None if undeclared."""
    key = _declared(name)
    return None if key is None else METRIC_INFO[key]


def ordered_metrics(metrics: dict[str, Any]) -> list[tuple[str, Any, MetricInfo | None]]:
    """The metrics in display order, each with its declaration.

    Args:
        metrics: a run's metrics (``metrics.json``).

    Returns:
        ``(name, value, info)`` for every metric: the declared ones in the order of
        :data:`METRIC_INFO` (a family's members in their own order, at the family's place),
        the undeclared ones last in their own order with ``info`` None.
    """
    rank = {key: i for i, key in enumerate(METRIC_INFO)}
    known, unknown = [], []
    for pos, (name, value) in enumerate(metrics.items()):
        key = _declared(name)
        if key is None:
            unknown.append((name, value, None))
        else:
            known.append(((rank[key], pos), (name, value, METRIC_INFO[key])))
    known.sort(key=lambda item: item[0])
    return [entry for _, entry in known] + unknown


def percentile(x: np.ndarray, p: float) -> float:
    """Percentile of the finite values (NaN if none)."""
    x = x[np.isfinite(x)]
    return float(np.percentile(x, p)) if x.size else float("nan")


def tracking_rms(columns: dict[str, np.ndarray], axes: list[str], t_start: float) -> float:
    """RMS [m] of the position error norm over ``axes`` (subset of x y z) from ``t_start`` [s]."""
    t = columns["t"]
    sel = t >= t_start
    if not axes or not np.any(sel):
        return float("nan")
    err2 = sum((columns[f"tool_{a}"][sel] - columns[f"ref_{a}"][sel]) ** 2 for a in axes)
    return float(np.sqrt(np.mean(err2)))


def contact_start(columns: dict[str, np.ndarray], start: float | None) -> float | None:
    """The end of the approach [s].

    ``start`` if given, else the first time the true normal force reaches 90 % of its
    reference; None without a force reference or if it is never reached.
    """
    if start is not None:
        return start
    ref = columns.get("force_n_ref")
    if ref is None or not np.any(ref > 0):
        return None
    reached = np.flatnonzero((ref > 0) & (columns["force_n"] >= 0.9 * ref))
    return float(columns["t"][reached[0]]) if reached.size else None


def contact_metrics(
    columns: dict[str, np.ndarray], t_contact: float | None, f_max: float | None, dt: float
) -> dict[str, Any]:
    """Force-control metrics of a contact run.

    Returns:
        ``force_rms`` [N]: RMS of ``force_n - force_n_ref`` from ``t_contact``;
        ``force_peak`` [N]: largest true normal force of the run;
        ``contact_loss_s`` [s]: time without normal force after ``t_contact``;
        ``lateral_force_max`` [N]: largest ``|F_x|`` or ``|F_y|`` (true, tool frame);
        ``limit_excess_max`` [N]: how far that goes above ``f_max`` (0 if never);
        ``time_over_limit_s`` [s]: time with ``|F_x|`` or ``|F_y|`` above ``f_max``.
    """
    t = columns["t"]
    fn = columns["force_n"]
    out: dict[str, Any] = {"contact_start_s": t_contact, "force_peak": float(np.max(fn))}
    if t_contact is not None:
        sel = t >= t_contact
        err = fn[sel] - columns["force_n_ref"][sel]
        out["force_rms"] = float(np.sqrt(np.mean(err**2))) if err.size else None
        out["contact_loss_s"] = float(np.count_nonzero(fn[sel] <= 0.0) * dt)
    lateral = np.maximum(np.abs(columns["true_fx"]), np.abs(columns["true_fy"]))
    out["lateral_force_max"] = float(np.max(lateral))
    if f_max is not None:
        out["lateral_limit"] = f_max
        out["limit_excess_max"] = float(max(0.0, np.max(lateral) - f_max))
        out["time_over_limit_s"] = float(np.count_nonzero(lateral > f_max) * dt)
    return out


def sensor_fault_warnings(t: np.ndarray, flags: np.ndarray) -> list[str]:
    """What the simulator's sensor faults did to the wrench the controller read.

    Args:
        t: tick times [s].
        flags: the ``sensor_fault`` column (bits: 1 dropout, 2 stuck, 4 spike).

    Returns:
        One warning per kind of fault that occurred, with when and how often.
    """
    out = []
    bits = np.nan_to_num(flags).astype(int)
    for bit, what in ((1, "dropped out"), (2, "was stuck"), (4, "spiked")):
        hit = np.flatnonzero(bits & bit)
        if hit.size:
            out.append(
                f"sensor fault: the wrench reading {what} at {hit.size} ticks, from "
                f"t = {float(t[hit[0]]):.3f} s to t = {float(t[hit[-1]]):.3f} s"
            )
    return out


def chattering(columns: dict[str, np.ndarray], dt: float) -> float:
    """Total variation of the command per second, summed over joints.

    ``sum_k sum_j |u_j(k) - u_j(k-1)| / T`` with ``u`` the commanded joint accelerations
    [rad/s^2] (acceleration formulation) or torques [N m] (torque formulation), ``T`` the run
    time [s]: a smooth command scores low, a sign-switching one high.
    """
    j, total = 1, 0.0
    while f"cmd{j}" in columns:
        total += float(np.sum(np.abs(np.diff(columns[f"cmd{j}"]))))
        j += 1
    n = columns["t"].size
    return total / (n * dt) if n > 1 else float("nan")


def task_chattering(columns: dict[str, np.ndarray], dt: float) -> dict[str, float]:
    r"""Total variation per second of each task's own rows of the command.

    For task :math:`i` with rows :math:`A_i` (its rows as written at each tick),
    :math:`\sum_k \sum_r |(A_i x)_r(k) - (A_i x)_r(k-1)| / T`: the part of the command's
    switching that each task sees in its own space. For the acceleration formulation
    :math:`A_i x` is :math:`J q''` of a tracking task [m/s^2, rad/s^2], :math:`K J_n q''` of a
    sliding-mode force row [s m/s^2 = m/s, rad/s] (0 while an inequality row is inactive, so
    its switching on and off counts), :math:`q''` of the posture (whose value is then today's
    overall :func:`chattering`). Units: those of the task's rows, per second.

    Returns:
        task name -> index, from the ``taskcmd_<task>.<row>`` columns (empty without them).
    """
    n = columns["t"].size
    out: dict[str, float] = {}
    for name, col in columns.items():
        if not name.startswith(TASK_COMMAND_PREFIX):
            continue
        task = name[len(TASK_COMMAND_PREFIX) :].rpartition(".")[0]
        tv = float(np.nansum(np.abs(np.diff(col))))
        out[task] = out.get(task, 0.0) + tv
    if n < 2:
        return {k: float("nan") for k in out}
    return {k: v / (n * dt) for k, v in out.items()}


PATH_BINS = 72
"""Phase bins of a lap (5 degrees each) for :func:`path_spread`."""

OBSTACLE_FORCE_FRACTION = 0.25
"""A phase bin is *at the obstacle* when its mean lateral force reaches this fraction of
``F_max`` (5 N of 20 N): the obstacle pushes the tool there."""


def path_spread(
    columns: dict[str, np.ndarray],
    center_xy: np.ndarray,
    t_start: float,
    f_max: float | None,
    bins: int = PATH_BINS,
) -> dict[str, Any]:
    """How thick the band drawn by the tool's path over the laps of a circle is.

    The lap's phase is the angle of the reference about the circle's centre (so the speed ramp
    does not matter); it is cut into ``bins`` bins. In each bin, over every complete lap from
    ``t_start``, the tool's radial distance from the centre (the position across the path)
    gives a standard deviation and a range over all its samples (lap-to-lap scatter and
    zig-zag within a lap alike): the thickness of the drawn path (Solanes Fig. 4b).

    Args:
        columns: the time series (``tool_x``, ``tool_y``, ``ref_x``, ``ref_y``, ``true_fx``,
            ``true_fy``).
        center_xy: the circle's centre in world [m].
        t_start: laps count from here [s] (after the speed ramp).
        f_max: the lateral force limit [N]; the bins at the obstacle are those whose mean
            lateral force is at least :data:`OBSTACLE_FORCE_FRACTION` of it.
        bins: phase bins per lap.

    Returns:
        ``path_laps`` (complete laps), ``path_spread_mm`` (largest per-bin standard deviation
        over the lap [mm]), and with an obstacle ``path_spread_obstacle_mm`` (mean of the
        per-bin standard deviations at the obstacle [mm]), ``path_range_obstacle_mm`` (largest
        per-bin range there [mm]) and ``path_obstacle_bins``; None values when not measurable.
    """
    t = columns["t"]
    sel = t >= t_start
    out: dict[str, Any] = {"path_laps": 0, "path_spread_mm": None}
    if np.count_nonzero(sel) < 2:
        return out
    ang = np.unwrap(np.arctan2(columns["ref_y"][sel] - center_xy[1],
                               columns["ref_x"][sel] - center_xy[0]))  # fmt: skip
    turns = np.abs(ang - ang[0]) / (2.0 * np.pi)
    lap = np.floor(turns).astype(int)
    laps = int(lap[-1])  # the last one is incomplete
    out["path_laps"] = laps
    if laps < 1:
        return out
    done = lap < laps
    phase = np.minimum((turns[done] % 1.0 * bins).astype(int), bins - 1)
    radial = np.hypot(columns["tool_x"][sel][done] - center_xy[0],
                      columns["tool_y"][sel][done] - center_xy[1])  # fmt: skip
    lateral = np.maximum(np.abs(columns["true_fx"][sel][done]),
                         np.abs(columns["true_fy"][sel][done]))  # fmt: skip
    std, rng, force = np.full(bins, np.nan), np.full(bins, np.nan), np.zeros(bins)
    for b in range(bins):
        r = radial[phase == b]
        if r.size >= 2:
            std[b], rng[b] = np.std(r), np.ptp(r)
            force[b] = float(np.mean(lateral[phase == b]))
    out["path_spread_mm"] = 1e3 * float(np.nanmax(std))
    if f_max is not None:
        at = np.isfinite(std) & (force >= OBSTACLE_FORCE_FRACTION * f_max)
        out["path_obstacle_bins"] = int(np.count_nonzero(at))
        out["path_spread_obstacle_mm"] = 1e3 * float(np.mean(std[at])) if np.any(at) else None
        out["path_range_obstacle_mm"] = 1e3 * float(np.max(rng[at])) if np.any(at) else None
    return out


DEGRADED_FRACTION = 0.25
"""The last part of a run (a fraction of its ticks) over which lasting errors are judged."""

DEGRADED_MIN_TICKS = 5
"""Fewest ticks judged: a shorter run is too short to say that an error lasts."""


def degraded(
    columns: dict[str, np.ndarray], task_levels: dict[str, tuple[int, str]]
) -> dict[str, Any] | None:
    """The task whose error stays beyond its tolerance at the end of the run, or None.

    A judged task (one that declares :attr:`wbc.tasks.task.Task.error_tolerance`, e.g. a pose
    tracking task: 50 mm, 0.2 rad by default) writes ``error_ratio_<task>``, its largest row
    error over the row's tolerance. The run is *degraded* when the RMS of that ratio over the
    last :data:`DEGRADED_FRACTION` of the ticks (at least :data:`DEGRADED_MIN_TICKS`) is above
    1: the task has kept an error beyond what it may keep, in its own unit, instead of
    converging (contradictory tasks, an unreachable reference, a task starved by the levels
    above). The worst task (largest RMS ratio) is named with its level.

    Args:
        columns: the time series.
        task_levels: task name -> (level number from 1, level name) of the judged tasks.

    Returns:
        ``{"task", "level", "level_name", "error_ratio_rms", "tasks"}`` (``tasks``: every
        degraded task and its RMS ratio), or None when every judged task settled.
    """
    n = columns["t"].size
    k = max(DEGRADED_MIN_TICKS, int(np.ceil(DEGRADED_FRACTION * n)))
    if n < k:
        return None
    ratios = {}
    for task in task_levels:
        col = columns.get(f"error_ratio_{task}")
        if col is None:
            continue
        tail = col[n - k :]
        # a non-finite error (a diverged run) is degraded beyond measure
        rms = float(np.sqrt(np.mean(tail**2))) if np.all(np.isfinite(tail)) else float("inf")
        if rms > 1.0:
            ratios[task] = rms
    if not ratios:
        return None
    worst = max(ratios, key=ratios.get)
    level, level_name = task_levels[worst]
    return {
        "task": worst,
        "level": level,
        "level_name": level_name,
        "error_ratio_rms": ratios[worst] if np.isfinite(ratios[worst]) else None,
        "tasks": {t: (r if np.isfinite(r) else None) for t, r in ratios.items()},
    }


def compute(record) -> dict[str, Any]:
    """All metrics of a run (a :class:`wbc.runner.RunRecord`).

    Keys: ``tracking_rms`` [m], ``tick_us_median``/``tick_us_p99`` [us] (and the split into
    snapshot, tasks, solve), ``duration_s`` [s] simulated, ``wall_s`` [s], ``completed``,
    ``stop_reason``, ``level_residual_max`` per level, ``hard_violation_max``, ``degraded``
    (:func:`degraded`), ``warnings`` (hard limits violated, relaxed rows, degraded, sensor
    faults),
    ``chattering`` (:func:`chattering`), ``chattering_task_<task>`` per task of the stack
    (:func:`task_chattering`, in the task's row units per second), with contact
    :func:`contact_metrics` and, on a circular path, :func:`path_spread`.
    """
    spec = record.scenario.spec
    columns = record.columns
    t = columns.get("t", np.zeros(0))
    n = t.size
    dt = 1.0 / spec.controller.rate_hz
    axes = list(record.tracking_axes)
    out: dict[str, Any] = {
        "scenario": spec.name,
        "solver": record.solver,
        "completed": record.stop is None,
        "stop_reason": record.stop_reason,
        "duration_s": float(n * dt),
        "wall_s": float(record.wall_s),
        "tracking_rms": tracking_rms(columns, axes, spec.metrics.tracking_start) if n else None,
        "tracking_axes": axes,
    }
    if n:
        for k in ("tick", "snapshot", "tasks", "solve"):
            c = columns[f"{k}_us"]
            out[f"{k}_us_median"] = percentile(c, 50)
            out[f"{k}_us_p99"] = percentile(c, 99)
        k = 1
        while f"res_eq_{k}" in columns:
            out[f"level{k}_residual_max"] = float(np.nanmax(columns[f"res_eq_{k}"]))
            k += 1
        out["hard_violation_max"] = float(np.nanmax(columns["hard_violation"]))
        warnings = []
        if record.hard_limits_enforced is False and out["hard_violation_max"] > 1e-6:
            k = int(np.nanargmax(columns["hard_violation"]))
            warnings.append(
                f"the {record.solver} solver cannot enforce the hard limits (joint, torque): "
                f"they were violated by up to {out['hard_violation_max']:.3g} (task units) at "
                f"t = {float(t[k]):.3f} s"
            )
        relaxed = columns.get("solver_relaxed")
        if relaxed is not None and np.nansum(relaxed) > 0:
            k = int(np.flatnonzero(relaxed > 0)[0])
            out["relaxed_ticks"] = int(np.nansum(relaxed))
            warnings.append(
                f"the solver relaxed rows that could not all hold at {out['relaxed_ticks']} "
                f"ticks, first at t = {float(t[k]):.3f} s (on_infeasible: relax)"
            )
        out["degraded"] = degraded(columns, record.task_levels)
        if out["degraded"] is not None:
            d = out["degraded"]
            ratio = d["error_ratio_rms"]
            warnings.append(
                f"degraded: task {d['task']!r} (level {d['level']} {d['level_name']!r}) kept "
                + ("a non-finite error" if ratio is None else f"{ratio:.3g} times its tolerance")
                + f" (RMS over the last {DEGRADED_FRACTION:.0%} of the run)"
            )
        faults = columns.get("sensor_fault")
        if faults is not None:
            warnings += sensor_fault_warnings(t, faults)
        out["warnings"] = warnings
        out["chattering"] = chattering(columns, dt)
        for task, value in task_chattering(columns, dt).items():
            out[f"chattering_task_{task}"] = value
        if spec.plant.surface is not None:
            f_max = spec.metrics.lateral_limit
            if f_max is None:
                f_max = record.lateral_limit
            t_contact = contact_start(columns, spec.metrics.contact_start)
            out.update(contact_metrics(columns, t_contact, f_max, dt))
            if isinstance(record.path, Circle):
                path = record.path
                start = path.start_time + path.ramp_time
                out.update(path_spread(columns, path.center[:2], start, f_max))
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in out.items()}
