r"""Eq. (17) of Solanes et al. (2018) at every tick: what each level-1 row needs against cross-talk.

The gain each row of level 1 needs against the switching the other rows of the level send it
through a Jacobian error (Section 3.3, 7.4), beside the gain it has adapted (eq. 21-22).

The level
---------
Level 1 of the ASMC (eq. 16, Section 4.3) is the sliding-mode rows of ``force_equality`` (z,
alpha, beta: eq. 27-30, 34) and the active rows of ``force_limit`` in ``smc`` mode (x, y while
:math:`\phi_{in,i} > 0`: eq. 31-34). The controller writes row :math:`i` as

.. math::  c_i\,(J_e \ddot q)_i = b_i, \qquad |b_i| = \overline W_i u^+ = g_i,

with :math:`c_i = K_{eq,i}` or :math:`K_{in,i}\,\mathrm{sign}(F_i)` [s], :math:`g_i` the row's
adapted gain [m/s^2] (the run's ``u_<axis>_plus``, eq. 21-22) and :math:`J_e = J \circ (1 +
j_e S)` its Jacobian (7.4, ``plant.model_error``; the compiled snapshot applies it). With
:math:`A_{est} = \mathrm{diag}(c) J_{e,S}` over the level's rows :math:`S`, the level's solve
gives :math:`\ddot q = A_{est}^+ b` plus what the lower levels add in the null space of
:math:`A_{est}`.

What the plant does with it
---------------------------
The plant follows the true rows: with the contact's stiffness :math:`K_{s,i}` along the tool
axis, :math:`\dot F_i = -K_{s,i} (J \dot q)_i` and :math:`\dot\phi_i = L_f\phi_i + (L_g\phi)_i
\ddot q` with :math:`(L_g\phi)_i = -K_{s,i}\,c_i J_i`, i.e. :math:`L_g\phi = -K_s A_{true}`,
:math:`A_{true} = \mathrm{diag}(c) J_S`. So

.. math::  \dot\phi_i = L_f\phi_i - K_{s,i}\,(G b)_i, \qquad G = A_{true} A_{est}^+ ,

and the row receives its own switching scaled by :math:`G_{ii}` (its authority) plus
:math:`\sum_{j \ne i} G_{ij} b_j` from the others. Reading that cross-talk as part of
:math:`L_f\phi_i` in the reaching condition of eq. (12) and (15) row by row (eq. 17 is their
sum over the level), the row keeps its sign of :math:`\phi_i\dot\phi_i` against the cross-talk
when :math:`G_{ii} g_i > \sum_{j \ne i} |G_{ij}| g_j`, i.e. when its gain exceeds

.. math::  n_i = \sum_{j \ne i} |G_{ij}|\, g_j \,/\, G_{ii} \quad \text{[m/s^2]}

(:func:`needed_gains`; infinite where :math:`G_{ii} \le 0`: the row's own switching pushes
the wrong way). The margin is :math:`g_i - n_i`; ``n_i / g_i`` is how many times the leak into
row :math:`i` exceeds its own authority.

What enters and what does not
-----------------------------
The rows' scale factors cancel: :math:`K_{s,i}` and :math:`c_i` multiply row :math:`i`'s own
term and its cross-talk alike, so the contact's stiffness (unknown to the controller, folded
into :math:`\overline W` by the paper) and the signs :math:`\mathrm{sign}(F_i)` of the limit rows
do not enter; the sliding gains :math:`K` enter as the ratios :math:`|c_i / c_j|` (1 in the
bundled stack, :math:`K_{eq} = K_{in} = 0.15` s). This assumes the contact's stiffness is
diagonal in the tool frame (a flat face pressed flat). Left out, both parts of :math:`L_f\phi`
of eq. (17) and not cross-talk: the drift (the rates and the stiffness) and what the lower
levels' accelerations in the null space of :math:`A_{est}` move along :math:`J_S`.

Without a Jacobian error :math:`G = I` and the cross-talk is zero: the columns are exactly 0
(no Jacobian is computed). A uniform error (``jacobian_error_pattern: uniform``, :math:`J_e =
(1 - j_e) J`) gives :math:`G = I / (1 - j_e)`: more authority for every row, no cross-talk.

The monitor runs after the loop on the recorded columns (``q<j>``, the gains,
``active_in_<axis>``), the scenario's stack and model error and the plant's robot, so the tick's
cost and the loop's own columns are unchanged: a metric source of
:data:`wbc.runs.metric_registry.METRICS` that derives columns (:data:`COLUMNS`) and metrics
(:data:`INFO`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from wbc.control.tasks.force_equality import WRENCH_AXES, ForceEqualityParams
from wbc.control.tasks.force_limit import ForceLimitParams
from wbc.core.timeseries import Column
from wbc.runs.assembly import jacobian_error_matrix
from wbc.runs.metric_registry import METRICS, MetricInfo, MetricSource
from wbc.runs.metrics import contact_start

__all__ = [
    "COLUMNS",
    "INFO",
    "SlidingRow",
    "compute",
    "coupling_matrix",
    "derive",
    "eq17_columns",
    "level_matrices",
    "level_rows",
    "needed_gains",
    "tool_jacobian",
]


@dataclass(frozen=True)
class SlidingRow:
    """One sliding-mode row of level 1.

    Attributes:
        axis: its wrench axis (``z``, ``alpha``, ``beta`` of ``force_equality``; ``x``, ``y``
            of ``force_limit``).
        kind: ``eq`` (always in the level) or ``in`` (in the level while active, eq. 14).
        k: ``K_eq,i`` or ``K_in,i`` of eq. (18)-(19) [s].
    """

    axis: str
    kind: Literal["eq", "in"]
    k: float


def level_rows(stack) -> list[SlidingRow] | None:
    """The sliding-mode rows of the level holding the stack's first ``force_equality``.

    Args:
        stack: a validated :class:`wbc.control.stack.StackSpec`.

    Returns:
        The rows in the level's order, or None without a ``force_equality`` or when that level
        holds anything but ``force_equality`` and ``force_limit`` in ``smc`` mode (the monitor
        is the level of sliding-mode rows only).
    """
    for level in stack.levels:
        types = [task["type"] for task in level.tasks]
        if "force_equality" not in types:
            continue
        rows: list[SlidingRow] = []
        for task in level.tasks:
            if task["type"] == "force_equality":
                p = ForceEqualityParams.model_validate(task)
                rows += [SlidingRow(a, "eq", p.k) for a in p.axes]
            elif task["type"] == "force_limit":
                q = ForceLimitParams.model_validate(task)
                if q.mode != "smc":
                    return None
                rows += [SlidingRow(a, "in", q.k) for a in q.axes]
            else:
                return None
        return rows
    return None


def tool_jacobian(robot, q: np.ndarray, data=None) -> np.ndarray:
    """The true tool Jacobian ``J_n`` (6, nv) at ``q`` [rad], twist in the tool frame.

    Pinocchio's ``LOCAL`` frame Jacobian of the tool, the one the compiled snapshot gives the
    controller's rows (rows x y z alpha beta gamma, :data:`WRENCH_AXES`; equal to round-off).

    Args:
        robot: a :class:`~wbc.model.robot.RobotModel`.
        q: configuration (nv,) [rad].
        data: a ``pinocchio.Data`` of ``robot.model`` to compute in (a new one if None).
    """
    import pinocchio as pin

    data = robot.model.createData() if data is None else data
    return pin.computeFrameJacobian(
        robot.model, data, np.asarray(q, float), robot.tool_frame_id, pin.ReferenceFrame.LOCAL
    )


def level_matrices(
    jacobian: np.ndarray, error: np.ndarray | None, rows: Sequence[SlidingRow]
) -> tuple[np.ndarray, np.ndarray]:
    r"""``A_true = diag(c) J_S`` and ``A_est = diag(c) (J o (1 + error))_S`` over ``rows``.

    Args:
        jacobian: the true ``J_n`` (6, nv).
        error: the elementwise relative error ``j_e S`` (6, nv), or None.
        rows: the level's rows in the level (the active ones).

    Returns:
        The two ``(len(rows), nv)`` matrices (``c_i = K_i``; the limit rows' signs cancel in
        :func:`needed_gains`, module docstring).
    """
    index = [WRENCH_AXES[r.axis] for r in rows]
    scale = np.array([r.k for r in rows])[:, None]
    estimated = jacobian if error is None else jacobian * (1.0 + error)
    return scale * jacobian[index], scale * estimated[index]


def coupling_matrix(a_true: np.ndarray, a_est: np.ndarray) -> np.ndarray:
    """``G = A_true A_est^+`` [-]: the rows the plant follows per unit of each row solved."""
    return a_true @ np.linalg.pinv(a_est)


def needed_gains(coupling: np.ndarray, gains: np.ndarray) -> np.ndarray:
    r"""Per row, the gain it needs against the others' switching [m/s^2].

    :math:`n_i = \sum_{j \ne i} |G_{ij}| g_j / G_{ii}`, infinite where :math:`G_{ii} \le 0`
    (module docstring).

    Args:
        coupling: ``G`` (m, m) of :func:`coupling_matrix`.
        gains: the rows' adapted gains ``g_j`` (m,) [m/s^2].
    """
    G = np.asarray(coupling, dtype=float)
    g = np.asarray(gains, dtype=float)
    cross = (np.abs(G) * (1.0 - np.eye(len(g)))) @ g
    own = np.diag(G)
    out = np.full(len(g), np.inf)
    np.divide(cross, own, out=out, where=own > 0.0)
    return out


def eq17_columns(
    robot,
    rows: Sequence[SlidingRow],
    error: np.ndarray | None,
    q: np.ndarray,
    gains: np.ndarray,
    active: np.ndarray,
) -> dict[str, np.ndarray]:
    """The monitor's columns of a run, tick by tick.

    Args:
        robot: the plant's :class:`~wbc.model.robot.RobotModel` (the true Jacobian).
        rows: the level's rows (:func:`level_rows`).
        error: the controller's Jacobian error ``j_e S`` (6, nv), or None.
        q: the measured configuration per tick (n, nv) [rad].
        gains: the rows' gains per tick (n, m) [m/s^2].
        active: whether each row is in the level at each tick (n, m).

    Returns:
        Per row axis ``a``: ``eq17_needed_<a>`` [m/s^2], ``eq17_margin_<a>`` (gain - needed)
        [m/s^2], ``eq17_authority_<a>`` (``G_ii``) [-]; NaN at the ticks the row is inactive.
    """
    n, m = gains.shape
    data = robot.model.createData()
    needed = np.full((n, m), np.nan)
    authority = np.full((n, m), np.nan)
    for k in range(n):
        on = np.flatnonzero(active[k])
        if on.size == 0:
            continue
        if error is None:  # G = I: no cross-talk
            needed[k, on] = 0.0
            authority[k, on] = 1.0
            continue
        if not np.all(np.isfinite(q[k])):
            continue
        a_true, a_est = level_matrices(
            tool_jacobian(robot, q[k], data), error, [rows[int(i)] for i in on]
        )
        G = coupling_matrix(a_true, a_est)
        needed[k, on] = needed_gains(G, gains[k, on])
        authority[k, on] = np.diag(G)
    out: dict[str, np.ndarray] = {}
    for i, row in enumerate(rows):
        out[f"eq17_needed_{row.axis}"] = needed[:, i]
        out[f"eq17_margin_{row.axis}"] = gains[:, i] - needed[:, i]
        out[f"eq17_authority_{row.axis}"] = authority[:, i]
    return out


COLUMNS = [
    column
    for axis in WRENCH_AXES
    for column in (
        Column(
            f"eq17_needed_{axis}",
            "m/s^2",
            f"gain row {axis} of level 1 needs against the others' switching, "
            "sum_j!=i |G_ij| u_j+ / G_ii (eq. 17, G = A_true A_est^+)",
        ),
        Column(
            f"eq17_margin_{axis}",
            "m/s^2",
            f"u_{axis}+ - eq17_needed_{axis}: below 0 the cross-talk beats the row (eq. 17)",
        ),
        Column(f"eq17_authority_{axis}", "-", f"G_ii of row {axis}: its own switching's share"),
    )
]
"""The columns the monitor may add (per wrench axis; a run gets those of its level's rows)."""


def derive(record) -> dict[str, np.ndarray]:
    """The monitor's columns of a finished run, or none without a level of sliding-mode rows.

    Args:
        record: a :class:`wbc.runs.runner.RunRecord` (its columns, scenario and robot).
    """
    columns, robot = record.columns, record.robot
    rows = level_rows(record.scenario.stack)
    if robot is None or not rows:
        return {}
    names = [f"u_{r.axis}_plus" for r in rows] + [f"q{j + 1}" for j in range(robot.nv)]
    names += [f"active_in_{r.axis}" for r in rows if r.kind == "in"]
    if not all(name in columns for name in names):
        return {}
    q = np.column_stack([columns[f"q{j + 1}"] for j in range(robot.nv)])
    gains = np.column_stack([columns[f"u_{r.axis}_plus"] for r in rows])
    active = np.column_stack(
        [
            np.ones(len(q), bool) if r.kind == "eq" else columns[f"active_in_{r.axis}"] > 0.5
            for r in rows
        ]
    )
    # the error the run's controller had (its assembly's)
    error = jacobian_error_matrix(record.scenario.spec.plant.model_error, robot.nv)
    return eq17_columns(robot, rows, error, q, gains, active)


INFO = {
    "eq17_ticks": MetricInfo(
        "ticks", "in-contact ticks after the approach the eq. (17) monitor judges", "paper"
    ),
    "eq17_exceeded_fraction": MetricInfo(
        "-",
        "fraction of those ticks where some level-1 row's needed gain exceeds its gain",
        "paper",
    ),
    **{
        name: info
        for axis in WRENCH_AXES
        for name, info in (
            (
                f"eq17_exceeded_fraction_{axis}",
                MetricInfo(
                    "-",
                    f"fraction of row {axis}'s ticks (in contact, after the approach, active) "
                    f"with eq17_needed_{axis} > u_{axis}+",
                    "paper",
                ),
            ),
            (
                f"eq17_leak_max_{axis}",
                MetricInfo(
                    "-",
                    f"largest eq17_needed_{axis} / u_{axis}+ (the inverse of the smallest "
                    "ratio gain / needed; above 1 the others' switching beats the row)",
                    "paper",
                ),
            ),
            (
                f"eq17_leak_median_{axis}",
                MetricInfo("-", f"median eq17_needed_{axis} / u_{axis}+ over those ticks", "paper"),
            ),
        )
    },
}
"""The monitor's metrics (per wrench axis; a run gets those of its level's rows)."""


def compute(columns: Mapping[str, np.ndarray], spec: Any) -> dict[str, Any]:
    """The metrics of :data:`INFO` from the monitor's columns; none without them.

    Over the in-contact ticks after the approach (from :func:`wbc.runs.metrics.contact_start`,
    ``force_n > 0``); a limit row over those of its ticks it is active.
    """
    axes = [a for a in WRENCH_AXES if f"eq17_margin_{a}" in columns]
    if not axes or "force_n" not in columns:
        return {}
    start = contact_start(dict(columns), spec.metrics.contact_start if spec else None)
    if start is None:
        return {}
    t = np.asarray(columns["t"])
    judged = (t >= start) & (np.asarray(columns["force_n"]) > 0.0)
    out: dict[str, Any] = {"eq17_ticks": int(np.count_nonzero(judged))}
    if not judged.any():
        return out
    any_exceeded = np.zeros(len(t), bool)
    for axis in axes:
        margin = np.asarray(columns[f"eq17_margin_{axis}"])
        needed = np.asarray(columns[f"eq17_needed_{axis}"])
        gain = np.asarray(columns[f"u_{axis}_plus"])
        sel = judged & np.isfinite(needed)
        exceeded = sel & (margin < 0.0)
        any_exceeded |= exceeded
        if not sel.any():
            continue
        leak = np.divide(
            needed[sel], gain[sel], out=np.full(sel.sum(), np.inf), where=gain[sel] > 0
        )
        leak[(needed[sel] == 0.0)] = 0.0
        out[f"eq17_exceeded_fraction_{axis}"] = float(exceeded.sum() / sel.sum())
        out[f"eq17_leak_max_{axis}"] = float(np.max(leak))
        out[f"eq17_leak_median_{axis}"] = float(np.median(leak))
    out["eq17_exceeded_fraction"] = float(any_exceeded[judged].mean())
    return out


METRICS.register("solanes2018_eq17")(MetricSource(INFO, compute, COLUMNS, derive))
