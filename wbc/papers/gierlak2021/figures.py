r"""The Gierlak 2021 figures of a run: Fig. 9-13 from the columns the pack's task and updater log.

Registered in :data:`wbc.viz.figure_registry.FIGURES` (lazily, by the pack's ``__init__``), so
every run directory of a scenario that uses the ``cooperative_force`` task gets them:
``gierlak_delta.png`` (the penetration ``delta`` and the sliding variables), ``gierlak_control.png``
(the control parts ``u_pd_*``, ``u_comp_*``, ``u_robust_*``) and ``gierlak_parameters.png`` (the
parameter estimates ``p_hat_*``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from wbc.viz.figure_registry import FIGURES
from wbc.viz.figures import has_columns, matching_columns, plot_in_time

__all__ = ["gierlak_control_figure", "gierlak_delta_figure", "gierlak_parameters_figure"]


def gierlak_delta_figure(columns: Mapping[str, np.ndarray]) -> Figure | None:
    """Gierlak 2021 Fig. 9-10: penetration ``delta`` [m] and sliding variables.

    Args:
        columns: time-series columns of one run.

    Returns:
        The figure, or None without a ``delta`` column.
    """
    if not has_columns(columns, "t", "delta"):
        return None
    t = columns["t"]
    tangential = [c for c in ("s_tau_1", "s_tau_2") if c in columns]
    normal = ["s_n"] if "s_n" in columns else []
    panels = [(names, unit) for names, unit in ((tangential, "m/s"), (normal, "N/s")) if names]
    fig = Figure(figsize=(9, 3.8 + 2.4 * len(panels)))
    axes = fig.subplots(1 + len(panels), 1, sharex=True, squeeze=False)[:, 0]
    plot_in_time(axes[0], t, 1e3 * np.asarray(columns["delta"]), label="delta", linewidth=1.2)
    axes[0].set_ylabel("delta [mm]")
    axes[0].set_title("penetration and sliding variables (Gierlak 2021, Fig. 9-10)")
    axes[0].legend(loc="upper right", fontsize="small")
    axes[0].grid(True, alpha=0.3)
    for ax, (names, unit) in zip(axes[1:], panels, strict=True):
        for c in names:
            plot_in_time(ax, t, columns[c], label=c, linewidth=1.0)
        ax.set_ylabel(f"s [{unit}]")
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    return fig


def gierlak_control_figure(columns: Mapping[str, np.ndarray]) -> Figure | None:
    r"""Gierlak 2021 Fig. 11-12: the parts of the control ``U`` per axis [N].

    One panel per family present: ``u_pd_*`` (the PD part :math:`K_D s`), ``u_comp_*`` (the
    compensation :math:`\hat f`), ``u_robust_*`` (the robust term).

    Args:
        columns: time-series columns of one run.

    Returns:
        The figure, or None when no control-part columns are logged.
    """
    if "t" not in columns:
        return None
    families = [
        (label, names)
        for label, names in (
            ("PD part K_D s", matching_columns(columns, r"u_pd_\w+")),
            ("compensation f_hat", matching_columns(columns, r"u_comp_\w+")),
            ("robust term", matching_columns(columns, r"u_robust_\w+")),
        )
        if names
    ]
    if not families:
        return None
    t = columns["t"]
    fig = Figure(figsize=(9, 2.6 * len(families) + 0.6))
    axes = fig.subplots(len(families), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (label, names) in zip(axes, families, strict=True):
        for n in names:
            plot_in_time(ax, t, columns[n], label=n, linewidth=1.0)
        ax.set_ylabel(f"{label} [N]")
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[0].set_title("control parts (Gierlak 2021, Fig. 11-12)")
    axes[-1].set_xlabel("t [s]")
    return fig


def gierlak_parameters_figure(columns: Mapping[str, np.ndarray]) -> Figure | None:
    """Gierlak 2021 Fig. 13: the parameter estimates ``p_hat_*`` against time.

    Args:
        columns: time-series columns of one run.

    Returns:
        The figure, or None without ``p_hat_*`` columns.
    """
    names = matching_columns(columns, r"p_hat_\w+")
    if not names or "t" not in columns:
        return None
    fig = Figure(figsize=(9, 4.5))
    ax = fig.add_subplot()
    for n in names:
        plot_in_time(ax, columns["t"], columns[n], label=n, linewidth=1.0)
    ax.set_title("parameter estimates (Gierlak 2021, Fig. 13)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("p_hat [model units]")
    ax.legend(loc="upper right", fontsize="small", ncol=2)
    ax.grid(True, alpha=0.3)
    return fig


@FIGURES.register("gierlak_delta")
def _delta(columns: Mapping[str, np.ndarray], spec: Any = None) -> Figure | None:
    return gierlak_delta_figure(columns)


@FIGURES.register("gierlak_control")
def _control(columns: Mapping[str, np.ndarray], spec: Any = None) -> Figure | None:
    return gierlak_control_figure(columns)


@FIGURES.register("gierlak_parameters")
def _parameters(columns: Mapping[str, np.ndarray], spec: Any = None) -> Figure | None:
    return gierlak_parameters_figure(columns)
