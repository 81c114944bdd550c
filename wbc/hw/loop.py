r"""The hardware loop: a scenario's controller at a fixed rate on a robot interface.

:func:`run_on_robot` builds the scenario's controller (:class:`wbc.runs.session.Session`: the same
stack, solver, updaters and references as ``wbc run``), checks that the arm stands at the
scenario's initial state, then runs one period every ``T = 1 / controller.rate_hz`` seconds of
the wall clock::

    reading = robot.read()                   # the latest measurement, None if not fresh
    out = controller.tick(reading)           # the same tick as in simulation
    check the command against the robot file's limits
    if the work ended after the deadline: the overrun policy (hold the last command, or stop)
    else: robot.send(out.command)            # nothing is sent in a dry run

and it writes the same time series and metrics as ``wbc run`` (:func:`wbc.runs.runner.run`'s record,
written by :func:`wbc.viz.artifacts.write_run`), with the loop's measured timing columns
(:data:`TIMING_COLUMNS`) and the loop's figures in the metrics (``hw_*``).

Periods begin on the wall clock at ``t0 + k T``; a period that begins a whole period late (after
an overrun or a stall of the machine) is skipped to the next boundary, and the skipped periods are
counted (``hw_periods_missed``): as on an arm, an overrun loses whole cycles rather than running
the following ones back to back.

The watchdog: a period without a fresh measurement is not ticked (the interface holds);
:attr:`LoopOptions.watchdog_periods` such periods in a row stop the arm through the
interface's own stop, with the reason named.
The command limits: an acceleration command ``a`` [rad/s^2] is refused (the arm stopped, the
joint named) if ``|a_i|`` exceeds the robot file's ``limits.acceleration`` (where not 0) or if
the velocity it leads to over one period, ``v_i + a_i T``, exceeds ``limits.velocity``.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from enum import Enum

import numpy as np

from wbc.core.defaults import HW_START_TOLERANCE, HW_WATCHDOG_PERIODS
from wbc.core.errors import WbcError
from wbc.core.interrupts import HeldSignals, Terminated
from wbc.core.stop import Stop, StopKind
from wbc.core.timeseries import Column, Recorder
from wbc.hw.interface import HwStopKind, Reading, RobotInterface
from wbc.runs.runner import RunRecord, _record
from wbc.runs.scenario import Scenario
from wbc.runs.session import Session

__all__ = [
    "LATENESS_BINS",
    "TIMING_COLUMNS",
    "LoopOptions",
    "OverrunPolicy",
    "StartRefused",
    "run_on_robot",
]


class OverrunPolicy(str, Enum):
    """What a period whose work ended after its deadline does with its (late) command."""

    HOLD = "hold"
    """Not sent: the interface holds the last commanded joint velocity; the run goes on."""
    STOP = "stop"
    """The arm is stopped through the interface's own stop; the run ends."""


LATENESS_BINS = (0.0, 0.1, 0.5, 1.0, 2.0, float("inf"))
"""Edges of the overrun histogram: how late a period's work ended, in periods [-]."""


@dataclass(frozen=True)
class LoopOptions:
    """How the hardware loop runs (each checked by :meth:`check`).

    Attributes:
        dry_run: compute and record every period, send nothing (the arm is only read).
        overrun: the overrun policy.
        deadline_fraction: the deadline of a period's work, as a fraction of the period
            (0, 1] [-]: 1 leaves the whole period; a 1 kHz arm leaves a Python loop less.
        watchdog_periods: periods in a row without a fresh measurement that stop the arm [-].
        start_tolerance_rad: largest ``|q_i - q0_i|`` [rad] between the measured joints and the
            scenario's initial state (``initial.q``, else the robot's home) at which the
            loop may start.
        duration_s: how long to run [s]; None: the scenario's ``duration``.
    """

    dry_run: bool = False
    overrun: OverrunPolicy = OverrunPolicy.HOLD
    deadline_fraction: float = 1.0
    watchdog_periods: int = HW_WATCHDOG_PERIODS
    start_tolerance_rad: float = HW_START_TOLERANCE
    duration_s: float | None = None

    def check(self) -> None:
        """Raise :class:`WbcError` naming the first option out of its range."""
        if not 0.0 < self.deadline_fraction <= 1.0:
            raise WbcError(f"deadline fraction {self.deadline_fraction:g}: expected in (0, 1]")
        if self.watchdog_periods < 1:
            raise WbcError(f"watchdog periods {self.watchdog_periods}: expected at least 1")
        if not self.start_tolerance_rad > 0.0:
            raise WbcError(f"start tolerance {self.start_tolerance_rad:g} rad: expected > 0")
        if self.duration_s is not None and not self.duration_s > 0.0:
            raise WbcError(f"duration {self.duration_s:g} s: expected > 0")


class StartRefused(WbcError):
    """The arm does not stand where the scenario starts (or cannot run this stack)."""


TIMING_COLUMNS = (
    Column("hw_period_us", "us", "wall time since the previous ticked period began"),
    Column("hw_work_us", "us", "wall time of the period's work: read, tick, check, send"),
    Column("hw_late_us", "us", "how late the work ended past its deadline (<= 0: in time)"),
    Column("hw_overrun", "-", "1 if the work ended after its deadline (policy applied)"),
    Column("hw_sent", "-", "1 if the command was sent (0: dry run, held or stopped)"),
    Column("hw_stale_periods", "-", "periods without a fresh measurement before this one"),
)
"""The hardware loop's columns, after the controller's."""


class _Timing:
    """The hardware loop's columns of one period (a column writer)."""

    def __init__(self):
        self.values = np.zeros(len(TIMING_COLUMNS))

    def columns(self) -> list[Column]:
        return list(TIMING_COLUMNS)

    def write_columns(self, row: np.ndarray) -> None:
        row[:] = self.values


def _check_stack(session: Session, robot: RobotInterface) -> None:
    """Refuse a stack the interface cannot run: the formulation, the force measurement."""
    formulation = session.stack.formulation.name
    if formulation != "acceleration":
        raise StartRefused(
            f"{session.scenario.name}: the hardware loop runs the acceleration formulation "
            f"(joint accelerations to the arm's velocity interface), not {formulation!r}"
        )
    forces = [t.name for t in session.stack.tasks if t.desired_normal_force is not None]
    if forces and not robot.measures_wrench:
        raise StartRefused(
            f"{session.scenario.name}: task {forces[0]!r} needs the tool's wrench, which the "
            f"{robot.name} interface does not measure"
        )


def check_start(session: Session, q: np.ndarray, tolerance_rad: float) -> None:
    """Refuse to start when a measured joint is farther than ``tolerance_rad`` from ``q0``.

    Raises:
        StartRefused: naming the joint farthest off, its measured and initial values [rad].
    """
    q = np.asarray(q, dtype=float)
    q0 = session.q0
    if q.shape != q0.shape or not np.all(np.isfinite(q)):
        raise StartRefused(
            f"the arm's measured joints {q.shape} are not {q0.shape} finite values [rad]"
        )
    off = np.abs(q - q0)
    j = int(np.argmax(off))
    if off[j] > tolerance_rad:
        name = session.robot.joint_names[j]
        raise StartRefused(
            f"the arm is not at the scenario's initial state: joint {j + 1} ({name}) is at "
            f"{q[j]:.4f} rad, initial.q is {q0[j]:.4f} rad ({off[j]:.4f} rad > the start "
            f"tolerance {tolerance_rad:g} rad); move the arm there first"
        )


def _limit_excess(session: Session, reading: Reading, a: np.ndarray, dt: float) -> str | None:
    """What in the command ``a`` [rad/s^2] crosses the robot file's limits, or None."""
    robot = session.robot
    if not np.all(np.isfinite(a)):
        return "the command is not finite"
    for j in range(a.size):
        a_max = robot.a_max[j]
        if a_max > 0.0 and abs(a[j]) > a_max:
            return (
                f"joint {j + 1} ({robot.joint_names[j]}) acceleration command {a[j]:.4g} rad/s^2 "
                f"beyond limits.acceleration {a_max:.4g} rad/s^2"
            )
        v_next = reading.v[j] + a[j] * dt
        if abs(v_next) > robot.v_max[j]:
            return (
                f"joint {j + 1} ({robot.joint_names[j]}) velocity after the period "
                f"{v_next:.4g} rad/s beyond limits.velocity {robot.v_max[j]:.4g} rad/s"
            )
    return None


def _histogram(late_periods: np.ndarray) -> dict[str, int]:
    """Overruns counted by lateness (in periods), one entry per bin of :data:`LATENESS_BINS`."""
    edges = LATENESS_BINS
    counts, _ = np.histogram(late_periods, bins=np.asarray(edges))
    names = [
        f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">{lo:g}" for lo, hi in itertools.pairwise(edges)
    ]
    return {f"late_{name}_periods": int(c) for name, c in zip(names, counts, strict=True)}


def run_on_robot(
    scenario: Scenario,
    robot: RobotInterface,
    options: LoopOptions | None = None,
    solver: str | None = None,
) -> RunRecord:
    """Run a scenario's controller on a robot interface at the scenario's control rate.

    Args:
        scenario: the loaded scenario (its controller, references and initial state; its plant
            is not used).
        robot: the interface (connected; not yet started).
        options: how the loop runs (default :class:`LoopOptions`).
        solver: overrides the scenario's solver.

    Returns:
        The run's record, as :func:`wbc.runs.runner.run`'s, with the loop's columns and ``hw_*``
        metrics; the arm stopped through the interface's stop at the end, whatever ended it.

    Raises:
        StartRefused: the arm is not at the scenario's initial state, or the stack needs what
            the interface lacks (nothing was started).
    """
    options = options or LoopOptions()
    options.check()
    session = Session(scenario, solver)
    _check_stack(session, robot)
    check_start(session, robot.read_state().q, options.start_tolerance_rad)
    controller = session.controller
    controller.reset()
    timing = _Timing()
    duration = scenario.spec.duration if options.duration_s is None else options.duration_s
    period = session.dt_control
    n_periods = max(1, round(duration / period))
    session.recorder = Recorder(
        [("the controller", controller), ("the hardware loop", timing)], n_periods
    )
    late: list[float] = []
    stop: Stop | None = None
    stale = stale_max = stale_total = 0
    row = 0
    t_first: float | None = None
    t_tick = 0.0
    robot.start(not options.dry_run, period)
    wall0 = time.perf_counter()
    previous_start: float | None = None
    k = 0  # the period's index on the wall clock
    missed = 0
    try:
        while k < n_periods:
            begin = wall0 + k * period
            pause = begin - time.perf_counter()
            if pause > 0.0:
                time.sleep(pause)
            elif -pause >= period:  # a whole period lost (an overrun, a stall): skip to the next
                skipped = min(int(-pause // period), n_periods - 1 - k)
                missed += skipped
                k += skipped
                begin = wall0 + k * period
            start = time.perf_counter()
            reading = robot.read()
            fault = robot.fault()
            stale_before, stale = stale, stale + 1 if reading is None else 0
            stale_max = max(stale_max, stale)
            if fault is not None:  # no fresh measurement can come from a failed interface
                detail = f"watchdog: {robot.name} stopped measuring ({fault})"
                stop = Stop(HwStopKind.WATCHDOG, t_tick, detail)
                break
            if stale >= options.watchdog_periods:
                detail = (
                    f"watchdog: no fresh measurement from {robot.name} for {stale} periods "
                    f"({stale * period * 1e3:.0f} ms)"
                )
                stop = Stop(HwStopKind.WATCHDOG, t_tick, detail)
                break
            if reading is None:
                robot.hold()
                stale_total += 1
                k += 1
                continue
            if t_first is None:
                t_first = reading.t
            t_tick = reading.t - t_first
            measurement = Reading(t_tick, reading.q, reading.v, reading.wrench_in_tool)
            out = controller.tick(measurement)
            sent = 0.0
            command = out.command
            if out.stop is not None:
                stop = out.stop
            else:
                assert command is not None  # a tick that did not stop gave its command
                excess = _limit_excess(session, reading, command, period)
                if excess is not None:
                    stop = Stop(HwStopKind.COMMAND_LIMIT, t_tick, f"command limit: {excess}")
            end = time.perf_counter()
            deadline = begin + options.deadline_fraction * period
            late_s = end - deadline
            overrun = late_s > 0.0
            if stop is None and overrun:
                late.append(late_s / period)
                if options.overrun is OverrunPolicy.STOP:
                    stop = Stop(
                        HwStopKind.OVERRUN,
                        t_tick,
                        f"overrun: the period's work ended {late_s * 1e3:.3f} ms after its "
                        f"deadline ({options.deadline_fraction:g} of the {period * 1e3:g} ms "
                        "period; overrun policy stop)",
                    )
                else:
                    robot.hold()
            elif stop is None and not options.dry_run:
                assert command is not None  # no stop: the tick gave its command
                robot.send(command)
                sent = 1.0
            period_us = np.nan if previous_start is None else (start - previous_start) * 1e6
            previous_start = start
            timing.values[:] = (period_us, (end - start) * 1e6, late_s * 1e6, float(overrun),
                                sent, float(stale_before))  # fmt: skip
            if out.snapshot is not None and out.result is not None:
                session.recorder.write(row)
                row += 1
            k += 1
            if stop is not None:
                break
    except KeyboardInterrupt as exc:
        how = "SIGTERM" if isinstance(exc, Terminated) else "Ctrl-C"
        stop = Stop(StopKind.INTERRUPTED, t_tick, f"interrupted ({how})")
    finally:
        with HeldSignals("stopping the arm", act=False):
            robot.stop()
    wall = time.perf_counter() - wall0
    session.stop = stop
    with HeldSignals("computing the run's metrics; the run is kept", act=False):
        record = _record(scenario, session, wall)
    record.metrics.update(
        _loop_metrics(session, robot, options, late, (stale_total, stale_max), n_periods, missed)
    )
    return record


def _loop_metrics(
    session: Session,
    robot: RobotInterface,
    options: LoopOptions,
    late: list[float],
    stale: tuple[int, int],
    n_periods: int,
    missed: int,
) -> dict[str, object]:
    """The loop's figures for ``metrics.json``: rates, overruns and their histogram.

    Of a run that was not stopped, ``hw_periods_planned`` is ``hw_periods_ticked +
    hw_periods_stale + hw_periods_missed``. ``stale`` is (periods without a fresh measurement,
    the most of them in a row).
    """
    columns = session.recorder.columns()

    def stat(name: str, p: float) -> float | None:
        x = columns[name]
        x = x[np.isfinite(x)]
        return float(np.percentile(x, p)) if x.size else None

    return {
        "hw_backend": robot.name,
        "hw_dry_run": options.dry_run,
        "hw_rate_hz": session.scenario.spec.controller.rate_hz,
        "hw_periods_planned": n_periods,
        "hw_periods_ticked": len(session.recorder),
        "hw_overrun_policy": options.overrun.value,
        "hw_deadline_us": options.deadline_fraction * session.dt_control * 1e6,
        "hw_overruns": len(late),
        "hw_periods_missed": missed,
        "hw_overrun_histogram": _histogram(np.asarray(late)),
        "hw_periods_stale": stale[0],
        "hw_stale_periods_max": stale[1],
        "hw_period_us_median": stat("hw_period_us", 50),
        "hw_period_us_p99": stat("hw_period_us", 99),
        "hw_work_us_median": stat("hw_work_us", 50),
        "hw_work_us_p99": stat("hw_work_us", 99),
    }
