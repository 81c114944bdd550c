"""Studies on Dask: sweeps and Monte-Carlo runs as tasks, the dataset, resume, failures.

Runs are short (``static_press`` for 0.5 s, a fraction of a second of wall time each): the
tests are about the execution layer, not the controller.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import psutil
import pytest
from helpers import default_sigint

from wbc.cli import main as cli
from wbc.core.errors import WbcError
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.studies.criterion import Criterion, CriterionError
from wbc.studies.dataset import read_rows
from wbc.studies.montecarlo import MonteCarloStudy, plan
from wbc.studies.progress import StudyProgress, run_line
from wbc.studies.sampling import (
    SEED_RANGE,
    SampleError,
    draw_run,
    parse_distribution,
    parse_sample,
)
from wbc.studies.summary import Grouping, summarize, wilson_interval
from wbc.studies.task import make_task, resolved_text
from wbc.studies.worker import execute

SHORT = ["--set", "duration=0.5"]
STIFFNESS = "plant.surface.stiffness"
BACKEND = "controller.solver_options.weighted.backend"
MC_SAMPLES = [
    f"{STIFFNESS}=uniform(-4000,20000)",  # a negative stiffness is an invalid scenario
    "plant.surface.damping=loguniform(10,100)",
    "plant.sensor.cutoff_hz=normal(73,5)",
    "seed=int(0,1000)",
    f"{BACKEND}=choice(daqp,nosuch)",  # an unknown backend raises on the worker
    "plant.model_error.jacobian_sign_seed=seed",
]
MC_SEED = 4  # draws one negative stiffness and one unknown backend among six runs


def _mc_args(out: Path, *extra: str) -> list[str]:
    args = ["montecarlo", "static_press", "--runs", "6", "--seed", str(MC_SEED), *SHORT]
    args += ["--set", "controller.solver=weighted", "--success", "force_peak < 50"]
    for s in MC_SAMPLES:
        args += ["--sample", s]
    return [*args, *extra, "--out", str(out)]


def _descendants() -> set[int]:
    """Child processes, but multiprocessing's resource tracker (it lives as long as we do)."""
    out = set()
    for p in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.NoSuchProcess):
            if "resource_tracker" not in " ".join(p.cmdline()):
                out.add(p.pid)
    return out


def _alive(pids) -> list[int]:
    alive = []
    for pid in pids:
        with contextlib.suppress(psutil.NoSuchProcess):
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                alive.append(pid)
    return alive


def _wait_gone(pids, timeout=30.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return _alive(pids)


# -- pieces without a cluster -----------------------------------------------------------------
def test_distributions_parse_and_draw_within_their_bounds():
    rng = np.random.default_rng(0)
    u = parse_distribution("uniform(0, 0.15)")
    assert all(0 <= u.draw(rng) < 0.15 for _ in range(200))
    lu = parse_distribution("loguniform(1e-3,1e2)")
    assert all(1e-3 <= lu.draw(rng) <= 1e2 for _ in range(200))
    i = parse_distribution("int(2,4)")
    assert {i.draw(rng) for _ in range(200)} == {2, 3, 4}
    c = parse_distribution("choice(hqp, nullspace, 3)")
    assert {c.draw(rng) for _ in range(200)} == {"hqp", "nullspace", 3}
    s = parse_distribution("seed")
    assert all(isinstance(v, int) and 0 <= v < SEED_RANGE for v in (s.draw(rng) for _ in range(50)))
    n = parse_distribution("normal(10, 2)")
    assert abs(np.mean([n.draw(rng) for _ in range(2000)]) - 10) < 0.3


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("plant.dt", "expected dotted.path=DIST"),
        ("=uniform(0,1)", "the path before '=' is empty"),
        ("x=gauss(0,1)", "unknown distribution 'gauss'"),
        ("x=uniform(1,0)", "needs a < b"),
        ("x=uniform(0)", "takes two parameters"),
        ("x=normal(0,-1)", "sigma > 0"),
        ("x=loguniform(0,1)", "0 < a < b"),
        ("x=int(0.5,2)", "needs integers"),
        ("x=choice(a,a)", "repeated"),
        ("x=seed(3)", "no parameters"),
        ("x=uniform(a,1)", "not a finite number"),
    ],
)
def test_bad_samples_are_refused(text, message):
    with pytest.raises(SampleError, match=message):
        parse_sample(text)


def test_draws_depend_on_seed_run_and_path_only():
    a, b = parse_sample("x=uniform(0,1)"), parse_sample("y=seed")
    assert draw_run([a, b], 3, 5) == draw_run([a, b], 3, 5)
    assert draw_run([a, b], 3, 5)["x"] == draw_run([a], 3, 5)["x"]  # adding y changes nothing
    assert draw_run([a], 3, 5) != draw_run([a], 4, 5) != draw_run([a], 3, 6)


def test_wilson_interval_matches_the_formula():
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert wilson_interval(0, 10)[0] == pytest.approx(0.0, abs=1e-12)
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert all(np.isnan(wilson_interval(0, 0)))


def test_criterion_reads_metrics_and_dotted_values():
    c = Criterion("contact_loss_s==0 and limit_excess_max<1 and plant.surface.stiffness > 5e3")
    assert c.names == {"contact_loss_s", "limit_excess_max", "plant.surface.stiffness"}
    row = {
        "status": "completed",
        "contact_loss_s": 0.0,
        "limit_excess_max": 0.5,
        "plant.surface.stiffness": 1e4,
    }
    assert c(row)
    assert not c({**row, "status": "stopped"})  # a stopped run never succeeds
    assert not c({**row, "limit_excess_max": None})  # a missing metric fails the comparison
    assert Criterion("abs(x - 1) <= 0.5 or not y")({"status": "completed", "x": 1.2, "y": 1})
    with pytest.raises(CriterionError, match="not supported"):
        Criterion("__import__('os')")
    with pytest.raises(CriterionError, match="syntax error"):
        Criterion("a <")
    with pytest.raises(WbcError, match="did you mean 'force_rms'"):
        Criterion("force_rmss < 1").check_names(["force_rms", "force_peak"])


def test_summary_groups_by_value_and_bin():
    rows = [
        {"status": "completed", "v": v, "k": k, "m": float(i)}
        for i, (v, k) in enumerate([(0.1, "a"), (0.2, "a"), (0.8, "b"), (0.9, "b")])
    ]
    rows.append({"status": "error", "v": 0.95, "k": "b"})
    out = summarize(
        rows, [Grouping("v", (0.0, 0.5, 1.0)), Grouping("k")], Criterion("m < 2"), ["m"]
    )
    by = {(s["parameter"], s["group"]): s for s in out}
    assert by[("(all)", "all runs")]["runs"] == 5 and by[("(all)", "all runs")]["successes"] == 2
    low, high = by[("v", "[0, 0.5)")], by[("v", "[0.5, 1]")]
    assert (low["runs"], low["successes"], low["m_mean"]) == (2, 2, 0.5)
    assert (high["runs"], high["errors"], high["successes"], high["m_mean"]) == (3, 1, 0, 2.5)
    assert by[("k", "b")]["runs"] == 3


def test_a_resolved_scenario_reloads_to_the_same_run(tmp_path, monkeypatch):
    scenario = load_scenario("static_press", ["duration=0.3"])
    direct = run(scenario, progress=False)
    monkeypatch.chdir(tmp_path)  # the worker loads the text from anywhere
    task = make_task("r", scenario, run_dir=tmp_path / "r", return_columns=True)
    result = execute(task)
    assert result["row"]["status"] == "completed" and result["row"]["key"] == task.key
    np.testing.assert_array_equal(result["columns"]["force_n"], direct.columns["force_n"])
    assert result["metrics"]["force_peak"] == direct.metrics["force_peak"]
    again = load_scenario(tmp_path / "r" / "scenario.yaml")
    assert resolved_text(again) == task.scenario_text  # the run directory re-loads the same


def test_a_robot_given_by_path_is_found_by_the_worker(tmp_path, monkeypatch):
    from wbc.bundled import bundled_dir

    (tmp_path / "robots").mkdir()
    shutil.copy(bundled_dir("robots") / "panda.yaml", tmp_path / "robots" / "my_panda.yaml")
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "s.yaml").write_text(
        "extends: static_press\nname: s\nrobot: ../robots/my_panda.yaml\nduration: 0.1\n"
    )
    scenario = load_scenario(tmp_path / "study" / "s.yaml")
    text = resolved_text(scenario)
    assert f"robot: {(tmp_path / 'robots' / 'my_panda.yaml').resolve()}" in text
    monkeypatch.chdir(tmp_path / "robots")
    assert execute(make_task("r", scenario))["row"]["status"] == "completed"


def test_a_run_that_raises_on_the_worker_is_a_row():
    scenario = load_scenario("static_press", ["duration=0.1"])
    task = make_task("bad", scenario)
    broken = type(task)(**{**task.__dict__, "scenario_text": "name: x\nrobot: nowhere\n"})
    result = execute(broken)
    row = result["row"]
    assert row["status"] == "error" and row["run_id"] == "bad"
    assert row["stop_reason"].startswith("ScenarioError: <bad>/scenario.yaml: ")
    assert "Traceback" in row["error"] and "wbc-run-" not in row["error"]
    assert result["metrics"] == {} and result["columns"] is None


# Issue 21, item 15: a study of four 2 s runs took 83 s while each run's line said "0.9 s wall"
# (the control loop only), and the first contact run of each worker compiled without a word.
def test_a_runs_line_gives_its_whole_time_on_its_worker_set_up_included():
    row = execute(make_task("r", load_scenario("static_press", ["duration=0.1"])))["row"]
    assert row["task_wall_s"] >= row["wall_s"] > 0.0  # loading and building are in the first
    task, loop = row["task_wall_s"], row["wall_s"]
    expected = f"completed, {task:.2f} s on its worker (control loop {loop:.2f} s)"
    assert run_line(row) == expected
    stream = io.StringIO()
    StudyProgress(1, stream=stream, bar=False).update(row)
    assert stream.getvalue() == f"  [1/1, 0 failed] r: {expected}\n"


def test_a_failed_or_lost_runs_line_has_no_loop_time():
    error = {"run_id": "e", "status": "error", "stop_reason": "ValueError: x", "wall_s": 0.4,
             "task_wall_s": 0.4, "worker": "tcp://127.0.0.1:1"}  # fmt: skip
    assert run_line(error) == "error (ValueError: x), 0.40 s on its worker"
    lost = {"status": "lost", "stop_reason": "lost: cancelled", "wall_s": 0.0, "task_wall_s": 0.0,
            "worker": None}  # fmt: skip
    assert run_line(lost) == "lost (lost: cancelled)"


def test_montecarlo_refuses_bad_input_before_any_run(tmp_path, capsys):
    out = tmp_path / "mc"
    base = ["montecarlo", "static_press", "--runs", "2", *SHORT, "--out", str(out)]
    assert cli.main([*base, "--sample", "plant.surface.stifness=uniform(1,2)"]) == 2
    assert "plant.surface.stifness: unknown key" in capsys.readouterr().err
    assert cli.main([*base, "--sample", "x=gauss(1,2)"]) == 2
    assert cli.main([*base, "--sample", "seed=seed", "--success", "a <"]) == 2
    assert "syntax error" in capsys.readouterr().err
    assert cli.main([*base, "--sample", "seed=seed", "--jobs", "2", "--scheduler", "x"]) == 2
    assert "give one of the two" in capsys.readouterr().err
    assert not out.exists()  # nothing ran


# -- a local cluster of two workers ----------------------------------------------------------
@pytest.fixture(scope="module")
def montecarlo(tmp_path_factory):
    out = tmp_path_factory.mktemp("studies") / "mc"
    before = _descendants()
    with pytest.MonkeyPatch.context() as mp:
        lines: list[str] = []
        mp.setattr(sys, "stderr", _Tee(lines))
        code = cli.main(_mc_args(out, "--jobs", "2"))
    leftover = _wait_gone(_descendants() - before)
    return {"out": out, "code": code, "stderr": "".join(lines), "leftover": leftover}


class _Tee:
    """A stderr that keeps what is written (capsys does not reach a module fixture)."""

    def __init__(self, lines):
        self.lines = lines

    def write(self, text):
        self.lines.append(text)
        return len(text)

    def flush(self):
        pass

    def isatty(self):
        return False


def test_montecarlo_writes_every_run_with_the_declared_draws(montecarlo):
    out = montecarlo["out"]
    assert montecarlo["code"] == 4  # two runs raised; the study finished
    assert "dashboard http://127.0.0.1:" in montecarlo["stderr"]
    assert montecarlo["leftover"] == []  # the local cluster's processes are gone
    df = pd.read_parquet(out / "results.parquet")
    assert list(df["run_id"]) == [f"run-{i:04d}" for i in range(6)]
    samples = [parse_sample(s) for s in MC_SAMPLES]
    for i, row in df.iterrows():
        expected = draw_run(samples, MC_SEED, i)
        for path, value in expected.items():
            assert row[path] == value, (i, path)  # the same seed draws the same values
        assert -4000 <= row[STIFFNESS] < 20000 and 10 <= row["plant.surface.damping"] <= 100
        assert 0 <= row["seed"] <= 1000 and row[BACKEND] in ("daqp", "nosuch")
        assert 0 <= row["plant.model_error.jacobian_sign_seed"] < SEED_RANGE
        if row[STIFFNESS] < 0:  # invalid in the client: recorded, never run
            assert row["status"] == "error" and "stiffness" in row["stop_reason"]
        elif row[BACKEND] == "nosuch":  # raised on the worker
            assert row["status"] == "error" and "nosuch" in row["stop_reason"]
            assert "Traceback" in row["error"]
            scenario_file = (out / row["run_dir"] / "scenario.yaml").resolve()
            assert scenario_file.is_file() and str(scenario_file) in row["stop_reason"]
        else:
            assert row["status"] == "completed" and row["force_peak"] > 0
            assert (out / row["run_dir"] / "timeseries.parquet").is_file()
            assert row["worker"].startswith("tcp://127.0.0.1:")
    statuses = list(df["status"])
    assert statuses.count("error") == 2 and statuses.count("completed") == 4
    import dask.dataframe as dd

    assert len(dd.read_parquet(out / "results.parquet").compute()) == 6
    summary = (out / "summary.md").read_text()
    assert "All runs: 4 of 6 succeed" in summary and f"## {STIFFNESS}" in summary
    assert f"## {BACKEND}" in summary and "## plant.model_error" not in summary  # seeds: no bins
    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    nosuch = next(r for r in rows if r["parameter"] == BACKEND and r["group"] == "nosuch")
    assert nosuch["successes"] == "0" and float(nosuch["ci_high"]) < 1
    for path in (STIFFNESS, "plant.surface.damping", "plant.sensor.cutoff_hz", "seed", BACKEND):
        assert (out / f"metrics_vs_{path}.png").stat().st_size > 0
    assert not (out / "metrics_vs_plant.model_error.jacobian_sign_seed.png").exists()


def test_montecarlo_same_seed_same_plan_other_seed_other_draws(tmp_path):
    samples = [parse_sample(s) for s in MC_SAMPLES]
    study = MonteCarloStudy("static_press", samples, 4, MC_SEED, ("duration=0.5",))
    keys = [t.key for t in plan(study, tmp_path)]
    assert keys == [t.key for t in plan(study, tmp_path)]
    study.seed = MC_SEED + 1
    assert not set(keys) & {t.key for t in plan(study, tmp_path)}


def test_montecarlo_resumes_what_is_missing_only(montecarlo, tmp_path, capsys):
    out = tmp_path / "mc"
    shutil.copytree(montecarlo["out"], out)
    assert cli.main(_mc_args(out)) == 4
    captured = capsys.readouterr()
    assert "resume: 6 of 6 runs already in" in captured.err
    assert "nothing to compute" in captured.err and "dask:" not in captured.err
    assert "(0 computed, 6 from earlier)" in captured.out
    before = read_rows(out / "results.parquet")
    df = pd.read_parquet(out / "results.parquet")
    done = df[df["status"] == "completed"]["run_id"].tolist()
    df[df["run_id"] != done[0]].to_parquet(out / "results.parquet", index=False)
    assert cli.main(_mc_args(out, "--jobs", "1")) == 4
    captured = capsys.readouterr()
    assert (
        "resume: 5 of 6 runs already in" in captured.err and "computing the other 1" in captured.err
    )
    assert "(1 computed, 5 from earlier)" in captured.out
    after = read_rows(out / "results.parquet")
    assert [r["run_id"] for r in after] == [r["run_id"] for r in before]
    for a, b in zip(before, after, strict=True):
        same = a["run_id"] != done[0]
        # only that run was computed (by another cluster: another worker address)
        assert ((a["task_wall_s"], a["worker"]) == (b["task_wall_s"], b["worker"])) == same
        assert a.get("force_peak") == b.get("force_peak")  # deterministic: the same result


def test_sweep_runs_on_the_local_cluster_and_writes_its_dataset(tmp_path, capsys):
    out = tmp_path / "sweep"
    before = _descendants()
    args = ["sweep", "static_press", "--vary", "controller.rate_hz=50,100", "--vary"]
    args += [f"{STIFFNESS}=5000,10000,20000", *SHORT, "--success", "force_peak < 50"]
    code = cli.main([*args, "--jobs", "2", "--out", str(out)])
    assert code == 0
    assert _wait_gone(_descendants() - before) == []
    printed = capsys.readouterr()
    assert "local cluster of 2 worker" in printed.err
    df = pd.read_parquet(out / "results.parquet")
    assert len(df) == 6 and set(df["status"]) == {"completed"}
    assert sorted(zip(df["controller.rate_hz"], df[STIFFNESS], strict=True)) == [
        (r, k) for r in (50, 100) for k in (5000, 10000, 20000)
    ]
    with (out / "sweep.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 6
    summary = (out / "summary.md").read_text()
    assert "All runs: 6 of 6 succeed" in summary and "## controller.rate_hz" in summary
    for name in (
        "sweep.md",
        "summary.csv",
        "overlay_force_n.png",
        f"metrics_vs_{STIFFNESS}.png",
        "metrics_vs_controller.rate_hz.png",
    ):
        assert (out / name).stat().st_size > 0, name
    for label in df["run_id"]:
        assert (out / label / "metrics.json").is_file()
    table = (out / "sweep.csv").read_text()
    (out / "overlay_force_n.png").unlink()
    assert cli.main([*args, "--out", str(out)]) == 0  # again: the runs are read back
    assert "nothing to compute" in capsys.readouterr().err
    assert (out / "sweep.csv").read_text() == table
    assert (out / "overlay_force_n.png").stat().st_size > 0  # from the run directories


# -- an existing cluster: `dask scheduler` and `dask worker` processes -------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask(*args: str) -> list[str]:
    script = Path(sys.executable).with_name("dask")
    return [str(script), *args] if script.exists() else [sys.executable, "-m", "dask", *args]


@contextlib.contextmanager
def external_cluster(tmp_path: Path, n_workers: int):
    """A scheduler and ``n_workers`` single-threaded workers without nanny, on 127.0.0.1."""
    from distributed import Client

    address = f"tcp://127.0.0.1:{_free_port()}"
    logs = tmp_path / "dask-logs"
    logs.mkdir()
    procs = []

    def start(name, *args):
        log = (logs / f"{name}.log").open("w")
        procs.append(subprocess.Popen(_dask(*args), stdout=log, stderr=subprocess.STDOUT))

    try:
        start(
            "scheduler",
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            address.rsplit(":", 1)[1],
            "--no-dashboard",
        )
        for i in range(n_workers):
            start(
                f"worker{i}",
                "worker",
                address,
                "--nthreads",
                "1",
                "--no-nanny",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
                "--name",
                f"w{i}",
            )
        with Client(address, timeout=60) as client:
            client.wait_for_workers(n_workers, timeout=120)
            pids = client.run(os.getpid)
            yield address, client, procs, pids
    finally:
        family = set()
        for p in procs:
            with contextlib.suppress(psutil.NoSuchProcess):
                family |= {p.pid} | {c.pid for c in psutil.Process(p.pid).children(True)}
        # the workers first (each closes its link to the scheduler), then the scheduler
        workers, scheduler = procs[1:], procs[:1]
        for group in (workers, scheduler):
            for p in group:
                p.terminate()
            for p in group:
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        assert _wait_gone(family) == [], "a dask process was left running"


def test_a_study_runs_on_an_existing_scheduler(tmp_path, capsys):
    out = tmp_path / "mc"
    with external_cluster(tmp_path, 1) as (address, _, procs, pids):
        code = cli.main(
            [
                "montecarlo",
                "static_press",
                "--runs",
                "3",
                *SHORT,
                "--sample",
                f"{STIFFNESS}=uniform(5000,20000)",
                "--scheduler",
                address,
                "--out",
                str(out),
            ]
        )
        assert code == 0
        assert all(p.poll() is None for p in procs)  # the command leaves the cluster running
    assert f"dask: scheduler {address}, 1 workers" in capsys.readouterr().err
    df = pd.read_parquet(out / "results.parquet")
    assert len(df) == 3 and set(df["status"]) == {"completed"}
    assert set(df["worker"]) == set(pids)
    assert all(p.poll() is not None for p in procs)


def test_a_killed_worker_has_its_runs_done_by_another(tmp_path, capsys):
    out = tmp_path / "mc"
    with external_cluster(tmp_path, 2) as (address, client, _, pids):
        codes = []
        args = [
            "montecarlo",
            "static_press",
            "--runs",
            "6",
            "--set",
            "duration=2",
            "--sample",
            f"{STIFFNESS}=uniform(5000,20000)",
            "--scheduler",
            address,
            "--out",
            str(out),
        ]
        study = threading.Thread(target=lambda: codes.append(cli.main(args)))
        study.start()
        victim = None
        deadline = time.monotonic() + 120
        while victim is None and time.monotonic() < deadline and study.is_alive():
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                victim = busy[0]
                os.kill(pids[victim], signal.SIGKILL)
            time.sleep(0.02)
        study.join(timeout=300)
        assert victim is not None and not study.is_alive()
        assert _wait_gone([pids[victim]]) == []
    assert codes == [0]
    df = pd.read_parquet(out / "results.parquet")
    assert len(df) == 6 and set(df["status"]) == {"completed"}
    survivor = next(w for w in pids if w != victim)
    assert survivor in set(df["worker"])
    capsys.readouterr()


def test_ctrl_c_stops_the_cluster_and_leaves_a_readable_dataset(tmp_path):
    # far more runs than can finish between the first rewrite of the dataset and the Ctrl-C on
    # a loaded machine (the first rewrite may come late: ten times the last one's duration)
    runs = 2000
    out = tmp_path / "mc"
    cmd = [
        sys.executable,
        "-m",
        "wbc.cli.main",
        "montecarlo",
        "static_press",
        "--runs",
        str(runs),
        "--set",
        "duration=1",
        "--sample",
        f"{STIFFNESS}=uniform(5000,20000)",
        "--no-timeseries",
        "--jobs",
        "2",
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(
        cmd,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )
    try:
        deadline = time.monotonic() + 120
        while not (out / "results.parquet").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        family = {proc.pid} | {c.pid for c in psutil.Process(proc.pid).children(True)}
        assert len(family) >= 3  # the command and its two workers
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in a terminal: the whole group
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130
    assert "interrupted: the" in err and "KeyboardInterrupt" not in err  # handled
    assert _wait_gone(family) == []
    df = pd.read_parquet(out / "results.parquet")
    assert 1 <= len(df) < runs and set(df["status"]) == {"completed"}
