"""Command line: ``wbc run | validate | list | bench | compare | sweep | montecarlo | study``.

Also ``view``, ``robot``, ``copy``, ``schema`` and ``hw``; ``--pack DIR`` loads a pack first,
``--debug`` prints an error's chain of causes.
Exit codes: 0 success; 2 bad input (the message names the file, the place and the cause);
3 the run ended in a safety stop (outputs are still written, with the reason); 4 a multi-run
command finished but some runs raised or were lost (their rows say why); 130 interrupted;
141 the standard output was closed early (``wbc list | head -1``), quietly.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path

from wbc.core.defaults import (
    DEFAULT_SUCCESS,
    DEFAULT_TOOL,
    HW_BACKENDS,
    HW_OVERRUN_POLICIES,
    HW_REALTIME_CHOICES,
    HW_START_TOLERANCE,
    HW_WATCHDOG_PERIODS,
    SENSOR_THICKNESS,
)
from wbc.core.errors import WbcError, placed
from wbc.core.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_INTERRUPTED,
    EXIT_OK,
)
from wbc.studies.cluster import add_cluster_arguments


def _cmd_run(args: argparse.Namespace) -> int:
    from wbc.core.interrupts import TerminateAsInterrupt
    from wbc.runs.rundir import check_out_dir, default_out_dir
    from wbc.runs.runner import run
    from wbc.runs.scenario import load_scenario
    from wbc.viz.console import write_and_report

    also = []
    if args.mcap:  # checked before the run: a missing extra is one line, not a lost run
        from wbc.runs.mcap_log import check_mcap_installed, write_run_mcap

        check_mcap_installed()
        also.append(write_run_mcap)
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
    return write_and_report(result, out, also)


def _stack_robot(spec) -> str:
    """The bundled robot a stack's tasks are written for (``check_robot``), panda by default."""
    from wbc.control.tasks import TASKS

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
    from wbc.core.errors import ScenarioError
    from wbc.core.spec import load_yaml, resolve_any_declaration, validate
    from wbc.model.robot import RobotModel, RobotSpec
    from wbc.runs.scenario import load_scenario
    from wbc.runs.session import Session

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
        from wbc.control.formulation import build_formulation
        from wbc.control.stack import StackSpec, build_stack
        from wbc.control.tasks import TaskContext
        from wbc.model.robot import load_robot
        from wbc.runs.checker import default_references

        spec = validate(StackSpec, data, path)
        robot = load_robot(args.robot or _stack_robot(spec))
        try:
            formulation = build_formulation(spec.formulation, robot.nv)
        except WbcError as exc:
            raise placed(str(path), "formulation", exc) from exc
        ctx = TaskContext(robot, formulation, 0.02, default_references(robot))
        built = build_stack(spec, ctx, path)
        print(f"{path}: valid stack on {robot.name}\n{built.describe()}")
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
    from wbc.control.tasks import TASKS
    from wbc.control.updaters import UPDATERS
    from wbc.core.packs import load_packs
    from wbc.model.robot import available_robots
    from wbc.runs.scenario import available_scenarios, available_stacks
    from wbc.solvers import SOLVERS
    from wbc.solvers.weighted import available_backends
    from wbc.viz.figure_registry import FIGURES

    groups = {
        "tasks": TASKS.names(),
        "solvers": SOLVERS.names(),
        "backends": available_backends(),
        "updaters": UPDATERS.names(),
        "figures": FIGURES.names(),
        "packs": [f"{name} ({origin})" for name, origin in load_packs().items()],
        "robots": available_robots(),
        "stacks": available_stacks(),
        "scenarios": available_scenarios(),
    }
    described = {"robots": "robots", "stacks": "tasks", "scenarios": "scenarios"}
    what = args.what or list(groups)
    unknown = [w for w in what if w not in groups]
    if unknown:
        from wbc.core.errors import UnknownName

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
    from wbc.cli.bench import bench_all, format_report

    solvers = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
    backends = tuple(b.strip() for b in args.backends.split(",") if b.strip())
    res = bench_all(args.ticks, solvers, args.peer, backends, loops=not args.no_loops)
    print(format_report(res))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return EXIT_OK


class DeferredCommand:
    """The command function ``module.function``, imported only when its command runs.

    The modules that do a command's work import Pinocchio, NumPy, pydantic or Dask at their
    top; naming their command functions here keeps ``wbc --help``, every ``wbc CMD --help`` and a
    usage error free of those imports.
    """

    def __init__(self, module: str, function: str) -> None:
        self.module = module
        self.function = function

    def resolve(self) -> Callable[[argparse.Namespace], int]:
        """Import the module and return the command function."""
        return getattr(importlib.import_module(self.module), self.function)

    def __call__(self, args: argparse.Namespace) -> int:
        """Run the command on the parsed arguments; returns its exit code."""
        return self.resolve()(args)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wbc``: every command, declared without importing its work."""
    from wbc import __version__

    p = argparse.ArgumentParser(prog="wbc", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"wbc {__version__}")
    p.add_argument("--debug", action="store_true",
                   help="on an error, also print its chain of causes (a traceback)")  # fmt: skip
    p.add_argument("--pack", action="append", default=[], metavar="DIR",
                   help="load the pack in folder DIR (its tasks, updaters, figures, studies) "
                   "before the command; repeatable, as is WBC_PACKS")  # fmt: skip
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
    r.add_argument("--mcap", action="store_true",
                   help="also write timeseries.mcap (Foxglove, PlotJuggler)")  # fmt: skip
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

    ls = sub.add_parser(
        "list",
        help="list tasks, solvers, backends, updaters, figures, packs, robots, stacks, scenarios",
    )
    ls.add_argument(
        "what",
        nargs="*",
        help="tasks solvers backends updaters figures packs robots stacks scenarios",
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

    for add in (_add_compare, _add_sweep, _add_montecarlo, _add_view, _add_robot, _add_copy,
                _add_schema, _add_hw):  # fmt: skip
        add(sub)
    from wbc.studies import command as study_command  # argparse only: `wbc study`

    study_command.add_parser(sub)
    return p


def _add_compare(sub: argparse._SubParsersAction) -> None:
    """``wbc compare`` (:mod:`wbc.studies.compare`)."""
    c = sub.add_parser("compare", help="one scenario through several solvers or stacks")
    c.add_argument("scenario", help="scenario name or YAML path")
    c.add_argument("--solvers", help="comma-separated solver names, e.g. nullspace,hqp,weighted")
    c.add_argument("--stacks", help="comma-separated stack names (tasks/NAME.yaml)")
    c.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override applied to every variant")  # fmt: skip
    add_cluster_arguments(c)
    c.add_argument("--out", required=True, help="directory of the runs and the table")
    c.set_defaults(func=DeferredCommand("wbc.studies.compare", "_cmd_compare"))


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    """``wbc sweep`` (:mod:`wbc.studies.sweep`)."""
    s = sub.add_parser("sweep", help="run a scenario over a grid of parameter values")
    s.add_argument("scenario", help="scenario name or YAML path")
    s.add_argument("--vary", action="append", default=[], metavar="PATH=V1,V2,...",
                   help="varied values, e.g. controller.rate_hz=50,100 (repeat: grid)")  # fmt: skip
    s.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override applied to every variant")  # fmt: skip
    s.add_argument(
        "--success",
        default=DEFAULT_SUCCESS,
        metavar="EXPR",
        help=f"success criterion of summary.md, e.g. 'force_rms<2' (default: {DEFAULT_SUCCESS})",
    )
    add_cluster_arguments(s)
    s.add_argument("--quantities", help="extra comma-separated columns to overlay")
    s.add_argument("--out", required=True, help="directory of the runs, table and figures")
    s.set_defaults(func=DeferredCommand("wbc.studies.sweep", "_cmd_sweep"))


def _add_montecarlo(sub: argparse._SubParsersAction) -> None:
    """``wbc montecarlo`` (:mod:`wbc.studies.montecarlo`)."""
    m = sub.add_parser("montecarlo", help="a robustness study over sampled values")
    m.add_argument("scenario", help="scenario name or YAML path")
    m.add_argument("--runs", type=int, required=True, help="number of runs")
    m.add_argument(
        "--sample",
        action="append",
        default=[],
        metavar="PATH=DIST",
        help="sampled value: uniform(a,b), normal(mu,sigma), loguniform(a,b), "
        "int(a,b), choice(v1,v2,...) or seed (repeat)",
    )
    m.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="override applied to every run",
    )
    m.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    m.add_argument(
        "--success",
        default=DEFAULT_SUCCESS,
        metavar="EXPR",
        help="what a successful run is, e.g. 'contact_loss_s==0 and "
        f"limit_excess_max<1' (default: {DEFAULT_SUCCESS})",
    )
    m.add_argument("--bins", type=int, default=5, help="bins of a sampled number (default 5)")
    m.add_argument("--metrics", help="comma-separated metrics of summary.md")
    m.add_argument(
        "--no-timeseries",
        action="store_true",
        help="no run directories, only the dataset (large studies)",
    )
    m.add_argument(
        "--artifacts", action="store_true", help="also write each run's figures and replay"
    )
    add_cluster_arguments(m)
    m.add_argument("--out", required=True, help="directory of the study")
    m.set_defaults(func=DeferredCommand("wbc.studies.montecarlo", "_cmd_montecarlo"))


def _add_view(sub: argparse._SubParsersAction) -> None:
    """``wbc view`` (:mod:`wbc.viz.commands`)."""
    v = sub.add_parser(
        "view",
        help="run a scenario live in a meshcat viewer, or replay a run directory live",
        description="Stream a scenario's closed loop (or a finished run directory) to a meshcat "
        "viewer at SPEED x real time; the viewer's URL is printed. Ctrl-C stops the run and "
        "quits (exit 130); `wbc view` writes nothing (`wbc run --viz` writes the run folder).",
    )
    v.add_argument(
        "target",
        metavar="SCENARIO_OR_RUN_DIR",
        help="scenario name or YAML path, or a run directory written by `wbc run`",
    )
    v.add_argument("--speed", type=float, default=1.0, help="1 = real time (default)")
    v.add_argument("--host", default="127.0.0.1", help="viewer address (default 127.0.0.1)")
    v.add_argument("--port", type=int, default=None, help="viewer port (default: first free)")
    v.add_argument("--solver", help="override controller.solver (scenario only)")
    v.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scenario value (scenario only)")  # fmt: skip
    v.add_argument("--exit", action="store_true",
                   help="quit when the run ends instead of keeping the viewer open")  # fmt: skip
    v.set_defaults(func=DeferredCommand("wbc.viz.commands", "cmd_view"))


def _add_robot(sub: argparse._SubParsersAction) -> None:
    """``wbc robot init`` (:mod:`wbc.onboarding.command`)."""
    r = sub.add_parser("robot", help="robot descriptions: `wbc robot init` for a new arm")
    rs = r.add_subparsers(dest="robot_command", required=True)
    i = rs.add_parser(
        "init",
        help="write a robot file from a URDF and check it on the free-space circle",
        description="Write a commented robot file for an arm from its URDF (a file, or --package "
        "and --path): the sensor and tool on --flange, a home with the tool pointing down, the "
        "URDF's limits and friction; then run the free-space circle over its full length with "
        "every solver.",
    )
    i.add_argument("urdf", nargs="?", default=None, help="URDF file (or --package and --path)")
    i.add_argument(
        "--package", help="Python distribution shipping the URDF, e.g. example-robot-data"
    )
    i.add_argument("--path", help="the URDF's path inside the package's share folder")
    i.add_argument("--flange", help="link the sensor is mounted on (missing: list the candidates)")
    i.add_argument("--tool", default=DEFAULT_TOOL,
                   help="flat:SIZE_XxSIZE_YxTHICKNESS or ball:RADIUS, in metres "
                   f"(default {DEFAULT_TOOL})")  # fmt: skip
    i.add_argument("--lock", action="append", default=[], metavar="JOINT",
                   help="hold a joint (a gripper's) at its neutral value; repeatable")  # fmt: skip
    i.add_argument("--name", help="robot name (default: the URDF's)")
    i.add_argument("--out", help="file to write (default NAME.yaml); missing folders are created")
    i.add_argument("--sensor-thickness", type=float, default=SENSOR_THICKNESS,
                   help=f"[m] default {SENSOR_THICKNESS:g}")  # fmt: skip
    i.add_argument("--force", action="store_true",
                   help="overwrite an existing file (without it, none is touched)")  # fmt: skip
    i.add_argument("--circle-duration", type=float, default=None,
                   help="[s] of each solver's circle run; 0 skips them (default: the "
                   "scenario's full length, as `wbc run free_space_circle` runs it)")  # fmt: skip
    i.set_defaults(func=DeferredCommand("wbc.onboarding.command", "_cmd_init"))


def _add_hw(sub: argparse._SubParsersAction) -> None:
    """``wbc hw run`` (:mod:`wbc.hw.command`)."""
    h = sub.add_parser("hw", help="run a scenario's controller on a robot: `wbc hw run`")
    hs = h.add_subparsers(dest="hw_command", required=True)
    r = hs.add_parser(
        "run",
        help="run a scenario's controller on a robot at its control rate",
        description="Run the scenario's controller at controller.rate_hz on a robot interface "
        "(franka: a Franka arm through pylibfranka, wbc[franka]; simulator: the package's plant "
        "in real time) and write the run directory of `wbc run`, with the loop's timing. The "
        "start is refused when the arm is farther than --start-tolerance from initial.q.",
    )
    r.add_argument("scenario", help="scenario name or YAML path")
    r.add_argument("--backend", choices=HW_BACKENDS, default="franka", help="default franka")
    r.add_argument("--host", default="127.0.0.1", help="the arm's address (franka)")
    r.add_argument("--realtime", choices=HW_REALTIME_CHOICES, default="enforce",
                   help="libfranka's real-time policy (ignore: no real-time kernel, a "
                   "simulator)")  # fmt: skip
    r.add_argument("--dry-run", action="store_true", help="compute and record, send nothing")
    r.add_argument("--solver", help="override controller.solver")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override any value, e.g. controller.rate_hz=100")  # fmt: skip
    r.add_argument("--duration", type=float, default=None, help="[s] default: the scenario's")
    r.add_argument("--overrun", choices=HW_OVERRUN_POLICIES, default="hold",
                   help="a late command: hold the last one or stop (default hold)")  # fmt: skip
    r.add_argument("--deadline-fraction", type=float, default=1.0,
                   help="a period's deadline, a fraction of the period (default 1)")  # fmt: skip
    r.add_argument("--watchdog-periods", type=int, default=HW_WATCHDOG_PERIODS,
                   help="periods without a fresh measurement that stop the arm "
                   f"(default {HW_WATCHDOG_PERIODS})")  # fmt: skip
    r.add_argument("--start-tolerance", type=float, default=HW_START_TOLERANCE,
                   help=f"[rad] default {HW_START_TOLERANCE:g}")  # fmt: skip
    r.add_argument("--out", help="run directory (default runs/<scenario name>)")
    r.set_defaults(func=DeferredCommand("wbc.hw.command", "cmd_hw_run"))


def _add_copy(sub: argparse._SubParsersAction) -> None:
    """``wbc copy`` (:mod:`wbc.cli.copy_command`)."""
    c = sub.add_parser(
        "copy",
        help="copy a bundled scenario, stack or robot into a file of your own to edit",
        description="Write the bundled file NAME (see `wbc list scenarios stacks robots`) to "
        "DEST, a new file or a folder (default: NAME.yaml here). Nothing is overwritten.",
    )
    c.add_argument("name", help="bundled name, or scenarios/NAME, tasks/NAME, robots/NAME")
    c.add_argument("dest", nargs="?", default=None, help="new file or existing folder")
    c.set_defaults(func=DeferredCommand("wbc.cli.copy_command", "_cmd_copy"))


def _add_schema(sub: argparse._SubParsersAction) -> None:
    """``wbc schema`` (:mod:`wbc.cli.schema`)."""
    s = sub.add_parser(
        "schema",
        help="write the JSON Schemas of scenario, stack and robot files (for editors)",
        description="Write scenario.schema.json, stack.schema.json and robot.schema.json, "
        "generated from the declaration models and the registered tasks, updaters and "
        "solvers. In a checkout, `wbc schema --out schemas` regenerates the shipped ones.",
    )
    s.add_argument("--out", required=True, help="folder to write them into (created if needed)")
    s.set_defaults(func=DeferredCommand("wbc.cli.schema", "_cmd_schema"))


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    args = build_parser().parse_args(argv)  # None: sys.argv[1:]
    try:
        if args.pack:
            from wbc.core.packs import load_pack

            for folder in args.pack:
                load_pack(folder)
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return code
    except BrokenPipeError:  # `wbc list | head -1`: the reader left; nothing more to say
        # what is still buffered for the closed pipe goes nowhere, so the exit flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except WbcError as exc:
        if args.debug:  # the chain: each re-placed error keeps its cause (raise ... from exc)
            import traceback

            traceback.print_exception(exc, file=sys.stderr)
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
