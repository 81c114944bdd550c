r"""Matplotlib figures of a run (PNG in the run directory) and overlays of several runs.

Every figure is built from the time-series columns alone (plus, for the top view, the scenario's
obstacles and defects), so a figure function is a pure function of data and can be tested by
reading back its artists. Figures use :class:`matplotlib.figure.Figure` directly (no ``pyplot``,
no global backend switch), which keeps them usable from threads and from notebooks.

Figures of one run (:func:`write_figures`), each only when its columns exist:

* ``force.png``: normal force, measured (``-wrench_fz``: the sensor reading in the tool frame,
  :math:`F_z = -F_n`), true (``force_n``) and desired (``force_n_ref``) [N]; lateral forces
  ``wrench_fx``, ``wrench_fy`` [N] in a second panel.
* ``path.png``: top view, tool path against the reference [m], obstacles' and defects' footprints.
* ``tracking_error.png``: position error per axis and its norm [mm]; orientation error [deg].
* ``switching_gains.png``: Solanes et al. 2018 Fig. 2-5, the switching gains ``u_<axis>_plus``
  [m/s^2] and the sliding functions ``phi_eq_*`` / ``phi_in_*`` with the inequality activity.
* and every figure a pack registers in :data:`wbc.viz.figure_registry.FIGURES` (the Gierlak
  2021 pack: ``gierlak_delta.png``, ``gierlak_control.png``, ``gierlak_parameters.png``).

:func:`overlay_figures` draws several runs in one figure per quantity (``wbc compare``,
``wbc sweep``).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from wbc.core.errors import WbcError
from wbc.core.timeseries import TimeSeries
from wbc.viz.figure_registry import FIGURES, RunFigure

__all__ = [
    "DEFAULT_OVERLAY_QUANTITIES",
    "DERIVED_QUANTITIES",
    "FIGURE_DPI",
    "build_figures",
    "force_figure",
    "has_columns",
    "matching_columns",
    "overlay_figures",
    "path_figure",
    "plot_in_time",
    "quantity",
    "switching_gains_figure",
    "tracking_error_figure",
    "write_figures",
]

FIGURE_DPI = 85
"""Resolution of the written PNG files [dots per inch]."""

PNG_OPTIONS = {"compress_level": 2}
"""PNG encoder options (fast compression: figures are written for every run)."""


def _save(fig: Figure, path: Path) -> None:
    """Write ``fig`` as PNG with fixed margins (no layout engine: cheap for every run)."""
    for ax in fig.axes:
        ax.locator_params(nbins=6)  # fewer ticks: tick layout dominates the drawing time
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.09, top=0.93, hspace=0.25)
    fig.savefig(path, dpi=FIGURE_DPI, pil_kwargs=PNG_OPTIONS)


POSITION_AXES = ("x", "y", "z")
ANGLE_AXES = ("roll", "pitch", "yaw")


MAX_PLOTTED_SAMPLES = 100_000
"""Samples of one line beyond which a time plot draws its min/max envelope [samples]."""

ENVELOPE_BINS = 10_000
"""Bins of the envelope of a long line (each drawn as its minimum and maximum) [bins]."""


def _envelope(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A line as drawn: itself up to :data:`MAX_PLOTTED_SAMPLES`, else its min/max envelope.

    A long run (an hour at 1 kHz is 3.6 million samples) would keep every sample of every line
    in memory while its figure is drawn, although the figure is a few hundred pixels wide. Each
    of :data:`ENVELOPE_BINS` consecutive bins keeps its first time and its smallest and largest
    value, in the order they occur, so peaks and chattering bands look as they do at full
    resolution; NaN samples (a failing tick) are kept out of the bins' extremes.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = len(y)
    if n <= MAX_PLOTTED_SAMPLES:
        return t, y
    size = -(-n // ENVELOPE_BINS)  # samples per bin, rounded up
    n_bins = -(-n // size)
    padded = np.full(n_bins * size, np.nan)
    padded[:n] = y
    bins = padded.reshape(n_bins, size)
    finite = np.isfinite(bins)
    empty = ~finite.any(axis=1)
    lo = np.where(finite, bins, np.inf).argmin(axis=1)
    hi = np.where(finite, bins, -np.inf).argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    start = np.arange(n_bins) * size
    index = np.stack([start + first, start + second], axis=1).ravel()
    values = padded[index]
    values[np.repeat(empty, 2)] = np.nan
    return t[np.minimum(index, n - 1)], values


def _thinned(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A path (``x`` against ``y``) of at most :data:`MAX_PLOTTED_SAMPLES` points, by stride.

    A tool path moves by well under a pixel between samples, so every k-th sample draws the same
    curve; the last sample is kept.
    """
    n = len(x)
    if n <= MAX_PLOTTED_SAMPLES:
        return x, y
    index = np.unique(np.append(np.arange(0, n, -(-n // MAX_PLOTTED_SAMPLES)), n - 1))
    return np.asarray(x)[index], np.asarray(y)[index]


def plot_in_time(ax: Any, t: np.ndarray, y: np.ndarray, *args: Any, **kwargs: Any) -> None:
    """``plot_in_time(ax, t, y, ...)`` of a time series, drawn as its envelope when it is long."""
    ax.plot(*_envelope(t, y), *args, **kwargs)


def has_columns(columns: Mapping[str, np.ndarray], *names: str) -> bool:
    """Whether every column of ``names`` is in ``columns``."""
    return all(n in columns for n in names)


def _wrap(angle_rad: np.ndarray) -> np.ndarray:
    """Angles wrapped to ``(-pi, pi]`` [rad]."""
    return np.angle(np.exp(1j * np.asarray(angle_rad, dtype=float)))


def _position_error_norm(columns: Mapping[str, np.ndarray]) -> np.ndarray | None:
    if not all(has_columns(columns, f"tool_{a}", f"ref_{a}") for a in POSITION_AXES):
        return None
    err = [columns[f"tool_{a}"] - columns[f"ref_{a}"] for a in POSITION_AXES]
    return np.sqrt(sum(e**2 for e in err))


def _orientation_error_norm(columns: Mapping[str, np.ndarray]) -> np.ndarray | None:
    if not all(has_columns(columns, f"tool_{a}", f"ref_{a}") for a in ANGLE_AXES):
        return None
    err = [_wrap(columns[f"tool_{a}"] - columns[f"ref_{a}"]) for a in ANGLE_AXES]
    return np.sqrt(sum(e**2 for e in err))


def _measured_normal_force(columns: Mapping[str, np.ndarray]) -> np.ndarray | None:
    return -columns["wrench_fz"] if "wrench_fz" in columns else None


def _force_error(columns: Mapping[str, np.ndarray]) -> np.ndarray | None:
    if not has_columns(columns, "force_n", "force_n_ref"):
        return None
    return columns["force_n"] - columns["force_n_ref"]


def _lateral_force(columns: Mapping[str, np.ndarray]) -> np.ndarray | None:
    if not has_columns(columns, "wrench_fx", "wrench_fy"):
        return None
    return np.hypot(columns["wrench_fx"], columns["wrench_fy"])


DERIVED_QUANTITIES: dict[str, tuple[Callable[[Mapping[str, np.ndarray]], Any], str, str]] = {
    "tracking_error": (_position_error_norm, "m", "tool position error |p - p_ref|"),
    "orientation_error": (_orientation_error_norm, "rad", "tool orientation error (rpy norm)"),
    "force_n_measured": (_measured_normal_force, "N", "measured normal force -F_z"),
    "force_error": (_force_error, "N", "normal force error F_n - F_n,ref"),
    "force_lateral": (_lateral_force, "N", "measured lateral force |F_xy|"),
}
"""Quantities computed from columns: name -> (function, unit, description)."""

DEFAULT_OVERLAY_QUANTITIES = (
    "force_n",
    "force_n_measured",
    "force_lateral",
    "tracking_error",
    "orientation_error",
    "tick_us",
)
"""What :func:`overlay_figures` draws when no quantity is given (absent ones are skipped)."""


def unit_of(columns: Mapping[str, np.ndarray], name: str) -> str:
    """The unit of a column, as its writer declared it ('' if unknown).

    A :class:`TimeSeries` carries its units; for a plain mapping the standard columns of the
    simulator and the controller are looked up.
    """
    if isinstance(columns, TimeSeries) and name in columns.units:
        return columns.units[name]
    from wbc.control.controller import HEAD_COLUMNS, TAIL_COLUMNS
    from wbc.sim.simulator import SIMULATOR_COLUMNS

    for c in (*HEAD_COLUMNS, *TAIL_COLUMNS, *SIMULATOR_COLUMNS):
        if c.name == name:
            return c.unit
    return ""


def quantity(columns: Mapping[str, np.ndarray], name: str) -> tuple[np.ndarray, str] | None:
    """A column or a derived quantity of one run, with its unit.

    Args:
        columns: time-series columns of one run (column -> array).
        name: a column name or a key of :data:`DERIVED_QUANTITIES`.

    Returns:
        ``(values, unit)``, or None when the run does not have it.
    """
    if name in columns:
        return np.asarray(columns[name], dtype=float), unit_of(columns, name)
    if name in DERIVED_QUANTITIES:
        func, unit, _ = DERIVED_QUANTITIES[name]
        values = func(columns)
        if values is not None:
            return np.asarray(values, dtype=float), unit
    return None


def _safe_filename(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "quantity"


def overlay_figures(
    runs: Mapping[str, Mapping[str, np.ndarray]],
    out_dir: Path,
    quantities: Sequence[str] | None = None,
) -> list[Path]:
    """One PNG per quantity with every run overlaid (``wbc compare``, ``wbc sweep``).

    Args:
        runs: label -> time-series columns of that run (column -> array; needs ``t`` [s]).
        out_dir: folder for the PNG files (created); files are ``overlay_<quantity>.png``.
        quantities: column names or derived quantities (:data:`DERIVED_QUANTITIES`); None draws
            :data:`DEFAULT_OVERLAY_QUANTITIES`. A quantity a run lacks is skipped for that run; a
            quantity no run has produces no file.

    Returns:
        The paths of the PNG files written, in the order of ``quantities``.

    Raises:
        WbcError: no runs given, or a run without a time column ``t``.
    """
    if not runs:
        raise WbcError("overlay_figures: no runs to overlay")
    for label, columns in runs.items():
        if "t" not in columns:
            raise WbcError(f"overlay_figures: run {label!r} has no time column 't'")
    names = list(DEFAULT_OVERLAY_QUANTITIES if quantities is None else quantities)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name in dict.fromkeys(names):
        fig = overlay_figure(runs, name)
        if fig is None:
            continue
        path = out_dir / f"overlay_{_safe_filename(name)}.png"
        _save(fig, path)
        written.append(path)
    return written


def overlay_figure(runs: Mapping[str, Mapping[str, np.ndarray]], name: str) -> Figure | None:
    """The overlay figure of one quantity (one line per run that has it), or None if none has.

    Args:
        runs: label -> time-series columns (with ``t`` [s]).
        name: a column name or a derived quantity.
    """
    series = []
    unit = ""
    for label, columns in runs.items():
        q = quantity(columns, name)
        if q is None or "t" not in columns:
            continue
        values, unit = q
        series.append((label, np.asarray(columns["t"], dtype=float), values))
    if not series:
        return None
    fig = Figure(figsize=(8, 4.5))
    ax = fig.add_subplot()
    for label, t, values in series:
        plot_in_time(ax, t, values, label=label, linewidth=1.2)
    desc = DERIVED_QUANTITIES[name][2] if name in DERIVED_QUANTITIES else name
    ax.set_title(desc)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{name} [{unit}]" if unit else name)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    return fig


# --------------------------------------------------------------------------------------------
# Figures of one run
# --------------------------------------------------------------------------------------------


def force_figure(columns: Mapping[str, np.ndarray]) -> Figure | None:
    """Normal force measured, true and desired [N] against time; lateral forces [N].

    Args:
        columns: time-series columns of one run.

    Returns:
        The figure (axes 0: normal force, axes 1: lateral forces when logged), or None without
        force columns.
    """
    if "t" not in columns or not ("force_n" in columns or "wrench_fz" in columns):
        return None
    t = columns["t"]
    lateral = has_columns(columns, "wrench_fx", "wrench_fy")
    fig = Figure(figsize=(9, 6 if lateral else 3.8))
    axes = fig.subplots(2 if lateral else 1, 1, sharex=True, squeeze=False)[:, 0]
    ax = axes[0]
    if "wrench_fz" in columns:
        plot_in_time(ax, t, -columns["wrench_fz"], label="measured -Fz", linewidth=1.2)
    if "force_n" in columns:
        plot_in_time(ax, t, columns["force_n"], label="true Fn", linewidth=0.8, alpha=0.8)
    if "force_n_ref" in columns:
        plot_in_time(ax, t, columns["force_n_ref"], "--", label="desired Fn,ref", color="k")
    ax.set_ylabel("normal force [N]")
    ax.set_title("contact force")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(True, alpha=0.3)
    if lateral:
        ax = axes[1]
        plot_in_time(ax, t, columns["wrench_fx"], label="measured Fx", linewidth=1.0)
        plot_in_time(ax, t, columns["wrench_fy"], label="measured Fy", linewidth=1.0)
        ax.set_ylabel("lateral force [N]")
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    return fig


def _surface_footprints(spec: Any) -> list[tuple[str, np.ndarray]]:
    """Obstacle and defect footprints as closed world-XY polygons [m] at t = 0.

    Args:
        spec: the validated scenario spec (``spec.plant.surface``, ``spec.plant.obstacles``).
    """
    from wbc.model.rpy import planar_rotation, rotation_from_urdf_rpy
    from wbc.sim.obstacle import Obstacle

    surface = spec.plant.surface
    if surface is None:
        return []
    R = rotation_from_urdf_rpy(surface.rpy)
    p = np.array(surface.position, dtype=float)

    def to_world(xy: np.ndarray) -> np.ndarray:
        pts = np.column_stack([xy, np.zeros(len(xy))])
        w = pts @ R.T + p
        return np.vstack([w[:, :2], w[:1, :2]])

    out: list[tuple[str, np.ndarray]] = []
    for i, obs_spec in enumerate(spec.plant.obstacles):
        corners = Obstacle(obs_spec).corners_in_surface(0.0)
        out.append((f"obstacle {obs_spec.name or i}", to_world(corners)))
    for i, d in enumerate(surface.defects):
        hl, hw = 0.5 * d.length, 0.5 * d.width
        local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
        rot = planar_rotation(d.direction)
        out.append((f"{d.kind} {i}", to_world(local @ rot.T + np.array(d.center))))
    return out


def path_figure(columns: Mapping[str, np.ndarray], spec: Any = None) -> Figure | None:
    """Top view: the tool path against the reference [m], with obstacles and defects.

    Args:
        columns: time-series columns of one run.
        spec: the validated scenario spec, for the footprints (optional).

    Returns:
        The figure (lines labelled ``tool``, ``reference``, footprints), or None without the
        tool position columns.
    """
    if not has_columns(columns, "tool_x", "tool_y"):
        return None
    fig = Figure(figsize=(6.5, 6))
    ax = fig.add_subplot()
    if has_columns(columns, "ref_x", "ref_y"):
        ax.plot(*_thinned(columns["ref_x"], columns["ref_y"]), "--", color="k", label="reference")
    ax.plot(*_thinned(columns["tool_x"], columns["tool_y"]), label="tool", linewidth=1.2)
    ax.plot(columns["tool_x"][:1], columns["tool_y"][:1], "o", color="C0", label="start")
    if spec is not None:
        for label, poly in _surface_footprints(spec):
            color = "C3" if label.startswith("obstacle") else "C2"
            ax.fill(poly[:, 0], poly[:, 1], alpha=0.25, color=color, label=label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("tool path, top view")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


def tracking_error_figure(columns: Mapping[str, np.ndarray]) -> Figure | None:
    """Position error per axis and its norm [mm]; orientation error per angle [deg].

    Args:
        columns: time-series columns of one run.

    Returns:
        The figure (axes 0: position, axes 1: orientation when logged), or None without the
        tool and reference position columns.
    """
    norm = _position_error_norm(columns)
    if norm is None or "t" not in columns:
        return None
    t = columns["t"]
    has_angles = _orientation_error_norm(columns) is not None
    fig = Figure(figsize=(9, 6 if has_angles else 3.8))
    axes = fig.subplots(2 if has_angles else 1, 1, sharex=True, squeeze=False)[:, 0]
    ax = axes[0]
    for a in POSITION_AXES:
        plot_in_time(
            ax, t, 1e3 * (columns[f"tool_{a}"] - columns[f"ref_{a}"]), label=f"e_{a}", lw=0.9
        )
    plot_in_time(ax, t, 1e3 * norm, color="k", label="|e|", linewidth=1.2)
    ax.set_ylabel("position error [mm]")
    ax.set_title("tracking error")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(True, alpha=0.3)
    if has_angles:
        ax = axes[1]
        for a in ANGLE_AXES:
            err = np.degrees(_wrap(columns[f"tool_{a}"] - columns[f"ref_{a}"]))
            plot_in_time(ax, t, err, label=f"e_{a}", linewidth=0.9)
        ax.set_ylabel("orientation error [deg]")
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    return fig


def matching_columns(columns: Mapping[str, np.ndarray], pattern: str) -> list[str]:
    """The columns whose whole name matches the regular expression ``pattern``, in order."""
    rx = re.compile(pattern)
    return [c for c in columns if rx.fullmatch(c)]


def switching_gains_figure(columns: Mapping[str, np.ndarray]) -> Figure | None:
    r"""Solanes et al. 2018 Fig. 2-5: switching gains and sliding functions against time.

    Panels: the switching gains :math:`\overline W u^+` per axis (``u_<axis>_plus``) [m/s^2];
    the equality sliding functions :math:`\phi_{eq}` (``phi_eq_*``) [N, N m]; the inequality
    functions :math:`\phi_{in}` (``phi_in_*``) [N] with the activity ``active_in_*`` shaded.

    Args:
        columns: time-series columns of one run.

    Returns:
        The figure, or None when the run has no switching-gain columns.
    """
    gains = matching_columns(columns, r"u_\w+_plus")
    if not gains or "t" not in columns:
        return None
    t = columns["t"]
    phi_eq = matching_columns(columns, r"phi_eq_\w+")
    phi_in = matching_columns(columns, r"phi_in_\w+")
    panels = [("switching gain W u+ [m/s^2]", gains)]
    if phi_eq:
        panels.append(("phi_eq [N, N m]", phi_eq))
    if phi_in:
        panels.append(("phi_in [N]", phi_in))
    fig = Figure(figsize=(9, 2.6 * len(panels) + 0.6))
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (ylabel, names) in zip(axes, panels, strict=True):
        for n in names:
            plot_in_time(ax, t, columns[n], label=n, linewidth=1.0)
        ax.set_ylabel(ylabel)
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(True, alpha=0.3)
        if names is phi_in:
            for n in matching_columns(columns, r"active_in_\w+"):
                active = np.asarray(columns[n]) > 0.5
                if np.any(active):
                    ax.fill_between(
                        t, 0, 1, where=active, alpha=0.12, transform=ax.get_xaxis_transform()
                    )
    axes[0].set_title("adaptive switching gains (Solanes et al. 2018, Fig. 2-5)")
    axes[-1].set_xlabel("t [s]")
    return fig


def build_figures(columns: Mapping[str, np.ndarray], spec: Any = None) -> dict[str, Figure]:
    """Every registered figure the run's columns allow (:data:`FIGURES`, packs' included).

    Args:
        columns: time-series columns of one run.
        spec: the validated scenario spec (for the footprints in the top view), optional.

    Returns:
        File stem -> figure, only for figures whose columns exist, by name.
    """
    out = {}
    for name, make in FIGURES.items():
        fig = make(columns, spec)
        if fig is not None:
            out[name] = fig
    return out


def _columns_only(make: Callable[[Mapping[str, np.ndarray]], Figure | None]) -> RunFigure:
    def figure(columns: Mapping[str, np.ndarray], spec: Any = None) -> Figure | None:
        return make(columns)

    figure.__doc__ = make.__doc__
    return figure


FIGURES.register("force")(_columns_only(force_figure))
FIGURES.register("path")(path_figure)
FIGURES.register("tracking_error")(_columns_only(tracking_error_figure))
FIGURES.register("switching_gains")(_columns_only(switching_gains_figure))


def write_figures(out_dir: Path, record: Any) -> None:
    """Write the run's figures as PNG files into its run directory (a run artifact writer).

    Args:
        out_dir: the run directory.
        record: the :class:`wbc.runs.runner.RunRecord` of the run (its columns and scenario).
    """
    columns = record.columns
    if not columns or "t" not in columns or len(columns["t"]) == 0:
        return
    for name, fig in build_figures(columns, record.scenario.spec).items():
        _save(fig, Path(out_dir) / f"{name}.png")
