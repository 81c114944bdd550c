"""``wbc bench``: the costs that matter, measured side by side in one process, read as ratios.

The machine this runs on may be shared and noisy, so every figure that has a counterpart is
measured in the same run, interleaved with it:

- the controller's tick (snapshot, updaters, rows, solve: from measurement to command) on the
  ``free_space`` stack and on ``solanes2018_asmc`` in contact, per solver, in the closed loop of
  its scenario; with ``--peer pink``, Pink's IK step (its kinematics and ``solve_ik``) at the same
  state, in the same tick, per QP backend (:mod:`wbc.cli.peer`);
- one plant step (dynamics, contact, sensor) with the flat tool in contact beside an obstacle,
  against one ``pinocchio.aba`` at the same state (the ticks are read against it too);
- a task written in Python (:class:`PythonPosture`, the slower path) against the compiled task of
  the same law, at the same states;
- whole scenarios' loops (simulated time against wall time);
- ``wbc validate`` of a bundled scenario, whole process, against importing its libraries;
- ``wbc --help``, whole process, against ``python -c pass`` (the interpreter's own start).

Speed is measured here, never asserted in tests.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.control.tasks.posture import Posture
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

STACK_CASES = (
    ("free_space", "free_space_circle", 0.0),
    ("solanes2018_asmc", "solanes2018_obstacle_midpoint", 2.0),
)
"""(stack, scenario, time [s] from which ticks count: after the approach, in contact)."""

LOOP_SCENARIOS = ("solanes2018_obstacle_midpoint", "gierlak2021_depression")
"""Scenarios whose whole loop is timed."""

PLANT_SCENARIO = "solanes2018_obstacle_midpoint"
"""The scenario of the plant-step figure (flat tool pressed on the target, beside the plate)."""

PYTHON_TASK_TICKS = 300
"""Ticks of ``solanes2018_asmc`` in contact at which a task written in Python is timed."""

WBC_ENTRY = ("-c", "import sys; from wbc.cli.main import main; sys.exit(main(sys.argv[1:]))")
"""What the console script ``wbc`` runs, as arguments of ``python``; the command's follow."""


def _stats(us: np.ndarray) -> dict[str, float]:
    us = np.asarray(us, dtype=float)
    us = us[np.isfinite(us)]
    if not us.size:
        return {"median_us": float("nan"), "p99_us": float("nan"), "ticks": 0}
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "ticks": int(us.size),
    }


def bench_tick(
    scenario_name: str, solver: str, ticks: int, t_from: float, peer: Any = None
) -> dict[str, Any]:
    """Our tick (and the peer's at the same states) over ``ticks`` closed-loop ticks.

    Args:
        scenario_name: the scenario whose stack is timed.
        solver: our solver.
        ticks: ticks timed, from ``t_from`` [s] on.
        t_from: the ticks before are run, not timed (the approach).
        peer: optional ``(problem, backends)`` of :func:`wbc.cli.peer.pink_problem`.

    Returns:
        ``median_us``, ``p99_us`` of our tick and, per peer backend, ``peer_<backend>_median_us``.
    """
    session = Session(load_scenario(scenario_name), solver)
    session.reset()
    skip = round(t_from / session.dt_control)
    ours: list[float] = []
    theirs: dict[str, list[float]] = {b: [] for b in (peer[1] if peer else ())}
    clock = time.perf_counter_ns
    for k in range(skip + ticks):
        obs = session.obs
        if not session.step():
            break
        if k < skip:
            continue
        last = session.controller.last
        assert last is not None and last.timings is not None  # the tick ran: step() was True
        ours.append(last.timings.tick_us)
        if peer is not None:
            assert obs is not None  # observed by reset() or the step before
            problem, backends = peer
            for b in backends:
                t0 = clock()
                problem.tick(obs.q, b)
                theirs[b].append((clock() - t0) * 1e-3)
    out: dict[str, Any] = {"solver": solver, **_stats(np.array(ours))}
    out["stopped"] = session.stop_reason
    for b, samples in theirs.items():
        out[f"peer_{b}_median_us"] = _stats(np.array(samples))["median_us"]
    return out


class PythonPosture(Posture):
    """The posture task (Solanes eq. 38) with its rows in NumPy, as a user writes a task.

    ``b = kp (q0 - q) - kv v`` into the view of the stack's buffer it was given (``A = I`` is
    written once by ``bind``): the same rows as the compiled ``posture``, by the slower path.
    The bench times it against the compiled task; the tests put it in a stack beside compiled
    tasks (``tests/test_python_task.py``).
    """

    def compute(self, snap) -> None:
        """Eq. (38) in NumPy."""
        p = self.params
        np.subtract(self.q0, snap.q, out=self.error)
        assert self.b is not None  # an equality task: bound with its b
        self.b[:] = p.kp * self.error - p.kv * snap.v


def bench_python_task(ticks: int = PYTHON_TASK_TICKS) -> dict[str, Any]:
    """``compute`` of the compiled ``posture`` and of :class:`PythonPosture` at the same states.

    The states are those of ``solanes2018_asmc`` in contact (its posture task's parameters); each
    task's compute is timed at every tick, the two interleaved.
    """
    _, scenario_name, t_from = STACK_CASES[1]
    session = Session(load_scenario(scenario_name))
    session.reset()
    compiled = next(t for t in session.controller.stack.tasks if isinstance(t, Posture))
    python = PythonPosture(compiled.params, compiled.ctx)
    python.bind(np.zeros_like(compiled.A), np.zeros_like(compiled.b))
    clock = time.perf_counter_ns
    skip = round(t_from / session.dt_control)
    a, b = [], []
    for k in range(skip + ticks):
        if not session.step():
            break
        if k < skip:
            continue
        last = session.controller.last
        assert last is not None and last.snapshot is not None  # the tick ran: step() was True
        snap = last.snapshot
        t0 = clock()
        compiled.compute(snap)
        t1 = clock()
        python.compute(snap)
        t2 = clock()
        a.append((t1 - t0) * 1e-3)
        b.append((t2 - t1) * 1e-3)
    return {
        "task": "posture",
        "compiled_median_us": _stats(np.array(a))["median_us"],
        "python_median_us": _stats(np.array(b))["median_us"],
        "ticks": len(a),
    }


def machine() -> str:
    """The machine a bench ran on: processor, cores, Python, Pinocchio."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
        cpu = names[0] if names else cpu
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"Pinocchio {pin.__version__}")  # fmt: skip


def bench_plant(scenario_name: str = PLANT_SCENARIO) -> dict[str, Any]:
    """One plant step with the flat tool in contact beside an obstacle, and one ``aba`` there.

    Every control period of the closed loop is timed by the simulator; the periods that end with
    every face point in contact and an obstacle touching the tool's side are kept, and at each of
    them ``pinocchio.aba`` is timed at the plant's state (the plant's own model).
    """
    session = Session(load_scenario(scenario_name))
    session.reset()
    sim = session.sim
    model = sim.plant.model
    data = model.createData()
    clock = time.perf_counter_ns
    step_us, aba_us, all_us = [], [], []
    for _ in range(session.n_ticks):
        if not session.step():
            break
        st = sim.plant.state
        all_us.append(sim.step_us)
        c = st.contact
        if c is None or not np.all(c.penetration > 0) or not any(c.obstacle_touched):
            continue
        step_us.append(sim.step_us)
        tau = st.tau
        samples = []
        for _ in range(5):
            t0 = clock()
            pin.aba(model, data, st.q, st.v, tau)
            samples.append((clock() - t0) * 1e-3)
        aba_us.append(float(np.median(samples)))
    s = _stats(np.array(step_us))
    return {
        "scenario": scenario_name,
        "step_median_us": s["median_us"],
        "step_p99_us": s["p99_us"],
        "steps_beside_obstacle": s["ticks"],
        "step_median_all_us": _stats(np.array(all_us))["median_us"],
        "aba_median_us": _stats(np.array(aba_us))["median_us"],
    }


def bench_loop(scenario_name: str) -> dict[str, Any]:
    """A whole scenario's loop: simulated time and the loop's wall time [s]."""
    record = run(load_scenario(scenario_name), progress=False)
    return {
        "scenario": scenario_name,
        "duration_s": record.metrics["duration_s"],
        "wall_s": record.wall_s,
        "completed": record.stop is None,
    }


def _process_s(args: list[str], repeats: int = 3) -> float:
    """Median wall time [s] of a fresh Python process running ``args``.

    Bytecode is cached as in an installed package (pip compiles a wheel's modules): with
    ``PYTHONDONTWRITEBYTECODE`` set, an editable checkout would compile all of ``wbc`` in every
    process, which no installed copy does.
    """
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def bench_validate(scenario_name: str = "solanes2018_obstacle_midpoint") -> dict[str, float]:
    """``wbc validate`` of a bundled scenario against ``import pinocchio, pydantic, yaml``."""
    from wbc.core.spec import resolve_named_file

    path = str(resolve_named_file(scenario_name, "scenarios"))
    imports = ["-c", "import pinocchio, pydantic, yaml"]
    validate = WBC_ENTRY
    _process_s([*validate, "validate", path], 1)  # writes the bytecode cache, untimed
    a, b = [], []
    for _ in range(3):  # interleaved
        a.append(_process_s([*validate, "validate", path], 1))
        b.append(_process_s(imports, 1))
    return {"validate_s": float(np.median(a)), "imports_s": float(np.median(b))}


def bench_help(repeats: int = 11) -> dict[str, float]:
    """``wbc --help`` against ``python -c pass``: whole processes, interleaved, medians [s].

    Args:
        repeats: processes of each kind; their medians are returned.
    """
    _process_s([*WBC_ENTRY, "--help"], 1)  # writes the bytecode cache, untimed
    a, b = [], []
    for _ in range(repeats):  # interleaved
        a.append(_process_s([*WBC_ENTRY, "--help"], 1))
        b.append(_process_s(["-c", "pass"], 1))
    return {"help_s": float(np.median(a)), "python_s": float(np.median(b))}


def bench_all(
    ticks: int = 500,
    solvers: tuple[str, ...] = ("nullspace", "hqp", "weighted"),
    peer: str | None = None,
    backends: tuple[str, ...] = ("daqp", "proxqp"),
    loops: bool = True,
    progress: bool = True,
) -> dict[str, Any]:
    """Everything of the module docstring, as one mapping (what ``--json`` writes)."""

    def say(msg: str) -> None:
        if progress:
            print(msg, file=sys.stderr, flush=True)

    out: dict[str, Any] = {"ticks": ticks, "stacks": {}, "peer": None}
    for stack, scenario_name, t_from in STACK_CASES:
        peer_problem = None
        if peer == "pink":
            from wbc.cli.peer import _check_backend, pink_problem

            for b in backends:
                _check_backend(b)
            robot = Session(load_scenario(scenario_name)).robot
            peer_problem = (pink_problem(robot), backends)
        rows = {}
        for solver in solvers:
            say(f"tick: {stack} with {solver} ({scenario_name}) ...")
            rows[solver] = bench_tick(scenario_name, solver, ticks, t_from, peer_problem)
        out["stacks"][stack] = rows
        if peer_problem is not None:
            # the peer's figure of a stack: the median over every solver's run (the same states)
            per_backend = {}
            for b in backends:
                values = [r[f"peer_{b}_median_us"] for r in rows.values()]
                per_backend[b] = {"median_us": float(np.median(values))}
            out.setdefault("peer_by_stack", {})[stack] = per_backend
    if peer == "pink":
        out["peer"] = {"name": "pink", "backends": list(backends)}
    say("plant step ...")
    out["plant"] = bench_plant()
    say("a task written in Python ...")
    out["python_task"] = bench_python_task()
    out["machine"] = machine()
    if loops:
        out["loops"] = {}
        for name in LOOP_SCENARIOS:
            say(f"loop: {name} ...")
            out["loops"][name] = bench_loop(name)
    say("wbc validate ...")
    out["validate"] = bench_validate()
    say("wbc --help ...")
    out["help"] = bench_help()
    return out


def format_report(res: dict[str, Any]) -> str:
    """The markdown tables of :func:`bench_all` (times in us, ratios in the same run)."""
    lines = []
    peer = res.get("peer_by_stack", {})
    backends = res["peer"]["backends"] if res.get("peer") else []
    aba = res["plant"]["aba_median_us"]
    lines += [f"Machine: {res.get('machine', machine())}", ""]
    head = "| stack | solver | median [us] | p99 [us] | p99/median | / aba |"
    sep = "|---|---|---|---|---|---|"
    for b in backends:
        head += f" / Pink-{b} |"
        sep += "---|"
    lines += [head, sep]
    for stack, rows in res["stacks"].items():
        for solver, r in rows.items():
            line = (
                f"| {stack} | {solver} | {r['median_us']:.1f} | {r['p99_us']:.1f} | "
                f"{r['p99_us'] / r['median_us']:.2f} | {r['median_us'] / aba:.0f} |"
            )
            for b in backends:
                line += f" {r['median_us'] / peer[stack][b]['median_us']:.2f} |"
            lines.append(line)
    if peer:
        lines.append("")
        lines.append("| stack | " + " | ".join(f"Pink-{b} median [us]" for b in backends) + " |")
        lines.append("|---|" + "---|" * len(backends))
        for stack, per in peer.items():
            cells = " | ".join(f"{per[b]['median_us']:.1f}" for b in backends)
            lines.append(f"| {stack} | {cells} |")
    p = res["plant"]
    lines += [
        "",
        "| plant step beside an obstacle | median [us] | p99 [us] | one aba [us] | step / aba |",
        "|---|---|---|---|---|",
        f"| {p['scenario']} ({p['steps_beside_obstacle']} periods) | {p['step_median_us']:.1f} | "
        f"{p['step_p99_us']:.1f} | {p['aba_median_us']:.2f} | "
        f"{p['step_median_us'] / p['aba_median_us']:.1f} |",
    ]
    pt = res.get("python_task")
    if pt:
        lines += [
            "",
            "| task `posture` in contact | compiled [us] | written in Python [us] | ratio |",
            "|---|---|---|---|",
            f"| compute, {pt['ticks']} ticks | {pt['compiled_median_us']:.2f} | "
            f"{pt['python_median_us']:.2f} | "
            f"{pt['python_median_us'] / pt['compiled_median_us']:.1f} |",
        ]
    if res.get("loops"):
        lines += ["", "| scenario | simulated [s] | loop wall [s] | simulated / wall |",
                  "|---|---|---|---|"]  # fmt: skip
        for name, r in res["loops"].items():
            lines.append(
                f"| {name} | {r['duration_s']:.1f} | {r['wall_s']:.2f} | "
                f"{r['duration_s'] / r['wall_s']:.1f} |"
            )
    v = res["validate"]
    lines += [
        "",
        f"`wbc validate` (whole process): {v['validate_s']:.2f} s; "
        f"`import pinocchio, pydantic, yaml`: {v['imports_s']:.2f} s; ratio "
        f"{v['validate_s'] / v['imports_s']:.2f}",
    ]
    h = res["help"]
    lines.append(
        f"`wbc --help` (whole process): {h['help_s']:.3f} s; `python -c pass`: "
        f"{h['python_s']:.3f} s; ratio {h['help_s'] / h['python_s']:.2f}"
    )
    return "\n".join(lines)
