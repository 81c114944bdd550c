"""Gierlak (2021) Fig. 14 in every ``wbc sweep`` of the ``cooperative_force`` task.

``fig14.png`` and ``fig14.csv``: the height of point D [m] and the normal force [N] against time,
one curve per variant (the paper's Fig. 14 for a ``w_delta`` sweep). Registered in
:data:`wbc.studies.registry.SWEEP_FIGURES`: a sweep writes it when its runs have the columns.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from wbc.studies.registry import SWEEP_FIGURES, SweepFigure

FIG14_COLUMNS = (("z_d", "m", "height of point D, z_D"), ("force_en", "N", "normal force F_en"))
"""Columns of Fig. 14 (logged by ``cooperative_force``): name, unit, description."""

FIG14_CSV_RATE_HZ = 100.0
"""Sample rate of ``fig14.csv`` [Hz] (the runs are decimated to it)."""


def write_fig14(runs: Mapping[str, Mapping[str, np.ndarray]], out: Path) -> list[Path]:
    """Gierlak (2021) Fig. 14: ``z_D`` [m] and ``F_en`` [N] against time, one curve per run.

    Writes ``fig14.png`` (two panels, z_D in mm) and ``fig14.csv`` (``t`` [s] and one column
    ``z_d[<label>]`` [m] and ``force_en[<label>]`` [N] per run, decimated to
    :data:`FIG14_CSV_RATE_HZ`; runs on another time grid are interpolated onto the first's).

    Args:
        runs: label -> columns; runs without the Fig. 14 columns are left out.
        out: destination folder.

    Returns:
        The files written (none when no run has the columns).
    """
    names = [c for c, _, _ in FIG14_COLUMNS]
    usable = {k: c for k, c in runs.items() if "t" in c and all(n in c for n in names)}
    if not usable:
        return []
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    ax_z, ax_f = fig.subplots(2, 1, sharex=True)
    for label, c in usable.items():
        ax_z.plot(c["t"], 1e3 * np.asarray(c["z_d"]), label=label, linewidth=1.1)
        ax_f.plot(c["t"], c["force_en"], label=label, linewidth=1.1)
    ax_z.set_ylabel("$z_D$ [mm]")
    ax_z.set_title("influence of the co-operation gain (Gierlak 2021, Fig. 14)")
    ax_f.set_ylabel("$F_{en}$ [N]")
    ax_f.set_xlabel("t [s]")
    for ax in (ax_z, ax_f):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    png = out / "fig14.png"
    fig.savefig(png, dpi=120)
    first = next(iter(usable.values()))
    t0 = np.asarray(first["t"], dtype=float)
    step = max(1, round(1.0 / (FIG14_CSV_RATE_HZ * np.median(np.diff(t0))))) if t0.size > 1 else 1
    t = t0[::step]
    header = ["t"]
    data = [t]
    for label, c in usable.items():
        tc = np.asarray(c["t"], dtype=float)
        for n in names:
            header.append(f"{n}[{label}]")
            data.append(np.interp(t, tc, np.asarray(c[n], dtype=float), right=np.nan))
    path = out / "fig14.csv"
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(np.column_stack(data).tolist())
    return [png, path]


@SWEEP_FIGURES.register("gierlak2021_fig14")
class Fig14(SweepFigure):
    """Fig. 14 of a sweep (:func:`write_fig14`); its columns are overlaid too."""

    quantities = tuple(c for c, _, _ in FIG14_COLUMNS)

    def write(self, runs: Mapping[str, Mapping[str, np.ndarray]], out: Path) -> list[Path]:
        """``fig14.png`` and ``fig14.csv`` of the runs that have the columns."""
        return write_fig14(runs, out)
