"""The shape of the code: contracts of every registered entry, one-way dependencies, the three
parts of a tick (simulator, controller, recorder) and the typed results between them."""

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from wbc.cli.main import main
from wbc.control.formulation import FORMULATIONS
from wbc.control.references import REFERENCES
from wbc.control.tasks import TASKS
from wbc.control.tasks.force_equality import ForceEquality
from wbc.control.updaters import UPDATERS
from wbc.core.errors import ScenarioError, WbcError
from wbc.core.stop import StopKind
from wbc.core.timeseries import Column, Recorder
from wbc.model.tool_shape import TOOL_SHAPES
from wbc.runs import checker
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.sim.simulator import Observation, Simulator
from wbc.viz.artifacts import write_run

PACKAGE = Path(__file__).resolve().parent.parent / "wbc"


# -- the contract checker over every registry ------------------------------------------------
@pytest.mark.parametrize("name", TASKS.names())
def test_every_task_keeps_the_contract(name):
    checker.check_task(name)


@pytest.mark.parametrize("name", UPDATERS.names())
def test_every_updater_keeps_the_contract(name):
    checker.check_updater(name)


@pytest.mark.parametrize("name", REFERENCES.names())
def test_every_reference_keeps_the_contract(name):
    checker.check_reference(name)


@pytest.mark.parametrize("name", FORMULATIONS.names())
def test_every_formulation_keeps_the_contract(name):
    checker.check_formulation(name)


@pytest.mark.parametrize("kind", TOOL_SHAPES.names())
def test_every_tool_shape_keeps_the_contract(kind):
    checker.check_tool_shape(kind)


def test_the_checker_catches_a_broken_reset_and_an_unwritten_column(monkeypatch):
    monkeypatch.setattr(ForceEquality, "reset", lambda self: None)
    with pytest.raises(checker.ContractError, match="reset"):
        checker.check_task("force_equality")
    monkeypatch.undo()
    monkeypatch.setattr(ForceEquality, "write_columns", lambda self, row: None)
    with pytest.raises(checker.ContractError, match=r"not written.*u_z_plus"):
        checker.check_task("force_equality")


# -- dependencies point one way --------------------------------------------------------------
def _run_time_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (annotations only)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _import_graph() -> dict[str, set[str]]:
    """Module -> the wbc modules it imports at run time (module level and inside functions)."""
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    graph = {m: set() for m in modules}
    for m, path in modules.items():
        for node in _run_time_nodes(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            else:
                continue
            graph[m] |= {n for n in names if n in modules and n != m}
    return graph


def test_the_import_graph_has_no_cycle():
    graph = _import_graph()
    assert len(graph) > 40 and sum(map(len, graph.values())) > 100  # it did find the package
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(u):
        state[u] = 1
        path.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*path[path.index(v) :], v]))
            if v not in state:
                visit(v)
        path.pop()
        state[u] = 2

    for u in sorted(graph):
        if u not in state:
            visit(u)


_BELOW_RUNS = {"core", "model", "solvers", "control", "sim"}
WING_IMPORTS = {
    "core": set(),
    "model": {"core"},
    "solvers": {"core"},
    "control": {"core", "model", "solvers"},
    "sim": {"core", "model"},
    "runs": _BELOW_RUNS,
    "viz": _BELOW_RUNS | {"runs"},
    "studies": _BELOW_RUNS | {"runs", "viz"},
    "hw": _BELOW_RUNS | {"runs", "viz"},
    "onboarding": _BELOW_RUNS | {"runs"},
    "papers": _BELOW_RUNS | {"runs", "viz", "studies"},
    "cli": _BELOW_RUNS | {"runs", "viz", "studies", "hw", "onboarding"},
}
"""The wings of the package and the wings each may import (the arrows point one way)."""


def _wing(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "bundled":
        return "core"  # the package's own __init__ (its version) and the bundled declarations
    return parts[1]


def test_the_package_root_holds_only_wings():
    flat = sorted(p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py")
    assert flat == [], f"modules outside the wings: {flat}"
    wings = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert wings - {"bundled"} == set(WING_IMPORTS)


def test_every_import_between_wings_follows_an_allowed_arrow():
    graph = _import_graph()
    wrong = sorted(
        f"{m} -> {n}"
        for m, targets in graph.items()
        for n in targets
        if _wing(n) != _wing(m) and n != "wbc._core" and _wing(n) not in WING_IMPORTS[_wing(m)]
    )
    assert wrong == []
    # no generic wing imports a paper pack: the registries find the packs (wbc.core.packs)
    assert not [m for m, ts in graph.items() if _wing(m) != "papers" and any(
        _wing(n) == "papers" for n in ts)]  # fmt: skip


def test_the_controller_loads_no_plant_no_pack_and_no_run_wing():
    code = (
        "import sys, wbc.control.controller\n"
        "print(sorted({m.split('.')[1] for m in sys.modules if m.startswith('wbc.')}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert eval(out.stdout) == ["_core", "bundled", "control", "core", "model", "solvers"]


def test_the_arrows_admit_no_cycle_between_wings():
    state: dict[str, int] = {}

    def visit(w):
        state[w] = 1
        for v in WING_IMPORTS[w]:
            assert state.get(v) != 1, f"wing cycle through {w} -> {v}"
            if v not in state:
                visit(v)
        state[w] = 2

    for w in WING_IMPORTS:
        if w not in state:
            visit(w)


def test_the_pseudoinverse_solver_loads_no_pinocchio_casadi_or_proxsuite():
    code = (
        "import sys, wbc.solvers.nullspace\n"
        "from wbc.solvers import SOLVERS\n"
        "SOLVERS.get('nullspace')\n"
        "print(sorted(m for m in ('pinocchio', 'casadi', 'proxsuite', 'qpsolvers') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# -- declared contracts between the parts ----------------------------------------------------
def test_an_updater_on_the_wrong_task_type_is_refused_with_the_place():
    with pytest.raises(ScenarioError) as err:
        Session(
            load_scenario(
                "solanes2018_obstacle_midpoint",
                ["controller.updaters=[{type: switching_gain, task: pose_tracking}]"],
            )
        )
    assert err.value.path == "controller.updaters[0].task"
    assert err.value.file.endswith("solanes2018_obstacle_midpoint.yaml")
    assert "ForceEquality" in err.value.cause and "pose_tracking" in err.value.cause


def test_unknown_solver_options_exit_2_with_the_solver_and_its_options(capsys):
    code = main(["validate", "scenarios/free_space_circle.yaml", "--set",
                 "controller.solver_options={hqp: {eps_abs: 1.0e-6, polsh: false}}"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2
    assert "controller.solver_options.hqp.polsh" in err
    assert "did you mean 'polish'" in err and "max_iter" in err
    # the flat form of the first version names what is expected instead
    code = main(["validate", "scenarios/free_space_circle.yaml", "--set",
                 "controller.solver_options={backend: daqp}"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "one mapping of options per solver name" in err


class _Writer:
    def __init__(self, names):
        self.names = names

    def columns(self):
        return [Column(n, "N", "test") for n in self.names]

    def write_columns(self, row):
        row[:] = np.arange(len(self.names))


def test_the_recorder_refuses_two_writers_of_one_column():
    with pytest.raises(WbcError, match="'force_n' is declared by both a and b"):
        Recorder([("a", _Writer(["force_n"])), ("b", _Writer(["x", "force_n"]))], 10)
    rec = Recorder([("a", _Writer(["f1", "f2"]))], 2)
    for k in range(5):  # past the rows allocated: it grows
        rec.write(k)
    cols = rec.columns()
    assert cols["f2"].tolist() == [1.0] * 5 and cols.units["f1"] == "N"


def test_units_in_the_parquet_come_from_the_declarations(tmp_path):
    record = run(load_scenario("solanes2018_obstacle_midpoint", ["duration=0.2"]), progress=False)
    write_run(record, tmp_path, artifacts=False)
    schema = pq.read_schema(tmp_path / "timeseries.parquet")
    unit = {f.name: f.metadata[b"unit"].decode() for f in schema}
    assert unit["force_n"] == "N" and unit["qd3"] == "rad/s" and unit["cmd1"] == "rad/s^2"
    assert unit["u_z_plus"] == "m/s^2" and unit["phi_eq_alpha"] == "N m"
    assert unit["phi_in_x"] == "N" and unit["active_in_y"] == "-"
    assert all(unit[name] for name in unit), [n for n in unit if not unit[n]]


def test_the_simulator_keeps_a_gymnasium_style_contract():
    session = Session(load_scenario("static_press", ["duration=1.0"]))
    sim: Simulator = session.sim
    with pytest.raises(WbcError, match="before reset"):
        sim.step(np.zeros(session.robot.nv))
    obs = sim.reset(seed=0)
    assert isinstance(obs, Observation) and obs.t == 0.0 and not obs.stopped
    assert sim.dt == pytest.approx(1.0 / session.scenario.spec.controller.rate_hz)
    hold = np.zeros(session.robot.nv)
    for k in range(1, 4):
        obs = sim.step(hold)
        assert obs.t == pytest.approx(k * sim.dt)
        assert sim.plant.t == pytest.approx(k * sim.dt)  # every plant substep of the period
    session.reset()
    for _ in range(session.n_ticks):  # the static press: the tool ends 2 mm deep
        assert session.step()
    truth = sim.truth
    assert truth.force_normal > 0 and truth.penetration_max > 0
    # the measurement is the sensor's (filtered, sampled), the truth apart from it
    assert not np.array_equal(session.obs.wrench_in_tool, truth.wrench_in_tool)
    assert sim.reset(seed=0).t == 0.0 and sim.truth.force_normal == 0.0


def test_a_safety_stop_is_typed_with_the_value_that_crossed():
    scenario = load_scenario("static_press", ["plant.safety.max_normal_force=10"])
    record = run(scenario, progress=False)
    stop = record.stop
    assert stop.kind is StopKind.NORMAL_FORCE
    assert stop.limit == 10.0 and stop.value > 10.0
    assert record.metrics["stop_reason"] == str(stop)
