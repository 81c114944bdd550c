"""The per-tick time series: one row per control tick, named columns with units."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

UNITS: list[tuple[str, str, str]] = [
    (r"t", "s", "time of the control tick"),
    (r"tool_(x|y|z)", "m", "tool origin in world"),
    (r"tool_(roll|pitch|yaw)", "rad", "tool orientation, Rx Ry Rz angles (Solanes eq. 4)"),
    (r"ref_(x|y|z)", "m", "reference tool position in world"),
    (r"ref_(roll|pitch|yaw)", "rad", "reference tool orientation"),
    (r"force_n", "N", "true normal contact force (0 in free space)"),
    (r"force_n_ref", "N", "desired normal force magnitude"),
    (r"true_f(x|y|z)", "N", "true contact force on the tool, tool frame"),
    (r"true_t(x|y|z)", "N m", "true contact torque on the tool about its origin, tool frame"),
    (r"wrench_f(x|y|z)", "N", "measured force on the tool, tool frame"),
    (r"wrench_t(x|y|z)", "N m", "measured torque on the tool, tool frame"),
    (r"q\d+", "rad", "joint position"),
    (r"qd\d+", "rad/s", "joint velocity"),
    (r"cmd\d+", "rad/s^2 | N m", "command: joint acceleration or torque (formulation)"),
    (r"res_eq_\d+", "task unit", "norm of the equality residual of level k"),
    (r"res_in_\d+", "task unit", "norm of the inequality violation of level k"),
    (r"hard_violation", "-", "norm of the violation of the hard constraints"),
    (r"(snapshot|tasks|solve|tick)_us", "us", "controller computation time of the tick"),
    (r"plant_step_us", "us", "mean cost of one plant step (dynamics, contact, sensor) in the tick"),
    (r"solver_ok", "-", "1 if the solver succeeded"),
]


def unit_of(column: str) -> str:
    """The documented unit of a column ('' if undocumented)."""
    for pattern, unit, _ in UNITS:
        if re.fullmatch(pattern, column):
            return unit
    return ""


class TimeSeriesLog:
    """Rows appended per tick; columns as float arrays at the end."""

    def __init__(self) -> None:
        self._rows: list[dict[str, float]] = []
        self.units: dict[str, str] = {}

    def __len__(self) -> int:
        return len(self._rows)

    def append(self, row: dict[str, float]) -> None:
        """Add one tick."""
        self._rows.append(row)

    def set_last(self, name: str, value: float) -> None:
        """Add a value to the last row (for quantities known only after the plant steps)."""
        self._rows[-1][name] = value

    def columns(self) -> dict[str, np.ndarray]:
        """Column name -> values; a column missing at some ticks is NaN there."""
        names: dict[str, None] = {}
        for r in self._rows:
            for k in r:
                names.setdefault(k, None)
        return {
            k: np.array([float(r.get(k, np.nan)) for r in self._rows], dtype=float) for k in names
        }

    def write_parquet(self, path: Path, columns: dict[str, np.ndarray] | None = None) -> None:
        """Write the columns to Parquet; each field's metadata carries its unit."""
        columns = self.columns() if columns is None else columns
        fields = [
            pa.field(k, pa.float64(), metadata={"unit": self.units.get(k, unit_of(k))})
            for k in columns
        ]
        table = pa.Table.from_arrays([pa.array(v) for v in columns.values()],
                                     schema=pa.schema(fields))  # fmt: skip
        pq.write_table(table, path)


def read_parquet(path: str | Path) -> dict[str, np.ndarray]:
    """Read a run's time series as column -> array."""
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}
