"""Faults in the loop, per solver: a faulty sensor, contradictory or unreachable tasks (a
"degraded" run), the roll-pitch-yaw singularity, NaN rows kept from LAPACK, a closed pipe."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from wbc.core.stop import StopKind
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.solvers import build_solver
from wbc.solvers.problem import LevelRows, Problem

SOLVERS = ["nullspace", "hqp", "weighted"]

HOME_X = 0.4303  # [m] the panda's home tool position along x (its tool points down, pitch 0)


def _run(name, sets, solver):
    return run(load_scenario(name, sets), solver=solver, progress=False)


# -- a faulty sensor ---------------------------------------------------------------------------
PRESS = ["duration=0.3"]  # static_press: the tool pressed into an elastic plane, 50 Hz


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_sensor_dropout_to_nan_stops_with_a_named_reason(solver):
    fault = "plant.sensor.faults={dropout: {start: 0.1, duration: 0.1}}"  # [s]; reading: nan
    record = _run("static_press", [*PRESS, fault], solver)
    stop = record.stop
    assert stop is not None and stop.kind is StopKind.MEASUREMENT
    assert "wrench" in stop.detail and "q" not in stop.detail.split("(")[-1]
    assert stop.t == pytest.approx(0.1)  # the first lost sample, not a tick later
    # every tick before it was recorded, with finite commands
    cmd = np.column_stack([record.columns[f"cmd{i}"] for i in range(1, 8)])
    assert record.columns["t"][-1] == pytest.approx(0.08) and np.all(np.isfinite(cmd))


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_stuck_sensor_and_spikes_are_warned_about(solver):
    # stuck from 0.5 s [s], while the tool presses into the plane (contact from about 0.4 s);
    # spikes: 25 /s of 40 N [1/s, N]
    faults = "plant.sensor.faults={stuck: {start: 0.5}, spikes: {rate: 25.0, amplitude: 40.0}}"
    record = _run("static_press", ["duration=0.6", faults], solver)
    assert record.stop is None, record.stop_reason
    c = record.columns
    flags = c["sensor_fault"].astype(int)
    t = c["t"]
    stuck = t >= 0.5 - 1e-9
    assert np.all(flags[stuck] == 2) and not np.any(flags[~stuck] & 2)
    # frozen: the reading repeats bit for bit while the true force still changes
    assert np.all(c["wrench_fz"][stuck] == c["wrench_fz"][stuck][0])
    assert np.ptp(c["true_fz"][stuck]) > 1.0  # [N]
    warnings = record.metrics["warnings"]
    assert any("was stuck at 5 ticks, from t = 0.500 s" in w for w in warnings), warnings
    # before it, the spikes: each moves one force axis of one reading by 40 N (the filter's
    # output between readings is smooth: a 1 N step at most at 50 Hz in this press)
    spiked = flags == 4
    assert spiked.any() and any("spiked" in w for w in warnings)
    jump = np.abs(np.column_stack([c[f"wrench_f{a}"] - c[f"true_f{a}"] for a in "xyz"]))
    assert np.all(np.abs(jump[spiked].max(axis=1) - 40.0) < 2.0)
    assert np.all(jump[~spiked & ~stuck] < 2.0)


def test_spikes_follow_the_scenario_seed():
    faults = "plant.sensor.faults={spikes: {rate: 25.0, amplitude: 40.0}}"
    a, b = (_run("static_press", ["duration=0.4", faults], "nullspace") for _ in range(2))
    c = _run("static_press", ["duration=0.4", faults, "seed=1"], "nullspace")
    np.testing.assert_array_equal(a.columns["wrench_fz"], b.columns["wrench_fz"])
    np.testing.assert_array_equal(a.columns["sensor_fault"], b.columns["sensor_fault"])
    assert not np.array_equal(a.columns["sensor_fault"], c.columns["sensor_fault"])
    # 20 samples at 25 /s, 50 Hz: P(spike) = 1 - exp(-0.5) per sample, so about 8 spikes
    n = int(np.count_nonzero(a.columns["sensor_fault"] == 4))
    assert 2 <= n <= 15


def test_no_faults_no_column():
    record = _run("static_press", ["duration=0.1"], "hqp")
    assert "sensor_fault" not in record.columns
    assert not any("sensor fault" in w for w in record.metrics["warnings"])


# -- a degraded run ----------------------------------------------------------------------------
def _contradiction(same_level: bool) -> list[str]:
    """Two pose tasks on x, 0.2 m apart; at one level, or the second below the first.

    Stiff gains (a double pole at -5 1/s) settle them within the 1 s run.
    """
    gains = "kp: 25.0, kv: 10.0"  # [1/s^2], [1/s]
    track = f"{{type: pose_tracking, reference: path, axes: [x, y, z], {gains}}}"
    other = f"{{type: pose_tracking, name: other, reference: target, axes: [x], {gains}}}"
    posture = "{name: posture, tasks: [{type: posture}]}"
    if same_level:
        levels = f"[{{name: both, tasks: [{track}, {other}]}}, {posture}]"
    else:
        levels = (
            f"[{{name: first, tasks: [{track}]}}, {{name: second, tasks: [{other}]}}, {posture}]"
        )
    stack = f"{{name: conflict, hard: [{{type: joint_limits}}], levels: {levels}}}"
    return [
        "duration=1.0",
        f"controller.stack={stack}",
        "references.path={type: fixed}",
        f"references.target={{type: fixed, position: [{HOME_X + 0.2}, 0.0, 0.3835]}}",
    ]


@pytest.mark.parametrize("solver", SOLVERS)
def test_contradictory_tasks_at_one_level_stop_as_a_loss_of_rank(solver):
    """Contradictory equality rows at one level are dependent rows: at level 1, the 4.6.2 abort.

    Rows that are independent can always be met together, so a contradiction inside one level
    is a level whose rows lost rank; at level 1 the run stops at once and names the level.
    """
    record = _run("free_space_circle", _contradiction(True), solver)
    assert record.stop is not None and record.stop.kind is StopKind.RANK_LOSS
    assert record.stop.t == 0.0 and "level 1 (both)" in record.stop.detail
    assert "3 independent rows of the 4" in record.stop.detail  # x twice, y, z


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_task_starved_by_the_level_above_is_flagged_degraded(solver):
    m = _run("free_space_circle", _contradiction(False), solver).metrics
    d = m["degraded"]
    assert d is not None and d["task"] == "other" and (d["level"], d["level_name"]) == (2, "second")
    assert set(d["tasks"]) == {"other"}  # the first level holds its target
    assert d["error_ratio_rms"] == pytest.approx(0.2 / 0.05, rel=0.1)  # all of the 0.2 m kept


@pytest.mark.parametrize("solver", SOLVERS)
def test_an_unreachable_circle_is_flagged_degraded(solver):
    sets = ["duration=0.5", "references.path.radius=5.0", "references.path.ramp_time=0.0"]
    record = _run("free_space_circle", sets, solver)
    d = record.metrics["degraded"]
    assert d is not None and d["task"] == "pose_tracking" and d["level"] == 1, record.stop_reason


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_normal_run_is_not_flagged(solver):
    m = _run("free_space_circle", ["duration=0.5"], solver).metrics
    assert m["degraded"] is None and m["completed"]
    assert not any("degraded" in w for w in m["warnings"])


# -- the roll-pitch-yaw singularity --------------------------------------------------------------
# joint 6 turned by -pi/2 from home: the tool's Z axis points along world -x, pitch = -pi/2
Q_SINGULAR = [0.0, -0.35, 0.0, -2.45, 0.0, 2.1 - math.pi / 2, 0.0]


@pytest.mark.parametrize("solver", SOLVERS)
def test_an_initial_pose_at_the_rpy_singularity_is_a_named_stop(solver):
    sets = ["duration=0.2", f"initial.q={Q_SINGULAR}"]
    record = _run("free_space_circle", sets, solver)
    stop = record.stop
    assert stop is not None and stop.kind is StopKind.SINGULAR and stop.t == 0.0
    assert "pitch = -1.570796 rad" in stop.detail


@pytest.mark.parametrize("solver", SOLVERS)
def test_a_reference_at_the_rpy_singularity_never_sends_a_nan_command(solver):
    # the stiff hold stack turns the tool towards pitch = +pi/2 from pitch 0
    sets = ["duration=0.5", "controller.stack=hold_pose", "references.path={type: fixed, "
            f"rpy: [0.0, {math.pi / 2}, 0.0]}}"]  # fmt: skip
    record = _run("free_space_circle", sets, solver)
    cmd = np.column_stack([record.columns[f"cmd{i}"] for i in range(1, 8)])
    ok = record.columns["solver_ok"] == 1.0
    assert np.all(np.isfinite(cmd[ok]))  # a refused tick has no command, never a NaN one
    if record.stop is not None:
        assert record.stop.kind in (StopKind.SINGULAR, StopKind.SOLVER, StopKind.DIVERGED)


# -- NaN rows never reach LAPACK -----------------------------------------------------------------
def _level(name, A, b):
    m, n = A.shape
    return LevelRows(name, A, b, np.ones(m), np.zeros((0, n)), np.zeros(0), np.zeros(0),
                     np.ones(0), 1.0)  # fmt: skip


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nullspace_refuses_non_finite_rows_before_the_svd(bad, capfd):
    # LAPACK fed NaN prints "On entry to DLASCL parameter number 4 had an illegal value" (some
    # builds) or fails to converge; fed inf it may return garbage without a word
    n = 4
    A = np.eye(n)
    A[2, 1] = bad
    levels = [_level("tracking", np.eye(n), np.ones(n)), _level("posture", A, np.ones(n))]
    problem = Problem(n, _level("hard", np.zeros((0, n)), np.zeros(0)), levels)
    result = build_solver("nullspace", {}, "<test>").solve(problem)
    assert not result.ok
    assert "NaN or inf in the rows [2] of level 2 'posture'" in result.message
    assert np.all(np.isfinite(result.x))
    assert "DLASCL" not in capfd.readouterr().err


# -- a closed pipe -------------------------------------------------------------------------------
@pytest.mark.parametrize("args", [["list", "scenarios"]])
def test_a_closed_pipe_ends_quietly(args):
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte is written (`| head -0`)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        proc = subprocess.run([sys.executable, "-m", "wbc.cli.main", *args], stdout=write,
                              stderr=subprocess.PIPE, text=True, timeout=120, cwd=root)  # fmt: skip
    finally:
        os.close(write)
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.stderr == "" and proc.returncode == 141


# -- a long run's artifacts stay bounded -------------------------------------------------------
def test_a_long_run_gets_a_coarser_replay_not_a_longer_one(monkeypatch):
    from wbc.runs.session import Session
    from wbc.viz import replay
    from wbc.viz.scene import Scene

    monkeypatch.setattr(replay, "MAX_REPLAY_FRAMES", 40)
    session = Session(load_scenario("free_space_circle", ["duration=1"]))
    n = 10_000  # 200 s at 50 Hz: 4000 frames at 20 fps, 40 in the budget
    t = np.arange(n) * 0.02
    q = session.robot.q_home
    columns = {"t": t, **{f"q{i + 1}": np.full(n, q[i]) for i in range(session.robot.nq)}}
    _, info = replay.replay_html(Scene.from_session(session), columns)
    assert info["frames"] == 40 and info["duration"] == pytest.approx(t[-1] - 0.02 * 249, abs=1e-9)
    assert info["fps"] == pytest.approx(1.0 / (0.02 * 250))  # every 250th tick
