"""The Franka backend end to end: pylibfranka (the real client) against a protocol server.

The server is franky-sim, which speaks the Franka robot's network protocol (server version 10,
which the libfranka inside pylibfranka 0.21.3 accepts) over a MuJoCo FR3. It runs as a child
process bound to 127.0.0.1, started and always stopped by the :func:`server` fixture; the
libfranka command port is fixed, so the fixture takes a file lock and servers run one at a time
whatever the test workers.

Tracking bound. The tool moves along the circle at ``v = 2 pi r / P`` (80 mm, 10 s: 50 mm/s). A
sampled loop lags its reference by at most the travel of the measurement's age, the time a command
is held and the arm's velocity servo's lag: the first two are at most the longest gap ``G``
between two ticked periods that the loop measured (``hw_period_us``, the period ``T`` when the
machine keeps up), the servo's about one period. So the position error stays below
``v (2 G + T)`` (``3 v T`` = 3.0 mm at 50 Hz when every period is on time); an arm that did not
move would be off by the circle's whole arc (over 10 cm here).
"""

import contextlib
import fcntl
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip(
    "pylibfranka", reason="the Franka backend's extra is not installed: wbc[franka]"
)
pytest.importorskip("franky_sim", reason="the protocol server is not installed: wbc[franka]")

from wbc.core.timeseries import read_parquet
from wbc.hw import HwStopKind, LoopOptions, StartRefused, run_on_robot
from wbc.hw.franka import FrankaRobot
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.viz.artifacts import write_run

HOST = "127.0.0.1"
READY_TIMEOUT_S = 60.0
"""Longest wait [s] for the server to load MuJoCo and bind (a loaded machine)."""

SERVER = """
import sys
import franky_sim
from franky_sim.mujoco_simulator import MujocoSimulator

q0 = [float(x) for x in sys.argv[1].split(",")] if len(sys.argv) > 1 else None
with MujocoSimulator(enable_visualization=False) as sim:
    sim.add_robot() if q0 is None else sim.add_robot(initial_q=q0)
    with franky_sim.SimulationServer(sim, hostname_candidates=["127.0.0.1"]) as server:
        print("ready", flush=True)
        server.run_forever()
"""
"""The server: one FR3 at ``argv[1]`` (comma-separated joints [rad]) or franky-sim's own pose."""


@contextlib.contextmanager
def _one_server_at_a_time():
    lock = Path(tempfile.gettempdir()) / f"wbc-tests-franka-server-{HOST}.lock"
    with open(lock, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@contextlib.contextmanager
def franka_server(q0=None):
    """A franky-sim server on 127.0.0.1 with the arm at ``q0`` [rad]; always stopped."""
    args = [] if q0 is None else [",".join(f"{x:.17g}" for x in q0)]
    with _one_server_at_a_time():
        proc = subprocess.Popen(
            [sys.executable, "-c", SERVER, *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        try:
            ready = threading.Event()
            threading.Thread(target=lambda: proc.stdout.readline() and ready.set()).start()
            if not ready.wait(READY_TIMEOUT_S):
                pytest.fail(f"the franky-sim server did not start within {READY_TIMEOUT_S:g} s")
            yield proc
        finally:
            proc.terminate()
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def _scenario(duration: float):
    return load_scenario("free_space_circle", [f"duration={duration}"])


def _tracking_error(columns) -> np.ndarray:
    """Tool position error [m] against the path reference, per tick."""
    return np.sqrt(sum((columns[f"tool_{a}"] - columns[f"ref_{a}"]) ** 2 for a in "xyz"))


def test_the_circle_through_pylibfranka_tracks_within_the_derived_bound_and_stops_cleanly(
    tmp_path,
):
    # 8 s on the wall clock: the server (MuJoCo at 1 kHz in Python) may run at half of real time
    # on a loaded machine, and the reference follows the arm's clock
    scenario = _scenario(8.0)
    q0 = Session(scenario).q0
    switch_interval = sys.getswitchinterval()
    with franka_server(q0) as proc:
        robot = FrankaRobot(HOST, "ignore")
        record = run_on_robot(scenario, robot)
        mode = robot.robot_mode()
        robot.close()
        assert proc.poll() is None  # the server lives on: the motion ended, nothing crashed
    assert record.stop is None, record.stop_reason
    assert robot.fault() is None and not robot._thread.is_alive()
    assert sys.getswitchinterval() == switch_interval  # restored at the stop
    c = record.columns
    period = 1.0 / scenario.spec.controller.rate_hz
    speed = 2 * np.pi * 0.08 / 10.0  # [m/s] the circle's tool speed
    gap = max(period, float(np.nanmax(c["hw_period_us"])) * 1e-6)  # [s] the longest, measured
    bound = speed * (2 * gap + period)
    error = _tracking_error(c)
    assert np.max(error) < bound, (np.max(error), bound, gap)
    arc = np.hypot(c["ref_x"] - c["ref_x"][0], c["ref_y"] - c["ref_y"][0])
    assert np.max(arc) > 3 * bound  # the reference went far: a still arm would fail
    assert np.all(c["hw_sent"] + c["hw_overrun"] == 1.0)  # each period sent, or held late
    # stopped cleanly: the commanded velocity ramped to zero and the motion ended (Idle)
    assert not np.any(robot.commanded_velocity) and mode == "Idle"
    out = write_run(record, tmp_path / "run")
    written = read_parquet(out / "timeseries.parquet")
    np.testing.assert_array_equal(written["t"], c["t"])


def test_a_server_killed_mid_run_stops_the_loop_by_the_watchdog_with_what_ran_written(tmp_path):
    scenario = _scenario(6.0)
    q0 = Session(scenario).q0
    with franka_server(q0) as proc:
        robot = FrankaRobot(HOST, "ignore")
        threading.Timer(1.5, proc.kill).start()
        record = run_on_robot(scenario, robot, LoopOptions(watchdog_periods=5))
    assert record.stop is not None and record.stop.kind is HwStopKind.WATCHDOG
    # named: the silence of 5 periods, or libfranka's own error if it came first
    reason = record.stop_reason
    assert (
        "watchdog: no fresh measurement from franka for 5 periods (100 ms)" in reason
        or "watchdog: franka stopped measuring (NetworkException: libfranka: " in reason
    ), reason
    m = record.metrics
    assert 0 < m["hw_periods_ticked"] < m["hw_periods_planned"]
    assert m["completed"] is False and m["stop_reason"] == record.stop_reason
    out = write_run(record, tmp_path / "run")
    written = read_parquet(out / "timeseries.parquet")
    assert len(written["t"]) == m["hw_periods_ticked"]  # every ticked period before the fault
    for name in ("t", "q1", "cmd1", "hw_work_us"):
        np.testing.assert_array_equal(written[name], record.columns[name])
    assert np.all(np.diff(written["t"]) > 0.0) and np.all(np.isfinite(written["cmd1"]))
    assert written["t"][-1] <= record.stop.t + 1e-12


def test_the_start_is_refused_where_the_server_arm_stands_and_a_dry_run_sends_nothing():
    scenario = _scenario(0.5)
    with franka_server() as proc:  # franky-sim's own pose, the farthest joint 0.88 rad off
        robot = FrankaRobot(HOST, "ignore")
        refused = r"joint 4 \(panda_joint4\) is at -1\.5700 rad, initial\.q is -2\.4500 rad"
        with pytest.raises(StartRefused, match=refused):
            run_on_robot(scenario, robot)
        q_before = robot.read_state().q
        tolerant = LoopOptions(dry_run=True, start_tolerance_rad=np.pi)
        record = run_on_robot(scenario, robot, tolerant)
        q_after = robot.read_state().q
        robot.close()
        assert proc.poll() is None
    assert record.stop is None
    m = record.metrics
    ticked = m["hw_periods_ticked"]
    assert ticked + m["hw_periods_stale"] + m["hw_periods_missed"] == m["hw_periods_planned"] == 25
    assert not np.any(record.columns["hw_sent"]) and len(record.columns["t"]) == ticked > 0
    assert np.all(np.isfinite(record.columns["cmd1"]))
    np.testing.assert_allclose(q_after, q_before, atol=1e-3)  # held by the server, not moved


def test_a_missing_pylibfranka_is_one_line(monkeypatch):
    from wbc.core.errors import WbcError

    monkeypatch.setitem(sys.modules, "pylibfranka", None)
    with pytest.raises(WbcError, match=r"^the Franka backend needs pylibfranka: pip install "):
        FrankaRobot(HOST, "ignore")


def test_an_unreachable_arm_is_one_line():
    from wbc.core.errors import WbcError

    refused = r"^franka 127\.0\.0\.1: cannot connect \(libfranka: "
    with _one_server_at_a_time(), pytest.raises(WbcError, match=refused):
        FrankaRobot(HOST, "ignore")  # no server of these tests answers meanwhile
