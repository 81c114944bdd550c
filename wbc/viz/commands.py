"""``wbc view SCENARIO_OR_RUN_DIR``: watch a scenario run live, or replay a finished run live."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

from wbc.core.errors import WbcError
from wbc.core.exit_codes import EXIT_INTERRUPTED, EXIT_OK, EXIT_SAFETY_STOP

__all__ = ["cmd_view"]


def _is_run_dir(target: str) -> bool:
    """A directory, or a path that is not a scenario file (reported as a missing run dir)."""
    p = Path(target)
    if p.is_dir():
        return True
    looks_like_path = "/" in target or "\\" in target
    return looks_like_path and p.suffix not in (".yaml", ".yml") and not p.exists()


def cmd_view(args: argparse.Namespace) -> int:
    """Run ``wbc view``; returns the exit code.

    0 when the run ends (or the replay), 3 after a safety stop, 130 when Ctrl-C stops the run:
    one Ctrl-C stops the loop, reports it as interrupted and quits (nothing is written, so
    nothing is lost). Once the run has ended the viewer stays open until Ctrl-C (130) unless
    ``--exit``.
    """
    from wbc.viz.live import LiveView

    if not args.speed > 0 or math.isnan(args.speed):
        raise WbcError(f"--speed must be > 0 (1 = real time), got {args.speed}")
    if _is_run_dir(args.target):
        from wbc.runs.session import Session
        from wbc.viz.replay import load_run, stream_run
        from wbc.viz.scene import Scene

        if args.set or args.solver:
            raise WbcError("--set and --solver apply to a scenario, not to a run directory")
        recorded = load_run(args.target)
        scene = Scene.from_session(Session(recorded.scenario))
        stop_reason = None
        with LiveView(host=args.host, port=args.port, speed=args.speed) as view:
            print(f"viewer: {view.url}", flush=True)
            view.use_scene(scene)
            n = stream_run(view, recorded, scene)
            print(f"replayed {n} ticks of {recorded.path}", flush=True)
            _wait(args)
    else:
        from wbc.core.stop import StopKind
        from wbc.runs.runner import run
        from wbc.runs.scenario import load_scenario

        scenario = load_scenario(args.target, args.set)
        with LiveView(host=args.host, port=args.port, speed=args.speed) as view:
            print(f"viewer: {view.url}", flush=True)
            result = run(scenario, solver=args.solver, progress=False, on_step=_Announce(view))
            stats = view.stats()
            print(
                f"{scenario.name}: {stats['sim_s']:.2f} s simulated in {stats['wall_s']:.2f} s "
                f"(real-time factor {stats['real_time_factor']:.2f}, "
                f"{stats['fps']:.1f} frames/s)",
                flush=True,
            )
            if result.stop is not None and result.stop.kind is StopKind.INTERRUPTED:
                print(f"interrupted at t = {result.stop.t:.2f} s (Ctrl-C)", file=sys.stderr)
                return EXIT_INTERRUPTED
            stop_reason = result.stop_reason
            if stop_reason:
                print(f"stopped: {stop_reason}", file=sys.stderr)
            _wait(args)
    return EXIT_SAFETY_STOP if stop_reason else EXIT_OK


class _Announce:
    """The live view as ``on_step``, saying once, at the first tick, that the run is going."""

    def __init__(self, view: Callable[[object], object]):
        self.view = view
        self.announced = False

    def __call__(self, session: object) -> None:
        self.view(session)
        if not self.announced:
            self.announced = True
            print("running: Ctrl-C stops the run", flush=True)


def _wait(args: argparse.Namespace) -> None:
    if args.exit:
        return
    print("the viewer stays open; Ctrl-C to quit", flush=True)
    while True:
        time.sleep(1.0)
