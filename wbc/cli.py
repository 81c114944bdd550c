"""Command line: ``wbc run | validate | list | bench | compare | sweep | montecarlo | view``.

Exit codes: 0 success; 2 bad input (the message names the file, the place and the cause);
3 the run ended in a safety stop (outputs are still written, with the reason); 4 a multi-run
command finished but some runs raised or were lost (their rows say why); 130 interrupted;
141 the standard output was closed early (``wbc list | head -1``), quietly.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from wbc.errors import WbcError
from wbc.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_SAFETY_STOP,
)


def _cmd_run(args: argparse.Namespace) -> int:
    from wbc.console import summary_lines
    from wbc.interrupts import TerminateAsInterrupt
    from wbc.rundir import check_out_dir, default_out_dir, write_run
    from wbc.runner import run
    from wbc.scenario import load_scenario
    from wbc.stop import StopKind

    scenario = load_scenario(args.scenario, args.set, solver=args.solver)
    out = check_out_dir(default_out_dir(scenario.name) if args.out is None else args.out)
    progress = None if not args.quiet else False
    with TerminateAsInterrupt():
        if args.viz:
            from wbc.viz.live import LiveView

            with LiveView(host=args.host, port=args.port, speed=args.speed) as view:
                print(f"viewer: {view.url}")
                result = run(scenario, solver=args.solver, progress=progress, on_step=view)
        else:
            result = run(scenario, solver=args.solver, progress=progress)
    try:
        write_run(result, out)
    except KeyboardInterrupt:
        print(f"interrupted: the run directory is written: {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    m = result.metrics
    print("\n".join(summary_lines(m, out)))
    for w in m.get("warnings") or ():
        print(f"warning: {w}", file=sys.stderr)
    if result.stop is not None and result.stop.kind is StopKind.INTERRUPTED:
        print(f"interrupted: what ran is in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if result.stop_reason:
        print(f"stopped: {result.stop_reason}", file=sys.stderr)
        return EXIT_SAFETY_STOP
    return EXIT_OK


def _stack_robot(spec) -> str:
    """The bundled robot a stack's tasks are written for (``check_robot``), panda by default."""
    from wbc.tasks import TASKS

    for entry in [*spec.hard, *(t for level in spec.levels for t in level.tasks)]:
        name = str(entry.get("type")) if isinstance(entry, dict) else ""
        if name in TASKS and TASKS.get(name).check_robot != "panda":
            return TASKS.get(name).check_robot
    return "panda"


def _check_meshes(robot) -> None:
    """Refuse a robot whose meshes the replay and the viewer would leave out (each named)."""
    from wbc.viz.mesh_files import check_meshes

    problems = check_meshes(robot)
    if problems:
        more = f" (and {len(problems) - 1} more: " + "; ".join(problems[1:]) + ")"
        raise WbcError(problems[0] + (more if len(problems) > 1 else ""))


def _cmd_validate(args: argparse.Namespace) -> int:
    from wbc.errors import ScenarioError
    from wbc.robot import RobotModel, RobotSpec
    from wbc.scenario import load_scenario
    from wbc.session import Session
    from wbc.spec import load_yaml, resolve_any_declaration, validate

    path = resolve_any_declaration(args.file)  # a bundled name, as `wbc run` takes it, or a path
    data = load_yaml(path)
    if args.scenario is not None and "levels" not in data:
        raise ScenarioError(str(path), "", "--scenario checks a stack file; this is no stack")
    if args.scenario is not None and args.robot is not None:
        raise WbcError("give --robot or --scenario, not both: the scenario names its robot")
    if "urdf" in data:  # a robot description, its tool shape included
        _check_meshes(RobotModel(validate(RobotSpec, data, path), path.resolve()))
        print(f"{path}: valid robot")
    elif "levels" in data and args.scenario is not None:  # a stack, in a scenario
        stack = f"controller.stack={json.dumps(str(path.resolve()))}"  # a quoted YAML string
        scenario = load_scenario(args.scenario, [stack, *args.set])
        session = Session(scenario)
        session.reset()
        print(f"{path}: valid stack in scenario {scenario.name}\n{session.stack.describe()}")
    elif "levels" in data:  # a stack, on a robot with a moving path and a force profile
        from wbc.checker import default_references
        from wbc.formulation import build_formulation
        from wbc.robot import load_robot
        from wbc.stack import StackSpec, build_stack
        from wbc.tasks import TaskContext

        spec = validate(StackSpec, data, path)
        robot = load_robot(args.robot or _stack_robot(spec))
        try:
            formulation = build_formulation(spec.formulation, robot.nv)
        except WbcError as exc:
            raise ScenarioError(str(path), "formulation", str(exc)) from None
        ctx = TaskContext(robot, formulation, 0.02, default_references(robot))
        stack = build_stack(spec, ctx, path)
        print(f"{path}: valid stack on {robot.name}\n{stack.describe()}")
    else:
        scenario = load_scenario(path, args.set)
        # robot, stack, solver, plant and the initial state: what `wbc run` builds first. The
        # initial contact forces are left to the first step: they would load the compiled law
        session = Session(scenario)
        session.reset(evaluate_contact=False)
        _check_meshes(session.plant_robot)
        print(f"{path}: valid scenario")
    return EXIT_OK


def _description(kind: str, name: str) -> str:
    """What a bundled declaration is: its ``description``, else its first comment line."""
    from wbc.bundled import bundled_dir

    text = (bundled_dir(kind) / f"{name}.yaml").read_text(encoding="utf-8")
    for line in text.splitlines():
        if line.startswith("description:"):
            return line.partition(":")[2].strip().strip("'\"")
    comments = (line.lstrip("# ").strip() for line in text.splitlines() if line.startswith("#"))
    return next((c for c in comments if c and "$schema" not in c), "")


def _cmd_list(args: argparse.Namespace) -> int:
    from wbc.robot import available_robots
    from wbc.scenario import available_scenarios, available_stacks
    from wbc.solvers import SOLVERS
    from wbc.solvers.weighted import available_backends
    from wbc.tasks import TASKS
    from wbc.updaters import UPDATERS

    groups = {
        "tasks": TASKS.names(),
        "solvers": SOLVERS.names(),
        "backends": available_backends(),
        "updaters": UPDATERS.names(),
        "robots": available_robots(),
        "stacks": available_stacks(),
        "scenarios": available_scenarios(),
    }
    described = {"robots": "robots", "stacks": "tasks", "scenarios": "scenarios"}
    what = args.what or list(groups)
    unknown = [w for w in what if w not in groups]
    if unknown:
        from wbc.errors import UnknownName

        raise UnknownName("list group", unknown[0], groups)
    for g in what:
        if g not in described or not groups[g]:
            print(f"{g}: {', '.join(groups[g]) if groups[g] else '-'}")
            continue
        print(f"{g}:")
        width = max(map(len, groups[g]))
        for name in groups[g]:
            print(f"  {name:<{width}}  {_description(described[g], name)}".rstrip())
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from wbc.bench import bench_all, format_report

    solvers = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
    backends = tuple(b.strip() for b in args.backends.split(",") if b.strip())
    res = bench_all(args.ticks, solvers, args.peer, backends, loops=not args.no_loops)
    print(format_report(res))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return EXIT_OK


CORE_COMMANDS = ("run", "validate", "list", "bench")
"""Commands defined here; the others live with their feature (compare, sweep, montecarlo, view,
replay, robot, schema) and are registered by importing it."""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``wbc``.

    Args:
        command: the sub-command about to run. One of :data:`CORE_COMMANDS` skips importing
            the feature modules (meshcat, Dask, the onboarding checks: about a second), which
            that command does not need; None (help, or any other command) registers them all.
    """
    from wbc import __version__

    p = argparse.ArgumentParser(prog="wbc", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"wbc {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario and write its run directory")
    r.add_argument("scenario", help="scenario name (scenarios/NAME.yaml) or YAML path")
    r.add_argument("--solver", help="override controller.solver")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override any value, e.g. controller.rate_hz=100")  # fmt: skip
    r.add_argument("--out", help="run directory (default runs/<scenario name>)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--viz", action="store_true", help="stream the run to a meshcat viewer")
    r.add_argument("--host", default="127.0.0.1", help="viewer address (with --viz)")
    r.add_argument("--port", type=int, default=None, help="viewer port (with --viz)")
    r.add_argument("--speed", type=float, default=1.0, help="viewer speed, 1 = real time")
    r.set_defaults(func=_cmd_run)

    v = sub.add_parser(
        "validate",
        help="check a scenario, stack or robot YAML",
        description="Build everything `wbc run` builds from the file, without running it. A "
        "stack is built on --robot (default: the robot its tasks are written for, else panda) "
        "with a moving `path` and a `force` profile as references, or inside --scenario.",
    )
    v.add_argument("file")
    v.add_argument("--robot", default=None, help="robot to check a stack on")
    v.add_argument(
        "--scenario", default=None, help="check a stack as the stack of this scenario instead"
    )
    v.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scenario value (also with --scenario)")  # fmt: skip
    v.set_defaults(func=_cmd_validate)

    ls = sub.add_parser("list", help="list tasks, solvers, backends, robots, stacks, scenarios")
    ls.add_argument(
        "what", nargs="*", help="tasks solvers backends updaters robots stacks scenarios"
    )
    ls.set_defaults(func=_cmd_list)

    b = sub.add_parser(
        "bench", help="tick, plant and loop costs side by side (with --peer pink: ratios to Pink)"
    )
    b.add_argument("--solvers", default="nullspace,hqp,weighted")
    b.add_argument("--ticks", type=int, default=500, help="ticks timed per stack and solver")
    b.add_argument("--peer", choices=["pink"], help="time a peer's IK step at the same states")
    b.add_argument("--backends", default="daqp,proxqp", help="the peer's QP backends")
    b.add_argument("--no-loops", action="store_true", help="skip the whole-scenario loops")
    b.add_argument("--json", help="also write the numbers as JSON")
    b.set_defaults(func=_cmd_bench)

    if command in CORE_COMMANDS:
        return p
    # commands that live with their feature
    from wbc import compare, copy_command, sweep
    from wbc.onboarding import command as robot_command
    from wbc.studies import montecarlo
    from wbc.viz import commands as viz_commands

    for module in (compare, sweep, montecarlo, viz_commands, robot_command, copy_command):
        module.add_parser(sub)
    from wbc import schema

    schema.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    argv = sys.argv[1:] if argv is None else argv
    first = next((a for a in argv if not a.startswith("-")), None)
    command = first if first in CORE_COMMANDS else None
    args = build_parser(command).parse_args(argv)
    try:
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return code
    except BrokenPipeError:  # `wbc list | head -1`: the reader left; nothing more to say
        # what is still buffered for the closed pipe goes nowhere, so the exit flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except WbcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
