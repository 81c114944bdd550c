"""Packs: a folder of one's own tasks and figures, found the way the paper packs are found.

A small pack is written into a temporary folder here (a task damping the joints, qdd = -kv v,
with its rows in NumPy, and a figure of its own), then used the three ways a user would: named
by a scenario (``packs:``), given on the command line (``wbc --pack DIR``) and in ``WBC_PACKS``.
Every use runs in a fresh process: the registries are the process's, and a pack is imported
once per process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest

PACK_INIT = '''
"""A pack of one task and one figure (a test's)."""
from wbc.control.tasks import TASKS
from wbc.runs.metric_registry import METRICS
from wbc.viz.figure_registry import FIGURES

TASKS.register_lazy("joint_damping", f"{__name__}.damping")
FIGURES.register_lazy("damping_speeds", f"{__name__}.speeds")
METRICS.register_lazy("damping", f"{__name__}.speed_metric")
'''

PACK_METRIC = '''
"""The largest joint speed of a run."""
import numpy as np

from wbc.runs.metric_registry import METRICS, MetricInfo, MetricSource

INFO = {"damping_speed_max": MetricInfo("rad/s", "largest joint speed", "paper")}


def compute(columns, spec):
    speeds = [np.abs(columns[c]).max() for c in columns if c.startswith("qd")]
    return {"damping_speed_max": float(max(speeds))} if speeds else {}


METRICS.register("damping")(MetricSource(INFO, compute))
'''

PACK_TASK = '''
"""qdd = -kv v: the joints come to rest (rows in NumPy)."""
import numpy as np
from pydantic import Field

import wbc


class DampingParams(wbc.TaskParams):
    kv: float = Field(2.0, ge=0, description="damping rate [1/s]")


@wbc.register_task("joint_damping")
class JointDamping(wbc.Task):
    Params = DampingParams
    error_unit = "rad/s"

    def __init__(self, params, ctx):
        super().__init__(params, ctx)
        self.row_names = [f"q{i + 1}" for i in range(ctx.robot.nv)]
        self.error = np.zeros(ctx.robot.nv)

    def bind(self, A, b, lower=None, upper=None):
        super().bind(A, b, lower, upper)
        A[:, self.ctx.formulation.qdd] = np.eye(self.ctx.robot.nv)

    def compute(self, snap):
        np.negative(snap.v, out=self.error)
        self.b[:] = self.params.kv * self.error
'''

PACK_FIGURE = '''
"""The joint speeds of a run."""
from matplotlib.figure import Figure

import wbc


@wbc.register_figure("damping_speeds")
def speeds(columns, spec=None):
    if "qd1" not in columns:
        return None
    fig = Figure()
    ax = fig.add_subplot()
    ax.plot(columns["t"], columns["qd1"])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("qd1 [rad/s]")
    return fig
'''

SCENARIO = """
name: damped_start
robot: panda
duration: 0.4
packs: [damping_pack]
plant: {dt: 0.001, disturbance: {amplitude: 1.0, frequency: 2.0}}  # [N m], [Hz]
controller:
  rate_hz: 50
  solver: hqp
  stack:
    formulation: acceleration
    hard: [{type: joint_limits}]
    levels:
      - {name: damping, tasks: [{type: joint_damping, kv: 4.0}]}
"""


@pytest.fixture
def pack(tmp_path):
    folder = tmp_path / "damping_pack"
    folder.mkdir()
    (folder / "__init__.py").write_text(textwrap.dedent(PACK_INIT))
    (folder / "damping.py").write_text(textwrap.dedent(PACK_TASK))
    (folder / "speeds.py").write_text(textwrap.dedent(PACK_FIGURE))
    (folder / "speed_metric.py").write_text(textwrap.dedent(PACK_METRIC))
    return folder


def wbc_cli(*args, cwd, env=None):
    return subprocess.run(
        [sys.executable, "-m", "wbc.cli.main", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, **(env or {})},
        timeout=300,
    )


def test_a_scenario_that_names_a_pack_runs_its_task_and_writes_its_figure(pack, tmp_path):
    (tmp_path / "damped.yaml").write_text(SCENARIO)
    out = wbc_cli("run", "damped.yaml", "--out", "run", "--quiet", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    run_dir = tmp_path / "run"
    assert (run_dir / "damping_speeds.png").stat().st_size > 0  # the pack's figure
    table = pq.read_table(run_dir / "timeseries.parquet")
    # the pack's task alone on its level (the joint limits far): the command is its rows,
    # qdd_c = -kv v with kv = 4 /s, at every tick, to the solver's tolerance
    for j in range(1, 8):
        qd = table.column(f"qd{j}").to_numpy()
        cmd = table.column(f"cmd{j}").to_numpy()
        assert np.abs(qd).max() > 1e-3  # the disturbance moves the arm: the rows are not zero
        np.testing.assert_allclose(cmd, -4.0 * qd, atol=1e-6)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    speed_max = max(np.abs(table.column(f"qd{j}").to_numpy()).max() for j in range(1, 8))
    assert metrics["damping_speed_max"] == pytest.approx(speed_max, rel=1e-12)  # the pack's metric
    assert "damping_speed_max" in (run_dir / "report.html").read_text()
    resolved = (run_dir / "scenario.yaml").read_text()
    assert str(pack) in resolved  # the resolved scenario names the pack by its absolute path


def test_the_command_line_and_the_environment_load_a_pack(pack, tmp_path):
    listed = wbc_cli("--pack", str(pack), "list", "tasks", cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "joint_damping" in listed.stdout
    listed = wbc_cli("list", "tasks", cwd=tmp_path, env={"WBC_PACKS": str(pack)})
    assert listed.returncode == 0 and "joint_damping" in listed.stdout, listed.stderr
    plain = wbc_cli("list", "tasks", cwd=tmp_path)
    assert "joint_damping" not in plain.stdout and "cooperative_force" in plain.stdout


def test_a_pack_task_keeps_the_contract(pack, tmp_path):
    code = (
        f"import wbc; wbc.load_pack({str(pack)!r})\n"
        "from wbc.runs.checker import check_task\n"
        "check_task('joint_damping')\n"
        "print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_a_folder_that_is_not_a_pack_is_one_line_naming_the_place(tmp_path):
    (tmp_path / "not_a_pack").mkdir()
    (tmp_path / "damped.yaml").write_text(SCENARIO.replace("damping_pack", "not_a_pack"))
    out = wbc_cli("validate", "damped.yaml", cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "Traceback" not in out.stderr
    assert "packs[0]" in out.stderr and "not a folder with an __init__.py" in out.stderr
    broken = tmp_path / "broken_pack"
    broken.mkdir()
    (broken / "__init__.py").write_text("raise RuntimeError('a bug of the pack')\n")
    out = wbc_cli("--pack", str(broken), "list", "tasks", cwd=tmp_path)
    assert out.returncode == 2 and "a bug of the pack" in out.stderr
    assert "Traceback" not in out.stderr
    # with --debug the whole chain is shown, the pack's own error first
    out = wbc_cli("--debug", "--pack", str(broken), "list", "tasks", cwd=tmp_path)
    assert out.returncode == 2 and "Traceback" in out.stderr
    assert "RuntimeError: a bug of the pack" in out.stderr
    assert "direct cause of the following exception" in out.stderr


def test_the_gierlak_pack_adds_its_metrics_to_its_runs_only():
    from wbc.runs.metrics import metric_info
    from wbc.runs.runner import run
    from wbc.runs.scenario import load_scenario

    record = run(load_scenario("gierlak2021_adaptation_half", ["duration=2"]), progress=False)
    c, m = record.columns, record.metrics
    e_tau = np.hypot(c["e_tau_1"], c["e_tau_2"])  # tracking_start is 0 in this scenario
    assert record.scenario.spec.metrics.tracking_start == 0.0
    assert m["gierlak_tangential_error_rms"] == pytest.approx(np.sqrt(np.mean(e_tau**2)))
    assert m["gierlak_force_error_rms"] == pytest.approx(
        np.sqrt(np.mean((c["force_en"] - c["force_end"]) ** 2))
    )
    assert metric_info("gierlak_deformation_error_max").unit == "m"
    other = run(load_scenario("free_space_circle", ["duration=0.2"]), progress=False)
    assert not [k for k in other.metrics if k.startswith("gierlak_")]


def test_the_paper_packs_register_lazily():
    code = (
        "import json, sys\n"
        "from wbc.control.tasks import TASKS\n"
        "from wbc.viz.figure_registry import FIGURES\n"
        "names = TASKS.names()\n"
        "loaded = 'wbc.papers.gierlak2021.cooperative_force' in sys.modules\n"
        "TASKS.get('cooperative_force')\n"
        "print(json.dumps([names, FIGURES.names(), loaded,\n"
        "    'wbc.papers.gierlak2021.cooperative_force' in sys.modules]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    names, figures, loaded_before, loaded_after = json.loads(out.stdout)
    assert "cooperative_force" in names and "gierlak_delta" in figures
    assert not loaded_before and loaded_after  # listed at once, imported when asked for
