"""The hardware loop's logic (wbc.hw.loop) on the package's own simulator behind the interface.

The simulator is a real plant, not a stand-in written for the test: every read advances it by one
control period under the command sent before, as time passes on an arm. The loop on it must give
the time series of `wbc run` (the same ticks on the same states), and each of its guards (the
deadline and the overrun policies, the command limits, the start check, the dry run) must act as
declared. The Franka backend against a protocol server is tests/test_hw_franka.py.
"""

import re
import threading
from pathlib import Path

import numpy as np
import pytest
import yaml

from wbc.cli.main import main
from wbc.core.errors import WbcError
from wbc.core.timeseries import read_parquet
from wbc.hw import HwStopKind, LoopOptions, OverrunPolicy, StartRefused, run_on_robot
from wbc.hw.loop import TIMING_COLUMNS
from wbc.hw.sim_robot import SimulatedRobot
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.simulator import Simulator

DURATION = 0.4
"""[s] of each run here: 20 periods at the circle's 50 Hz."""

IMPOSSIBLE_DEADLINE = 5e-5
"""A deadline of 1 us in the 20 ms period [-]: below what one tick costs (its QP solve alone is
measured in tens of microseconds, ``tick_us``), so every period overruns."""


def _scenario(*overrides):
    return load_scenario("free_space_circle", [f"duration={DURATION}", *overrides])


def _robot(scenario, q0=None) -> SimulatedRobot:
    """The scenario's plant as an interface, its arm standing at ``q0`` (default initial.q)."""
    session = Session(scenario)
    if q0 is None:
        return SimulatedRobot(session.sim)
    sim = Simulator(
        session.plant_robot, scenario.spec.plant, scenario.spec.controller.rate_hz,
        "acceleration", q0, scenario.spec.seed,
    )  # fmt: skip
    return SimulatedRobot(sim)


def _accounted(record) -> bool:
    """Every planned period was ticked, found no fresh measurement, or was skipped (a stall)."""
    m = record.metrics
    return m["hw_periods_planned"] == (
        m["hw_periods_ticked"] + m["hw_periods_stale"] + m["hw_periods_missed"]
    ) and m["hw_periods_ticked"] == len(record.columns["t"])


def test_the_loop_on_the_simulator_gives_the_ticks_of_wbc_run():
    scenario = _scenario()
    reference = run(scenario, progress=False)
    robot = _robot(scenario)
    record = run_on_robot(scenario, robot)
    assert record.stop is None
    c, r = record.columns, reference.columns
    n = len(c["t"])  # the periods a stall of the machine skipped are not simulated either
    assert _accounted(record) and 0 < n <= len(r["t"])
    # a period whose work ended late holds instead of sending: the same ticks up to the first
    late = np.flatnonzero(c["hw_overrun"] > 0)
    same = n if late.size == 0 else int(late[0]) + 1
    timing = {"snapshot_us", "tasks_us", "solve_us", "tick_us"}
    for name in r:
        if name in c and name not in timing:
            np.testing.assert_array_equal(c[name][:same], r[name][:same], err_msg=name)
    assert robot.commands_sent == int(np.sum(c["hw_sent"])) == n - late.size
    for col in TIMING_COLUMNS:
        assert record.columns.unit(col.name) == col.unit
    m = record.metrics
    assert m["hw_periods_ticked"] == n and m["hw_overruns"] == late.size
    assert m["hw_backend"] == "simulator" and m["hw_rate_hz"] == 50.0


def test_a_dry_run_computes_and_records_every_period_and_sends_nothing():
    scenario = _scenario()
    robot = _robot(scenario)
    record = run_on_robot(scenario, robot, LoopOptions(dry_run=True))
    c = record.columns
    assert record.stop is None and _accounted(record) and len(c["t"]) > 0
    assert robot.commands_sent == 0 and not np.any(c["hw_sent"])
    assert np.all(np.isfinite(c["cmd1"]))  # computed all the same
    assert record.metrics["hw_dry_run"] is True


def test_an_overrun_under_stop_stops_at_the_first_period_and_sends_nothing():
    scenario = _scenario()
    robot = _robot(scenario)
    options = LoopOptions(overrun=OverrunPolicy.STOP, deadline_fraction=IMPOSSIBLE_DEADLINE)
    record = run_on_robot(scenario, robot, options)
    assert record.stop.kind is HwStopKind.OVERRUN
    assert "overrun policy stop" in record.stop_reason and "deadline" in record.stop_reason
    assert robot.commands_sent == 0 and robot.stopped
    c = record.columns
    assert len(c["t"]) == 1 and c["hw_overrun"][0] == 1.0
    assert c["tick_us"][0] > IMPOSSIBLE_DEADLINE * 20e3  # the tick alone missed the deadline
    assert record.metrics["hw_overruns"] == 1


def test_overruns_under_hold_are_counted_and_binned_and_the_run_goes_on():
    scenario = _scenario()
    robot = _robot(scenario)
    options = LoopOptions(overrun=OverrunPolicy.HOLD, deadline_fraction=IMPOSSIBLE_DEADLINE)
    record = run_on_robot(scenario, robot, options)
    n = len(record.columns["t"])
    assert record.stop is None and _accounted(record) and n > 0
    m = record.metrics
    assert m["hw_overruns"] == n and sum(m["hw_overrun_histogram"].values()) == n
    assert robot.commands_sent == 0
    late = record.columns["hw_late_us"]
    assert np.all(late > 0.0)


@pytest.fixture
def slow_panda(tmp_path: Path) -> Path:
    """The bundled panda with acceleration limits of 0.05 rad/s^2, far below the circle's."""
    from wbc.core.spec import resolve_named_file

    data = yaml.safe_load(resolve_named_file("panda", "robots").read_text())
    data["limits"]["acceleration"] = [0.05] * 7
    path = tmp_path / "slow_panda.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_command_beyond_the_robot_files_limits_is_not_sent_and_stops_the_arm(slow_panda):
    # the nullspace solver enforces no limit, so its command crosses 0.05 rad/s^2 as the
    # circle's ramp accelerates the tool (Solanes' circle: 80 mm, 10 s, over a 1 s ramp)
    scenario = load_scenario(
        "free_space_circle", ["duration=1.0", f"robot={slow_panda}"], solver="nullspace"
    )
    robot = _robot(scenario)
    record = run_on_robot(scenario, robot)
    assert record.stop.kind is HwStopKind.COMMAND_LIMIT
    assert "limits.acceleration 0.05 rad/s^2" in record.stop_reason
    c = record.columns
    cmd = np.stack([c[f"cmd{j + 1}"] for j in range(7)], axis=1)
    beyond = np.any(np.abs(cmd) > 0.05, axis=1)
    assert beyond[-1] and not np.any(beyond[:-1])  # the first command beyond is the last row
    assert c["hw_sent"][-1] == 0.0 and np.all((c["hw_sent"] + c["hw_overrun"])[:-1] == 1.0)
    assert robot.commands_sent == int(np.sum(c["hw_sent"]))


def test_the_start_is_refused_far_from_the_initial_state_and_allowed_within_tolerance():
    scenario = _scenario()
    q0 = Session(scenario).q0
    off = q0.copy()
    off[2] += 0.1
    robot = _robot(scenario, off)
    with pytest.raises(StartRefused, match=r"joint 3 \(panda_joint3\) .*0\.1000 rad > the start"):
        run_on_robot(scenario, robot)
    assert robot.commands_sent == 0 and not robot._started
    near = q0.copy()
    near[2] += 0.01
    record = run_on_robot(scenario, _robot(scenario, near), LoopOptions(duration_s=0.1))
    assert record.stop is None


def test_a_stack_the_loop_cannot_run_is_refused_before_the_start():
    scenario = load_scenario("free_space_circle_torque", ["duration=0.1"])
    with pytest.raises(StartRefused, match="acceleration formulation"):
        run_on_robot(scenario, _robot(_scenario()))


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (LoopOptions(deadline_fraction=0.0), r"deadline fraction 0: expected in \(0, 1\]"),
        (LoopOptions(watchdog_periods=0), "watchdog periods 0: expected at least 1"),
        (LoopOptions(start_tolerance_rad=-1.0), "start tolerance -1 rad: expected > 0"),
    ],
)
def test_bad_options_are_one_line(options, message):
    with pytest.raises(WbcError, match=message):
        options.check()


def test_wbc_hw_run_writes_the_run_directory_of_wbc_run(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["hw", "run", "free_space_circle", "--backend", "simulator", "--duration",
                 "0.2", "--dry-run", "--out", str(out)])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    assert re.search(r"simulator at 50 Hz \(dry run: nothing sent\), \d+ of 10 periods", printed)
    columns = read_parquet(out / "timeseries.parquet")
    assert len(columns["t"]) > 0 and not np.any(columns["hw_sent"])
    assert columns.unit("hw_work_us") == "us"
    assert (out / "metrics.json").exists() and (out / "report.html").exists()


def test_a_force_task_is_refused_on_an_interface_without_a_wrench_measurement():
    scenario = load_scenario("solanes2018_fsg", ["duration=0.1"])
    robot = SimulatedRobot(Session(scenario).sim)
    robot.measures_wrench = False  # as the Franka backend: no sensor on the tool
    with pytest.raises(StartRefused, match=r"task 'force\w*' needs the tool's wrench"):
        run_on_robot(scenario, robot)
    assert not robot._started


def test_the_watchdog_stops_the_loop_when_measurements_stop_coming():
    # the plant stops stepping 0.2 s in: from then on every read brings nothing fresh
    scenario = _scenario()
    robot = _robot(scenario)
    threading.Timer(0.2, robot.stop).start()
    record = run_on_robot(scenario, robot, LoopOptions(watchdog_periods=5))
    assert record.stop.kind is HwStopKind.WATCHDOG
    assert "watchdog: no fresh measurement from simulator for 5 periods (100 ms)" in (
        record.stop_reason
    )
    m = record.metrics
    assert 0 < m["hw_periods_ticked"] < m["hw_periods_planned"] and m["hw_stale_periods_max"] == 5
    c = record.columns
    assert np.all(c["hw_sent"] + c["hw_overrun"] == 1.0)  # each ticked period sent, or held late
