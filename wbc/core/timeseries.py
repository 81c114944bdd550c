"""The per-tick time series: columns declared once by their writers, one preallocated array.

Whoever writes a value declares it: the simulator, the controller, every task and every updater
declare their columns (name, unit, meaning) once, at build time, as :class:`Column` values, and
write one row per control tick into the slice of the run's array that the :class:`Recorder` gave
them. A column has exactly one writer (two writers declaring the same name is a build error), the
recorder allocates the run's array once, and the units written to Parquet come from the
declarations.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from wbc.core.errors import WbcError


@dataclass(frozen=True)
class Column:
    """One column of the time series.

    Attributes:
        name: column name (``force_n``, ``q3``, ``u_z_plus``...).
        unit: its unit (``N``, ``rad/s``, ``-`` for a pure number).
        meaning: one line saying what it is, with its frame.
    """

    name: str
    unit: str
    meaning: str


class ColumnWriter(Protocol):
    """Anything that writes columns: declares them once, then fills one row per tick."""

    def columns(self) -> Sequence[Column]:
        """The columns it writes, in the order of :meth:`write_columns`."""

    def write_columns(self, row: np.ndarray) -> None:
        """Write this tick's values into ``row`` (one entry per declared column)."""


class TimeSeries(dict):
    """Column name -> values (float arrays), carrying each column's unit.

    Attributes:
        units: column name -> unit.
        meanings: column name -> meaning.
    """

    def __init__(
        self,
        columns: Mapping[str, np.ndarray] | None = None,
        units: Mapping[str, str] | None = None,
        meanings: Mapping[str, str] | None = None,
    ):
        super().__init__(columns or {})
        self.units: dict[str, str] = dict(units or {})
        self.meanings: dict[str, str] = dict(meanings or {})

    def unit(self, name: str) -> str:
        """The unit of ``name`` ('' if undeclared)."""
        return self.units.get(name, "")


PREALLOCATED_ROWS = 1 << 17
"""Most rows a recorder allocates before they are written (131 s of ticks at 1 kHz); a longer
run grows its array as it goes, so that building a long run takes no memory yet."""


class Recorder:
    """One preallocated ``(n_ticks, n_columns)`` array filled by index, a row per tick.

    Args:
        writers: ``(label, writer)`` pairs; the label names the writer in messages
            (``task 'force'``, ``simulator``); their columns must be distinct.
        n_ticks: rows to allocate (the run's number of control ticks), at most
            :data:`PREALLOCATED_ROWS`.

    Raises:
        WbcError: a column declared by two writers.
    """

    def __init__(self, writers: Iterable[tuple[str, ColumnWriter]], n_ticks: int):
        self._writers: list[tuple[ColumnWriter, slice]] = []
        self.declared: list[Column] = []
        owner: dict[str, str] = {}
        for label, w in writers:
            cols = list(w.columns())
            for c in cols:
                if c.name in owner:
                    raise WbcError(
                        f"column {c.name!r} is declared by both {owner[c.name]} and {label}: "
                        "give one of them another name"
                    )
                owner[c.name] = label
            start = len(self.declared)
            self.declared += cols
            if cols:
                self._writers.append((w, slice(start, start + len(cols))))
        rows = min(max(int(n_ticks), 0), PREALLOCATED_ROWS)
        self.data = np.full((rows, len(self.declared)), np.nan)
        self.rows = 0

    def __len__(self) -> int:
        return self.rows

    def write(self, k: int) -> None:
        """Fill row ``k`` from every writer (rows are written in order, from 0).

        A run stepped past the rows allocated (a notebook that keeps stepping) doubles them.
        """
        if k >= self.data.shape[0]:
            grown = np.full((max(2 * self.data.shape[0], k + 1), self.data.shape[1]), np.nan)
            grown[: self.data.shape[0]] = self.data
            self.data = grown
        row = self.data[k]
        for w, sl in self._writers:
            w.write_columns(row[sl])
        self.rows = k + 1

    def columns(self) -> TimeSeries:
        """The rows written so far, column by column (copies), with their units."""
        data = self.data[: self.rows]
        return TimeSeries(
            {c.name: data[:, i].copy() for i, c in enumerate(self.declared)},
            {c.name: c.unit for c in self.declared},
            {c.name: c.meaning for c in self.declared},
        )


def write_parquet(path: Path, columns: TimeSeries) -> None:
    """Write the columns to Parquet; each field's metadata carries its unit and meaning."""
    import pyarrow as pa  # here, not at import: 0.15 s that validate does not need
    import pyarrow.parquet as pq

    fields = [
        pa.field(
            k,
            pa.float64(),
            metadata={"unit": columns.unit(k), "meaning": columns.meanings.get(k, "")},
        )
        for k in columns
    ]
    arrays = [pa.array(np.asarray(v, dtype=float)) for v in columns.values()]
    pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), path)


def read_parquet(path: str | Path) -> TimeSeries:
    """Read a run's time series as column -> array, with the units of the file."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    units, meanings = {}, {}
    for f in table.schema:
        meta = {k.decode(): v.decode() for k, v in (f.metadata or {}).items()}
        units[f.name] = meta.get("unit", "")
        meanings[f.name] = meta.get("meaning", "")
    return TimeSeries(
        {name: table.column(name).to_numpy() for name in table.column_names}, units, meanings
    )
