"""Recorded runs: ``replay.html`` (self-contained meshcat animation) and replays from a run folder.

:func:`write_replay` is the run artifact writer called for every run directory: it builds the
:class:`~wbc.viz.scene.Scene` of the run into a recording visualizer (no server), adds the
recorded motion as a meshcat animation (the robot, the tool, the force arrows, moving surfaces
and obstacles) and the tool's trail, and writes one HTML page that plays in any browser from the
file. Animation time equals simulated time; frames are the control ticks, thinned to at most
:data:`MAX_REPLAY_FPS` frames per simulated second and at most :data:`MAX_REPLAY_FRAMES` frames
in all (a long run gets a coarser animation, not a page and a memory that grow with its length).

:func:`load_run` reads a run directory back (scenario, time series) so ``wbc view RUN_DIR`` can
stream it to a live viewer (:func:`stream_run`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.core.errors import WbcError
from wbc.viz.recorder import recording_visualizer
from wbc.viz.scene import Scene, frame_from_columns

__all__ = [
    "MAX_REPLAY_FPS",
    "MAX_REPLAY_FRAMES",
    "RecordedRun",
    "RunDirectoryError",
    "frame_stride",
    "load_run",
    "replay_html",
    "stream_run",
    "write_replay",
]

MAX_REPLAY_FPS = 20.0
"""Most animation frames per simulated second in ``replay.html`` [1/s]."""

MAX_REPLAY_FRAMES = 6000
"""Most animation frames of one ``replay.html`` (five minutes at :data:`MAX_REPLAY_FPS`): each
frame costs about 1 kB of page and 7 kB of memory while the page is built, so a one-hour run at
the full rate (60,000 frames at 50 Hz) would take about half a gigabyte for its replay alone."""

REPLAY_FILE = "replay.html"


class RunDirectoryError(WbcError):
    """A run directory is missing or lacks a file a replay needs.

    Attributes:
        path: the directory given.
        missing: the file that is missing ('' if the directory itself is).
    """

    def __init__(self, path: str | Path, missing: str = ""):
        self.path = str(path)
        self.missing = missing
        if missing:
            msg = f"{path}: not a run directory (no {missing}; `wbc run` writes one)"
        else:
            msg = f"{path}: no such run directory or scenario"
        super().__init__(msg)


class _TrackNode:
    """Collects one node's animated values (the interface of a meshcat animation frame)."""

    __slots__ = ("matrices", "owner", "path", "props")

    def __init__(self, owner: _TrackRecorder, path: str):
        self.owner = owner
        self.path = path
        self.matrices: list[tuple[float, np.ndarray]] = []
        self.props: dict[str, tuple[str, list]] = {}

    def set_transform(self, matrix: np.ndarray) -> None:
        self.matrices.append((self.owner.time, np.asarray(matrix, dtype=float)))

    def set_property(self, name: str, jstype: str, value: Any) -> None:
        self.props.setdefault(name, (jstype, []))[1].append((self.owner.time, value))


class _TrackRecorder:
    """Records animation tracks per node path, then lowers them to meshcat's animation format.

    Equivalent to ``meshcat.animation.Animation`` for what the scene draws, but it keeps raw
    arrays and converts them once (rotations to quaternions in one pass), and its result is
    embedded as JSON: a 40 s run is thousands of keys per node.
    """

    def __init__(self, root: str):
        self.root = root
        self.time = 0.0
        self.nodes: dict[str, _TrackNode] = {}

    def __getitem__(self, path: str) -> _TrackNode:
        full = path if path.startswith("/") else f"{self.root}/{path}"
        node = self.nodes.get(full)
        if node is None:
            node = self.nodes[full] = _TrackNode(self, full)
        return node

    def lower(self, fps: float) -> list[dict[str, Any]]:
        """The animations of ``set_animation`` in compact form (times in frames of ``fps``).

        Each track has ``times`` and flat ``values`` with ``stride`` numbers per key instead of
        meshcat's list of ``keys``; ``times`` equal to an earlier track's are
        ``{"times_of": [animation, track]}`` (see :func:`wbc.viz.recorder.expand_tracks`).
        """
        out: list[dict[str, Any]] = []
        seen: dict[tuple[float, ...], list[int]] = {}

        def timed(times: list[float]) -> list[float] | dict[str, list[int]]:
            # a key-time list equal to an earlier track's is written once (most tracks share
            # the frame times): "times_of" names that track [animation, track]
            key = tuple(times)
            if key in seen:
                return {"times_of": seen[key]}
            seen[key] = [len(out), len(tracks)]
            return times

        for path, node in self.nodes.items():
            tracks: list[dict[str, Any]] = []
            if node.matrices:
                times = (np.array([t for t, _ in node.matrices]) * fps).round(6).tolist()
                Ms = np.array([m for _, m in node.matrices])
                pos = Ms[:, :3, 3].round(6).ravel().tolist()
                quat = np.array([pin.Quaternion(M[:3, :3]).coeffs() for M in Ms])  # x, y, z, w
                tracks.append(_track(".position", "vector3", timed(times), pos, 3))
                tracks.append(_track(".quaternion", "quaternion", timed(times), quat.round(6), 4))
            for name, (jstype, keys) in node.props.items():
                times = (np.array([t for t, _ in keys]) * fps).round(6).tolist()
                values = [v for _, v in keys]
                stride = len(values[0]) if isinstance(values[0], list | tuple) else 0
                flat = np.ravel(values).tolist() if stride else values
                tracks.append(_track(f".{name}", jstype, timed(times), flat, stride))
            clip = {"fps": fps, "name": "default", "tracks": tracks}
            out.append({"path": path, "clip": clip})
        return out


def _track(name: str, jstype: str, times: Any, values: Any, stride: int) -> dict[str, Any]:
    flat = values.ravel().tolist() if isinstance(values, np.ndarray) else values
    return {"name": name, "type": jstype, "times": times, "values": flat, "stride": stride}


def frame_stride(t: np.ndarray, max_fps: float = MAX_REPLAY_FPS) -> int:
    """Every how many rows a frame is kept so that frames are at most ``max_fps`` per second.

    Args:
        t: time column [s] (uniform steps).
        max_fps: most frames per simulated second [1/s].
    """
    if t.size < 2:
        return 1
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        return 1
    return max(1, math.ceil((1.0 / dt) / max_fps - 1e-9))


def _tool_positions(scene: Scene, columns: Mapping[str, np.ndarray], nq: int) -> np.ndarray:
    if all(f"tool_{a}" in columns for a in "xyz"):
        return np.column_stack([columns[f"tool_{a}"] for a in "xyz"])
    rows = len(columns["t"])
    return np.array(
        [scene.tool_transform(frame_from_columns(columns, i, nq).q)[:3, 3] for i in range(rows)]
    )


def replay_html(
    scene: Scene,
    columns: Mapping[str, np.ndarray],
    max_fps: float = MAX_REPLAY_FPS,
    title: str = "wbc replay",
) -> tuple[str, dict[str, Any]]:
    """The self-contained replay page of a recorded run.

    Args:
        scene: the run's scene.
        columns: the run's time series (``t``, ``q1..qN``, wrench and force columns).
        max_fps: most animation frames per simulated second [1/s].
        title: page title.

    Returns:
        ``(html, info)``; ``info`` has ``frames`` (number of animation frames), ``fps`` (frames
        per simulated second), ``duration`` [s] and ``window`` (the recording, for inspection).

    Raises:
        WbcError: the columns lack ``t`` or the joint positions.
    """
    nq = scene.robot.nq
    needed = ["t"] + [f"q{k + 1}" for k in range(nq)]
    missing = [c for c in needed if c not in columns]
    if missing:
        raise WbcError(f"cannot replay: the time series lacks the columns {missing}")
    t = np.asarray(columns["t"], dtype=float)
    finite = np.all(np.isfinite(np.column_stack([columns[c] for c in needed])), axis=1)
    rows = np.flatnonzero(finite)
    vis, window = recording_visualizer()
    scene.build(vis)
    if rows.size == 0:
        return window.html(title), {"frames": 0, "fps": 0.0, "duration": 0.0, "window": window}
    stride = max(frame_stride(t[rows], max_fps), math.ceil(rows.size / MAX_REPLAY_FRAMES))
    rows = rows[::stride]
    dt = float(np.median(np.diff(t[finite]))) if finite.sum() > 1 else 1.0
    fps = 1.0 / (dt * stride)
    trail = _tool_positions(scene, columns, nq)[finite]
    scene.draw_trail(vis, trail)
    first = frame_from_columns(columns, int(rows[0]), nq)
    scene.draw(vis, first)  # the still scene before the animation starts
    tracks = _TrackRecorder("/meshcat")
    t0 = float(t[rows[0]])
    for row in rows:
        # frame numbers are time x fps, so animation time is simulated time
        tracks.time = float(t[row]) - t0
        scene.draw(tracks, frame_from_columns(columns, int(row), nq), animated=True)
    window.set_animation_data(tracks.lower(fps), play=True, repetitions=1)
    info = {
        "frames": int(rows.size),
        "fps": fps,
        "duration": float(t[rows[-1]] - t0),
        "window": window,
    }
    return window.html(title), info


def write_replay(out_dir: Path, record: Any) -> None:
    """Write ``replay.html`` into a run directory (a run artifact writer).

    Args:
        out_dir: the run directory.
        record: the :class:`wbc.runs.runner.RunRecord` of the run (its robot, scenario, path and
            columns).
    """
    columns = record.columns
    if not columns or "t" not in columns or len(columns["t"]) == 0:
        return
    scene = Scene(record.robot, record.scenario.spec, record.path)
    html, _ = replay_html(scene, columns, title=f"wbc replay: {record.scenario.name}")
    (Path(out_dir) / REPLAY_FILE).write_text(html, encoding="utf-8")


@dataclass
class RecordedRun:
    """A finished run read back from its directory.

    Attributes:
        path: the run directory.
        scenario: the resolved scenario it ran.
        columns: its time series.
    """

    path: Path
    scenario: Any
    columns: dict[str, np.ndarray]


def load_run(path: str | Path) -> RecordedRun:
    """Read a run directory (``scenario.yaml``, ``timeseries.parquet``).

    Raises:
        RunDirectoryError: the directory or one of the files is missing.
    """
    from wbc.core.timeseries import read_parquet
    from wbc.runs.scenario import load_scenario

    run_dir = Path(path)
    if not run_dir.is_dir():
        raise RunDirectoryError(run_dir)
    for name in ("scenario.yaml", "timeseries.parquet"):
        if not (run_dir / name).is_file():
            raise RunDirectoryError(run_dir, name)
    scenario = load_scenario(run_dir / "scenario.yaml")
    return RecordedRun(run_dir, scenario, read_parquet(run_dir / "timeseries.parquet"))


def stream_run(
    view: Any,
    run: RecordedRun,
    scene: Scene,
    should_stop: Callable[[], bool] | None = None,
) -> int:
    """Stream a recorded run to a :class:`~wbc.viz.live.LiveView` at the view's speed.

    Args:
        view: the live view (its ``draw_frame(scene, state)`` paces and draws).
        run: the recorded run.
        scene: its scene.
        should_stop: polled between rows; True stops early.

    Returns:
        The number of rows streamed.
    """
    nq = scene.robot.nq
    cols = run.columns
    n = len(cols.get("t", ()))
    streamed = 0
    for i in range(n):
        if should_stop is not None and should_stop():
            break
        state = frame_from_columns(cols, i, nq)
        if not np.all(np.isfinite(state.q)):
            continue
        view.draw_frame(scene, state)
        streamed += 1
    return streamed
