"""Scored metrics of a run, written to ``metrics.json``: each declared in :data:`METRIC_INFO`."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from wbc.control.controller import TASK_COMMAND_PREFIX
from wbc.control.references import Circle
from wbc.core.errors import WbcError
from wbc.runs.metric_registry import METRICS, MetricInfo


@dataclass(frozen=True)
class _Kind:
    """One kind of joint limit checked on the recorded joints (:func:`joint_limit_checks`)."""

    key: str  # metric prefix
    unit_key: str  # the unit as written in the key of the largest excess
    unit: str
    what: str  # what went past, as in a sentence


_POSITION = _Kind("joint_limit_excess", "rad", "rad", "position")
_VELOCITY = _Kind("joint_velocity_excess", "rad_s", "rad/s", "speed")
_ACCELERATION = _Kind("joint_acceleration_excess", "rad_s2", "rad/s^2", "commanded acceleration")
_TORQUE = _Kind("joint_torque_excess", "nm", "N m", "commanded torque")


def _limit_info(kind: _Kind) -> dict[str, MetricInfo]:
    """The four metrics of one kind of joint limit."""
    return {
        f"{kind.key}_max_{kind.unit_key}": MetricInfo(
            kind.unit,
            f"largest excess of a joint's {kind.what} over its limit (0 within)",
            "limits",
        ),
        f"{kind.key}_joint": MetricInfo(
            "", f"the joint of the largest {kind.what} excess", "limits"
        ),
        f"{kind.key}_t_s": MetricInfo(
            "s", f"when the largest {kind.what} excess was recorded", "limits"
        ),
        f"{kind.key}_ticks": MetricInfo(
            "ticks", f"ticks with some joint's {kind.what} beyond its limit", "limits"
        ),
    }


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
    "force_rms_reason": MetricInfo("", "why force_rms has no value", "force"),
    "force_peak": MetricInfo("N", "largest true normal force", "force"),
    "contact_loss_s": MetricInfo("s", "time without normal force after contact_start_s", "force"),
    "lateral_force_max": MetricInfo("N", "largest |F_x| or |F_y| (true, tool frame)", "force"),
    "lateral_limit": MetricInfo("N", "the lateral force limit F_max", "force"),
    "limit_excess_max": MetricInfo("N", "how far the lateral force went above F_max", "force"),
    "time_over_limit_s": MetricInfo("s", "time with the lateral force above F_max", "force"),
    # limits: what the plant did (the recorded joints), what was commanded, the solver's rows
    **_limit_info(_POSITION),
    **_limit_info(_VELOCITY),
    **_limit_info(_ACCELERATION),
    **_limit_info(_TORQUE),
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
    """The declaration of a metric of ``metrics.json`` (its family's, a pack's), or None."""
    key = _declared(name)
    if key is not None:
        return METRIC_INFO[key]
    for _, source in METRICS.items():
        if name in source.info:
            return source.info[name]
    return None


def pack_metrics(columns: dict[str, np.ndarray], spec: Any) -> dict[str, Any]:
    """The values of every registered :class:`~wbc.runs.metric_registry.MetricSource`.

    Raises:
        WbcError: a source returned a metric it does not declare.
    """
    out: dict[str, Any] = {}
    for name, source in METRICS.items():
        values = source.compute(columns, spec)
        undeclared = sorted(set(values) - set(source.info))
        if undeclared:
            raise WbcError(f"metric source {name!r} returned undeclared metrics {undeclared}")
        out.update(values)
    return out


def add_pack_columns(record) -> None:
    """Add to a finished run's time series the columns every registered source derives.

    Called after the loop and before :func:`compute` (so the sources' metrics may read them); the
    loop's own columns are left as they are. Each column gets its declared unit and meaning.

    Raises:
        WbcError: a source returned a column it does not declare, one the run already has, or
            one that is not one value per tick.
    """
    columns = record.columns
    n = len(columns.get("t", ()))
    for name, source in METRICS.items():
        if source.derive is None:
            continue
        declared = {c.name: c for c in source.columns}
        derived = source.derive(record)
        undeclared = sorted(set(derived) - set(declared))
        if undeclared:
            raise WbcError(f"metric source {name!r} derived undeclared columns {undeclared}")
        taken = sorted(set(derived) & set(columns))
        if taken:
            raise WbcError(f"metric source {name!r} derived columns the run has: {taken}")
        for key, values in derived.items():
            values = np.asarray(values, dtype=float)
            if values.shape != (n,):
                raise WbcError(
                    f"metric source {name!r} derived column {key!r} of shape {values.shape}, "
                    f"not one value per tick ({n})"
                )
            columns[key] = values
            columns.units[key] = declared[key].unit
            columns.meanings[key] = declared[key].meaning


def ordered_metrics(metrics: dict[str, Any]) -> list[tuple[str, Any, MetricInfo | None]]:
    """The metrics in display order, each with its declaration.

    Args:
        metrics: a run's metrics (``metrics.json``).

    Returns:
        ``(name, value, info)`` for every metric: the declared ones in the order of
        :data:`METRIC_INFO` (a family's members in their own order, at the family's place),
        then the packs' (their group ``paper``), the undeclared ones last in their own order
        with ``info`` None.
    """
    rank = {key: i for i, key in enumerate(METRIC_INFO)}
    known: list[tuple[tuple[int, int], tuple[str, Any, MetricInfo | None]]] = []
    packs: list[tuple[str, Any, MetricInfo | None]] = []
    unknown: list[tuple[str, Any, MetricInfo | None]] = []
    for pos, (name, value) in enumerate(metrics.items()):
        key = _declared(name)
        if key is not None:
            known.append(((rank[key], pos), (name, value, METRIC_INFO[key])))
        elif (info := metric_info(name)) is not None:
            packs.append((name, value, info))
        else:
            unknown.append((name, value, None))
    known.sort(key=lambda item: item[0])
    return [entry for _, entry in known] + packs + unknown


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


def tracking_rms_reason(
    columns: dict[str, np.ndarray], axes: list[str], t_start: float, duration: float
) -> str:
    """Why :func:`tracking_rms` has no value.

    Args:
        columns: the time series.
        axes: the tracked position axes.
        t_start: where ``tracking_rms`` begins (``metrics.tracking_start``) [s].
        duration: the simulated time of the run [s].
    """
    t = columns.get("t", np.zeros(0))
    if not axes:
        return "the stack tracks no position axis"
    if t.size == 0:
        return "the run has no tick"
    if not np.any(t >= t_start):
        return (
            f"the run ({duration:g} s) ended before metrics.tracking_start ({t_start:g} s), "
            "where tracking_rms begins (after the reference's settling): run longer or lower "
            "metrics.tracking_start"
        )
    return "the tool's position error is not finite (the run diverged)"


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
        ``time_over_limit_s`` [s]: time with ``|F_x|`` or ``|F_y|`` above ``f_max``;
        ``force_rms_reason``: why ``force_rms`` is None (a force task whose contact never
        began, a run that ended before ``t_contact``).
    """
    t = columns["t"]
    fn = columns["force_n"]
    out: dict[str, Any] = {"contact_start_s": t_contact, "force_peak": float(np.max(fn))}
    if t_contact is not None:
        sel = t >= t_contact
        err = fn[sel] - columns["force_n_ref"][sel]
        out["force_rms"] = float(np.sqrt(np.mean(err**2))) if err.size else None
        out["contact_loss_s"] = float(np.count_nonzero(fn[sel] <= 0.0) * dt)
        if not err.size:
            out["force_rms_reason"] = f"the run ended before contact_start_s ({t_contact:g} s)"
    elif np.any(columns.get("force_n_ref", np.zeros(0)) > 0):  # a force task never in contact
        out["force_rms"] = None
        out["contact_loss_s"] = None
        out["force_rms_reason"] = (
            "the normal force never reached 90 % of its reference, so the contact never began "
            "(contact_start_s is null): run longer or set metrics.contact_start [s]"
        )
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

    A judged task (one that declares :attr:`wbc.control.tasks.task.Task.error_tolerance`, e.g.
    a pose tracking task: 50 mm, 0.2 rad by default) writes ``error_ratio_<task>``, its largest row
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
    worst = max(ratios, key=lambda task: ratios[task])
    level, level_name = task_levels[worst]
    return {
        "task": worst,
        "level": level,
        "level_name": level_name,
        "error_ratio_rms": ratios[worst] if np.isfinite(ratios[worst]) else None,
        "tasks": {t: (r if np.isfinite(r) else None) for t, r in ratios.items()},
    }


PLANT_LIMIT_TOLERANCE = 1e-9
"""Excess over a joint's position [rad] or velocity [rad/s] limit that is reported.

What the plant did is judged against the robot's limits with no allowance but rounding: a
joint 1e-9 rad past its limit is past it. The solvers' limit rows bound the motion the
controller predicts for the next control period (:class:`wbc.control.tasks.limits.JointLimits`), not
the plant's between ticks, so a joint may overshoot by a little even when every row held."""

COMMAND_LIMIT_TOLERANCE = 1e-6
"""Excess of a commanded acceleration [rad/s^2] or torque [N m] over its limit that is
reported: a QP holds its bounds to its own tolerance, this is above it (as the hard rows'
1e-6)."""

HARD_VIOLATION_TOLERANCE = 1e-6
"""Norm of the violation of the hard rows (their units) above which a solver that cannot
enforce them is said to have violated them."""


@dataclass(frozen=True)
class LimitExcess:
    """The largest excess of recorded joint values over their limits.

    Attributes:
        excess: the largest excess [unit].
        joint: the joint's index (from 0).
        t: when [s].
        value: the value then [unit].
        limit: the limit it went past (signed, [unit]).
        ticks: ticks at which some joint was past its limit.
        n: ticks judged.
    """

    excess: float
    joint: int
    t: float
    value: float
    limit: float
    ticks: int
    n: int


def limit_excess(
    t: np.ndarray, values: np.ndarray, lower: np.ndarray, upper: np.ndarray, tolerance: float
) -> LimitExcess | None:
    """Where ``values`` went beyond ``[lower, upper]`` by more than ``tolerance``.

    Args:
        t: tick times [s], (n,).
        values: one column per joint, (n, nv); NaN values are not judged.
        lower: the lower limits, (nv,); -inf where a joint has none.
        upper: the upper limits, (nv,); inf where a joint has none.
        tolerance: the excess that counts (in the values' unit).

    Returns:
        The largest excess, or None when every value stayed within its limits.
    """
    if values.size == 0:
        return None
    with np.errstate(invalid="ignore"):  # an infinite limit minus an infinite value
        excess = np.fmax(values - upper, lower - values)
    excess = np.where(np.isnan(excess), -np.inf, excess)
    over = excess > tolerance
    if not over.any():
        return None
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    value = float(values[k, j])
    limit = float(upper[j] if value > upper[j] else lower[j])
    return LimitExcess(
        excess=float(excess[k, j]),
        joint=int(j),
        t=float(t[k]),
        value=value,
        limit=limit,
        ticks=int(np.count_nonzero(over.any(axis=1))),
        n=int(t.size),
    )


def _stacked(columns: dict[str, np.ndarray], prefix: str, nv: int) -> np.ndarray | None:
    names = [f"{prefix}{i + 1}" for i in range(nv)]
    if not all(name in columns for name in names):
        return None
    return np.stack([np.asarray(columns[name], float) for name in names], axis=1)


def _bound(limit: np.ndarray) -> np.ndarray:
    """A symmetric limit as an upper bound: inf where the robot declares none (0 or inf)."""
    limit = np.asarray(limit, float)
    return np.where(np.isfinite(limit) & (limit > 0), limit, np.inf)


def joint_limit_checks(
    columns: dict[str, np.ndarray], robot
) -> tuple[dict[str, Any], dict[str, LimitExcess]]:
    """The recorded joints against the robot's limits: what the plant did, what was commanded.

    Positions ``q<j>`` [rad] and velocities ``qd<j>`` [rad/s] (what the plant did, judged at
    :data:`PLANT_LIMIT_TOLERANCE`), and the commands ``cmd<j>`` (accelerations [rad/s^2] of the
    acceleration formulation against ``a_max``, torques [N m] of the torque formulation against
    ``tau_max``, judged at :data:`COMMAND_LIMIT_TOLERANCE`; the plant saturates a torque).

    Args:
        columns: the time series.
        robot: the plant's :class:`wbc.model.robot.RobotModel` (its limits and joint names).

    Returns:
        ``(metrics, excesses)``: per kind ``<kind>_max_<unit>`` (0 within the limits) and
        ``<kind>_ticks``, with ``<kind>_joint`` (the joint's name) and ``<kind>_t_s`` when
        exceeded; ``excesses``: kind key -> :class:`LimitExcess` of the kinds exceeded.
    """
    t = np.asarray(columns.get("t", np.zeros(0)), float)
    nv = robot.nv
    checks = []
    if robot.nq == nv:  # one position per joint (no continuous joint's cos/sin pair)
        checks.append((_POSITION, "q", robot.q_min, robot.q_max, PLANT_LIMIT_TOLERANCE))
    v_max = _bound(robot.v_max)
    checks.append((_VELOCITY, "qd", -v_max, v_max, PLANT_LIMIT_TOLERANCE))
    unit = columns.unit("cmd1") if hasattr(columns, "unit") else ""
    if unit == _ACCELERATION.unit:
        a_max = _bound(robot.a_max)
        checks.append((_ACCELERATION, "cmd", -a_max, a_max, COMMAND_LIMIT_TOLERANCE))
    elif unit == _TORQUE.unit:
        tau_max = _bound(robot.tau_max)
        checks.append((_TORQUE, "cmd", -tau_max, tau_max, COMMAND_LIMIT_TOLERANCE))
    out: dict[str, Any] = {}
    found: dict[str, LimitExcess] = {}
    for kind, prefix, lower, upper, tol in checks:
        values = _stacked(columns, prefix, nv)
        if values is None:
            continue
        hit = limit_excess(t, values, np.asarray(lower, float), np.asarray(upper, float), tol)
        out[f"{kind.key}_max_{kind.unit_key}"] = 0.0 if hit is None else hit.excess
        out[f"{kind.key}_ticks"] = 0 if hit is None else hit.ticks
        if hit is not None:
            out[f"{kind.key}_joint"] = robot.joint_names[hit.joint]
            out[f"{kind.key}_t_s"] = hit.t
            found[kind.key] = hit
    return out, found


def _joint(robot, j: int) -> str:
    return f"joint {j + 1} ({robot.joint_names[j]})"


def _excess_text(kind: _Kind, hit: LimitExcess, robot) -> str:
    """One excess as a clause: which joint, what, by how much, when, how often."""
    side = "upper" if hit.value > hit.limit else "lower"
    joint = _joint(robot, hit.joint)
    if kind is _POSITION:
        what = (
            f"{joint} went {1e3 * hit.excess:.4g} mrad past its {side} position limit of "
            f"{hit.limit:.5g} rad"
        )
    else:
        word = "above" if side == "upper" else "below"
        what = (
            f"the {kind.what} of {joint} reached {hit.value:.4g} {kind.unit}, "
            f"{hit.excess:.3g} {kind.unit} {word} its limit of {hit.limit:.4g} {kind.unit}"
        )
    return f"{what} at t = {hit.t:.3f} s ({hit.ticks} of {hit.n} ticks past a {kind.what} limit)"


SCHEMES_WITHOUT_INEQUALITIES = {"nullspace": "the pseudoinverse scheme of Solanes eq. 7-8"}
"""How a solver that cannot enforce inequalities is named in its warning."""


def limit_warnings(
    record, metrics: dict[str, Any], found: dict[str, LimitExcess], t: np.ndarray
) -> list[str]:
    """The warnings of the limits: the joints past theirs, and what a solver could not enforce.

    Args:
        record: the :class:`wbc.runs.runner.RunRecord`.
        metrics: the metrics so far (``hard_violation_max``).
        found: the excesses of :func:`joint_limit_checks`.
        t: tick times [s].

    Returns:
        One line per kind of excess of the plant (position, speed), each naming the joint, by
        how much, when and how often; for a solver that cannot enforce inequalities and whose
        hard rows went unmet, one line saying so, why, what was exceeded (the commanded joint
        accelerations or torques in their units), whether the joints stayed within their
        limits and what enforces them; for another solver, one line per commanded quantity
        past its limit.
    """
    robot = record.robot
    out = []
    plant = [kind for kind in (_POSITION, _VELOCITY) if kind.key in found]
    for i, kind in enumerate(plant):
        line = f"joint limits: {_excess_text(kind, found[kind.key], robot)}"
        if record.hard_limits_enforced and i == 0:
            line += (
                f"; the {record.solver} solver's limit rows bound the motion it predicts for the "
                "next control period, not the plant's motion between ticks"
            )
        if record.hard_limits_enforced and kind is _POSITION:
            line += " (a joint_limits margin [rad] keeps the joints clear of their limits)"
        out.append(line)
    commanded = [(kind, found[kind.key]) for kind in (_ACCELERATION, _TORQUE) if kind.key in found]
    violation = metrics.get("hard_violation_max") or 0.0
    if record.hard_limits_enforced is False and violation > HARD_VIOLATION_TOLERANCE:
        k = int(np.nanargmax(record.columns["hard_violation"]))
        scheme = SCHEMES_WITHOUT_INEQUALITIES.get(record.solver, "it")
        rows = (
            f"the rows of {', '.join(record.hard_tasks)}" if record.hard_tasks else "its hard rows"
        )
        line = (
            f"the {record.solver} solver cannot enforce hard limits ({scheme} has no inequalities)"
        )
        if commanded:
            line += ": " + "; ".join(_excess_text(kind, hit, robot) for kind, hit in commanded)
        else:
            line += (
                f": it left {rows} unmet, by up to {violation:.3g} (the norm of their violation) "
                f"at t = {float(t[k]):.3f} s"
            )
        if plant:
            line += ". The joints went past their limits (above)"
        else:
            line += (
                ". The joints' positions and velocities stayed within their limits, so the run is "
                "valid as a run of this scheme"
            )
        out.append(line + ". Use --solver hqp to enforce the hard limits.")
    else:
        out += [f"joint limits: {_excess_text(kind, hit, robot)}" for kind, hit in commanded]
    return out


def compute(record) -> dict[str, Any]:
    """All metrics of a run (a :class:`wbc.runs.runner.RunRecord`), each declared in METRIC_INFO.

    Keys: ``tracking_rms`` [m] (with ``tracking_rms_reason`` when it has no value),
    ``tick_us_median``/``tick_us_p99`` [us] (and the split into snapshot, tasks, solve),
    ``duration_s`` [s] simulated, ``wall_s`` [s], ``completed``, ``stop_reason``,
    ``level<k>_residual_max`` per level, ``hard_violation_max``, the recorded joints against the
    robot's limits (:func:`joint_limit_checks`), ``degraded`` (:func:`degraded`), ``warnings``
    (joints past their limits, hard limits a solver cannot enforce, relaxed rows, degraded,
    sensor faults), ``chattering`` (:func:`chattering`), ``chattering_task_<task>`` per task
    of the stack (:func:`task_chattering`, in the task's row units per second), with contact
    :func:`contact_metrics` and, on a circular path, :func:`path_spread`.
    """
    spec = record.scenario.spec
    columns = record.columns
    t = columns.get("t", np.zeros(0))
    n = t.size
    dt = spec.controller.period_s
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
    rms = out["tracking_rms"]
    if rms is None or not np.isfinite(rms):
        out["tracking_rms_reason"] = tracking_rms_reason(
            columns, axes, spec.metrics.tracking_start, out["duration_s"]
        )
    if n:
        for k in ("tick", "snapshot", "tasks", "solve"):
            c = columns[f"{k}_us"]
            out[f"{k}_us_median"] = percentile(c, 50)
            out[f"{k}_us_p99"] = percentile(c, 99)
        level = 1
        while f"res_eq_{level}" in columns:
            out[f"level{level}_residual_max"] = float(np.nanmax(columns[f"res_eq_{level}"]))
            level += 1
        out["hard_violation_max"] = float(np.nanmax(columns["hard_violation"]))
        found: dict[str, LimitExcess] = {}
        if record.robot is not None:
            checked, found = joint_limit_checks(columns, record.robot)
            out.update(checked)
        warnings = limit_warnings(record, out, found, t)
        relaxed = columns.get("solver_relaxed")
        if relaxed is not None and np.nansum(relaxed) > 0:
            first = int(np.flatnonzero(relaxed > 0)[0])
            out["relaxed_ticks"] = int(np.nansum(relaxed))
            warnings.append(
                f"the solver relaxed rows that could not all hold at {out['relaxed_ticks']} "
                f"ticks, first at t = {float(t[first]):.3f} s (on_infeasible: relax)"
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
        out.update(pack_metrics(columns, spec))
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in out.items()}
