"""A run's time series as MCAP (``timeseries.mcap``), for Foxglove and PlotJuggler.

The same values as ``timeseries.parquet``, one message per control tick on each of a few
channels, one channel per part of the loop (:data:`PARTS`): what was measured, the reference,
the command, the tasks' own quantities, the solver, the timings, the contact's truth and, on a
robot, the hardware loop's periods. Every channel is JSON-encoded with a JSON Schema whose
properties are the part's columns, each carrying the unit and meaning its writer declared
(:class:`wbc.core.timeseries.Column`). The tool's pose is also written as a transform, parent frame
``world``, child frame ``tool``, in the ``foxglove.FrameTransform`` schema, so that a 3D panel
shows the tool moving.

Conventions:

- the log time (and publish time) of a tick's messages is its time ``t`` in nanoseconds;
- a value is written as JSON's shortest round-trip text of the float64 (exact when read back);
  JSON has no NaN or infinity: a non-finite value (a command not computed, the first tick's
  plant cost) is left out of its message, so a plot shows no sample there;
- a column whose name has dots is a nested field (``taskcmd_force.z`` is the field ``z`` of the
  object ``taskcmd_force``), so that its path in Foxglove (``/wbc/tasks.taskcmd_force.z``) is
  the column's name; PlotJuggler shows it as ``/wbc/tasks/taskcmd_force/z``;
- the rotation of the transform is the quaternion of ``R = Rx(roll) Ry(pitch) Rz(yaw)``, the
  convention of the logged tool angles (Solanes eq. 4, :func:`wbc.model.rpy.rotation_from_rpy`).

The ``mcap`` package is an extra (``pip install 'wbc[mcap]'``), imported only when a log is
written.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wbc.core.errors import WbcError
from wbc.core.timeseries import TimeSeries

if TYPE_CHECKING:
    from wbc.runs.runner import RunRecord

__all__ = [
    "MCAP_FILE",
    "PARTS",
    "TRANSFORM_TOPIC",
    "Part",
    "check_mcap_installed",
    "quaternion_from_rpy",
    "split_columns",
    "write_mcap",
    "write_run_mcap",
]

MCAP_FILE = "timeseries.mcap"
"""The log's file name in a run directory, beside ``timeseries.parquet``."""

TIME_COLUMN = "t"
"""The column of the tick's time [s]; it is in every part's messages."""

TRANSFORM_TOPIC = "/tf"
"""The topic of the tool's transform (``foxglove.FrameTransform``)."""

WORLD_FRAME, TOOL_FRAME = "world", "tool"
"""The transform's parent and child frame names."""


@dataclass(frozen=True)
class Part:
    """One channel of the log: the columns a part of the loop writes.

    Attributes:
        name: the part (``measurement``...); the topic is ``/wbc/<name>``.
        meaning: one line saying what it holds.
        pattern: the columns it takes (a regular expression over the whole name); the parts
            are tried in the order of :data:`PARTS`, and the last takes what no other took.
        unit: also takes any column of this unit (the timings, in ``us``).
    """

    name: str
    meaning: str
    pattern: str | None = None
    unit: str | None = None

    @property
    def topic(self) -> str:
        """The channel's topic."""
        return f"/wbc/{self.name}"

    def takes(self, name: str, unit: str) -> bool:
        """Whether the column ``name`` of unit ``unit`` belongs to this part."""
        by_name = self.pattern is not None and re.fullmatch(self.pattern, name) is not None
        return by_name or (self.unit is not None and unit == self.unit)


PARTS = (
    Part(
        "measurement",
        "what the controller read: joints, the tool pose from them, the wrench, the sensor's flags",
        r"tool_.*|q\d+|qd\d+|wrench_.*|sensor_fault",
    ),
    Part("reference", "the path reference and the desired normal force", r"ref_.*|force_n_ref"),
    Part("command", "the joint command sent to the plant", r"cmd\d+"),
    Part(
        "solver",
        "the solver's residuals per level, the hard rows' violation, its status",
        r"res_eq_\d+|res_in_\d+|hard_violation|solver_ok|solver_relaxed",
    ),
    Part(
        "hardware",
        "the hardware loop's periods, deadlines and link (wbc.hw)",
        r"hw_.*",
    ),
    Part("timing", "the controller's and the plant's cost of the tick [us]", unit="us"),
    Part("contact_truth", "the simulator's true contact force and wrench", r"force_n|true_.*"),
    Part(
        "tasks",
        "the tasks' errors, their rows of the command, their states and the updaters' (and "
        "any column no other part takes)",
    ),
)
"""The channels, in the order a column is matched against them (the last takes the rest)."""


def split_columns(columns: TimeSeries) -> dict[Part, list[str]]:
    """The columns of each part (:data:`PARTS`), in their order in ``columns``; ``t`` in none.

    Parts that take no column are left out.
    """
    out: dict[Part, list[str]] = {}
    for name in columns:
        if name == TIME_COLUMN:
            continue
        unit = columns.unit(name)
        part = next((p for p in PARTS[:-1] if p.takes(name, unit)), PARTS[-1])
        out.setdefault(part, []).append(name)
    return {p: out[p] for p in PARTS if p in out}


def quaternion_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """The unit quaternion ``(x, y, z, w)`` of ``R = Rx(roll) Ry(pitch) Rz(yaw)``.

    Args:
        rpy: angles [rad], shape (..., 3).

    Returns:
        Shape (..., 4): the product of the three half-angle quaternions, ``q_x q_y q_z``.
    """
    half = 0.5 * np.asarray(rpy, dtype=float)
    c, s = np.cos(half), np.sin(half)
    ca, cb, cc = c[..., 0], c[..., 1], c[..., 2]
    sa, sb, sc = s[..., 0], s[..., 1], s[..., 2]
    return np.stack(
        [
            sa * cb * cc + ca * sb * sc,
            ca * sb * cc - sa * cb * sc,
            sa * sb * cc + ca * cb * sc,
            ca * cb * cc - sa * sb * sc,
        ],
        axis=-1,
    )


def _field_path(name: str) -> list[str]:
    """The keys of a column's field in a message: its name split at the dots."""
    return name.split(".")


def _field_clash(name: str) -> WbcError:
    return WbcError(
        f"column {name!r} cannot be a field of the MCAP log: another column's name is the "
        "object that would hold it, or a field inside it"
    )


def _part_schema(part: Part, names: list[str], columns: TimeSeries) -> dict[str, Any]:
    """The JSON Schema of a part's messages: ``t`` and its columns, each with its unit.

    Raises:
        WbcError: a column would be both a number and the object of another one's field.
    """
    root: dict[str, Any] = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"wbc.{part.name}",
        "description": part.meaning,
        "type": "object",
        "properties": {},
        "required": [TIME_COLUMN],
    }
    for name in [TIME_COLUMN, *names]:
        *parents, leaf = _field_path(name)
        node = root
        for key in parents:
            node = node["properties"].setdefault(key, {"type": "object", "properties": {}})
            if node["type"] != "object":
                raise _field_clash(name)
        if leaf in node["properties"]:
            raise _field_clash(name)
        unit, meaning = columns.unit(name), columns.meanings.get(name, "")
        node["properties"][leaf] = {
            "type": "number",
            "description": f"{meaning} [{unit}]" if unit else meaning,
            "unit": unit,
        }
    return root


def _vector_schema(axes: str, what: str) -> dict[str, Any]:
    return {
        "type": "object",
        "description": what,
        "properties": {a: {"type": "number"} for a in axes},
        "required": list(axes),
    }


FRAME_TRANSFORM_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "foxglove.FrameTransform",
    "description": "the pose of a child frame in its parent frame",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "description": "time of the transform",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
            },
            "required": ["sec", "nsec"],
        },
        "parent_frame_id": {"type": "string", "description": "the parent frame"},
        "child_frame_id": {"type": "string", "description": "the child frame"},
        "translation": _vector_schema("xyz", "the child's origin in the parent frame [m]"),
        "rotation": _vector_schema("xyzw", "the child's orientation in the parent frame"),
    },
    "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
}
"""The JSON Schema of Foxglove's ``FrameTransform`` message (its fields, written out here)."""

TOOL_POSE_COLUMNS = tuple(f"tool_{k}" for k in ("x", "y", "z", "roll", "pitch", "yaw"))
"""The columns of the tool's pose in world: position [m], angles [rad] (Solanes eq. 4)."""


def _message(paths: list[list[str]], values: np.ndarray) -> dict[str, Any]:
    """A part's message: each finite value at its field's path (non-finite ones left out)."""
    msg: dict[str, Any] = {}
    for path, v in zip(paths, values.tolist(), strict=True):
        if not math.isfinite(v):
            continue
        node = msg
        for key in path[:-1]:
            node = node.setdefault(key, {})
        node[path[-1]] = v
    return msg


def _nanoseconds(t: float) -> int:
    return round(t * 1e9)


def check_mcap_installed() -> None:
    """Raise one line saying what to install when the ``mcap`` package is missing.

    Raises:
        WbcError: ``mcap`` cannot be imported.
    """
    try:
        import mcap.writer  # noqa: F401
    except ImportError:
        raise WbcError(
            f"writing {MCAP_FILE} needs the mcap package: pip install 'wbc[mcap]'"
        ) from None


def _transform_message(ns: int, pose: np.ndarray, quat: np.ndarray) -> bytes:
    """The tool's ``foxglove.FrameTransform`` at time ``ns`` [ns] (pose: x, y, z [m]...)."""
    sec, nsec = divmod(ns, 1_000_000_000)
    x, y, z = pose[:3].tolist()
    qx, qy, qz, qw = quat.tolist()
    msg = {
        "timestamp": {"sec": sec, "nsec": nsec},
        "parent_frame_id": WORLD_FRAME,
        "child_frame_id": TOOL_FRAME,
        "translation": {"x": x, "y": y, "z": z},
        "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
    }
    return json.dumps(msg).encode()


def write_mcap(
    path: str | Path, columns: TimeSeries, metadata: Mapping[str, str] | None = None
) -> None:
    """Write the time series to ``path`` as MCAP (see the module's conventions).

    Args:
        path: the file to write.
        columns: the run's time series, with its units and meanings; it needs ``t`` [s].
        metadata: written as the file's ``wbc`` metadata record (scenario, solver...).

    Raises:
        WbcError: ``mcap`` is missing, or the series has no time column.
    """
    check_mcap_installed()
    from mcap.writer import Writer

    if TIME_COLUMN not in columns:
        raise WbcError(f"{path}: the time series has no {TIME_COLUMN!r} column to time the log")
    t = np.asarray(columns[TIME_COLUMN], dtype=float)
    pose = quat = None  # the tool's pose and its quaternion per tick, when recorded
    if all(c in columns for c in TOOL_POSE_COLUMNS):
        pose = np.column_stack([columns[c] for c in TOOL_POSE_COLUMNS])
        quat = quaternion_from_rpy(pose[:, 3:])
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="wbc")
        if metadata:
            writer.add_metadata("wbc", {k: str(v) for k, v in metadata.items()})
        channels = []  # (channel id, its fields' paths, its values: one row per tick)
        for part, names in split_columns(columns).items():
            schema = json.dumps(_part_schema(part, names, columns)).encode()
            sid = writer.register_schema(f"wbc.{part.name}", "jsonschema", schema)
            cid = writer.register_channel(part.topic, "json", sid, {"part": part.name})
            values = np.column_stack([t] + [columns[n] for n in names]).astype(float)
            channels.append((cid, [_field_path(n) for n in [TIME_COLUMN, *names]], values))
        if pose is not None:
            schema = json.dumps(FRAME_TRANSFORM_SCHEMA).encode()
            sid = writer.register_schema("foxglove.FrameTransform", "jsonschema", schema)
            tf = writer.register_channel(TRANSFORM_TOPIC, "json", sid)
        for k, tk in enumerate(t.tolist()):
            if not math.isfinite(tk):
                continue
            ns = _nanoseconds(tk)
            for cid, paths, values in channels:
                data = json.dumps(_message(paths, values[k]))
                writer.add_message(cid, ns, data.encode(), ns, sequence=k)
            if pose is not None and quat is not None and np.all(np.isfinite(pose[k])):
                writer.add_message(tf, ns, _transform_message(ns, pose[k], quat[k]), ns, k)
        writer.finish()


def write_run_mcap(folder: Path, record: RunRecord) -> None:
    """Write a run's ``timeseries.mcap`` into its run directory ``folder``.

    What :func:`wbc.viz.artifacts.write_run` calls when given it (``also=[write_run_mcap]``).
    """
    from wbc import __version__

    metadata = {
        "scenario": record.scenario.name,
        "solver": record.solver,
        "wbc_version": __version__,
        "stop": record.stop_reason or "",
    }
    write_mcap(Path(folder) / MCAP_FILE, record.columns, metadata)
