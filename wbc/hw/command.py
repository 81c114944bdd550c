"""``wbc hw run SCENARIO --backend franka --host HOST``: a scenario's controller on a robot.

The run directory is the one ``wbc run`` writes (:func:`wbc.viz.artifacts.write_run`), with
the loop's timing columns and ``hw_*`` metrics; the exit codes are ``wbc run``'s (3: a stop,
with its reason). ``--backend simulator`` drives the package's own plant through the same
loop, in real time: a rehearsal of the loop's timing without an arm.
"""

from __future__ import annotations

import argparse


def _interface(args: argparse.Namespace, scenario):
    """The backend's interface, connected (a missing extra or an unreachable arm: one line)."""
    if args.backend == "franka":
        from wbc.hw.franka import FrankaRobot

        return FrankaRobot(args.host, args.realtime)
    from wbc.hw.sim_robot import SimulatedRobot
    from wbc.runs.session import Session

    return SimulatedRobot(Session(scenario, args.solver).sim)


def cmd_hw_run(args: argparse.Namespace) -> int:
    """Run the loop, write the run directory, print the summary; the exit code."""
    from wbc.core.interrupts import TerminateAsInterrupt
    from wbc.hw.loop import LoopOptions, OverrunPolicy, run_on_robot
    from wbc.runs.rundir import check_out_dir, default_out_dir
    from wbc.runs.scenario import load_scenario
    from wbc.viz.console import write_and_report

    options = LoopOptions(
        dry_run=args.dry_run,
        overrun=OverrunPolicy(args.overrun),
        deadline_fraction=args.deadline_fraction,
        watchdog_periods=args.watchdog_periods,
        start_tolerance_rad=args.start_tolerance,
        duration_s=args.duration,
    )
    options.check()
    scenario = load_scenario(args.scenario, args.set, solver=args.solver)
    out = check_out_dir(default_out_dir(scenario.name) if args.out is None else args.out)
    robot = _interface(args, scenario)
    try:
        with TerminateAsInterrupt():
            record = run_on_robot(scenario, robot, options, args.solver)
    finally:
        robot.close()
    m = record.metrics
    loop_line = (
        f"  hardware loop: {m['hw_backend']} at {m['hw_rate_hz']:g} Hz"
        + (" (dry run: nothing sent)" if m["hw_dry_run"] else "")
        + f", {m['hw_periods_ticked']} of {m['hw_periods_planned']} periods ticked, "
        f"{m['hw_overruns']} overruns (policy {m['hw_overrun_policy']}), work median "
        f"{m['hw_work_us_median'] or float('nan'):.0f} us"
    )
    return write_and_report(record, out, extra_lines=[loop_line])
