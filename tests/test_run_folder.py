"""Nothing of a user's is lost: run directories are marked, and only marked ones are replaced.

The inputs are the reproductions of issue 21 (items 1-3): scenario names that climb out of
``runs/``, an ``--out`` at a folder of the user's, at the current folder, with an over-long name,
a run directory that cannot be moved, and signals while the results are written.
"""

import json
import os
import signal
import stat

import pytest

import wbc.runs.runner
import wbc.runs.session
from wbc.cli.main import main
from wbc.runs.rundir import (
    MARK,
    OutputError,
    check_out_dir,
    default_out_dir,
    is_run_dir,
    slug,
)
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.viz.artifacts import write_run

SHORT = ["--set", "duration=0.2", "--quiet"]


def _no_hidden(folder):
    return [p.name for p in folder.iterdir() if p.name.startswith(".")]


@pytest.fixture
def no_run(monkeypatch):
    """Any run that starts fails the test: the refusal must come before the work."""

    def refuse(*args, **kwargs):
        raise AssertionError("the run started although its output is refused")

    monkeypatch.setattr(wbc.runs.runner, "run", refuse)


@pytest.fixture(scope="module")
def record():
    return run(load_scenario("free_space_circle", ["duration=0.2"]), progress=False)


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("../../victim", "victim"),
        ("/home/user/precious", "home_user_precious"),
        ("", "run"),
        ("..", "run"),
        ("a\0b", "a_b"),
        ("</title><script>x</script>", "title_script_x_script"),
        ("ok-name_1.2", "ok-name_1.2"),
        ("x" * 300, "x" * 100),
    ],
)
def test_the_default_folder_is_a_slug_of_the_name_inside_runs(name, expected):
    assert slug(name) == expected
    assert default_out_dir(name).parent.name == "runs"


def test_a_name_that_climbs_out_of_runs_stays_inside_it(tmp_path, monkeypatch):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "precious.txt").write_text("keep me")
    monkeypatch.chdir(work)
    name = f"name={json.dumps('../../victim')}"
    assert main(["run", "free_space_circle", "--set", name, *SHORT]) == 0
    assert (victim / "precious.txt").read_text() == "keep me"
    assert is_run_dir(work / "runs" / "victim")


def test_an_absolute_or_empty_name_does_not_touch_other_folders(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "free_space_circle", "--out", "runs/earlier", *SHORT]) == 0
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "data.txt").write_text("keep me")
    for name in (str(precious), "''"):
        code = main(["run", "free_space_circle", "--set", f"name={name}", *SHORT])
        assert code in (0, 2)  # an empty name may be refused as input; it never reaches runs/
    assert (precious / "data.txt").read_text() == "keep me"
    assert is_run_dir(tmp_path / "runs" / "earlier")
    assert not is_run_dir(tmp_path / "runs")


def test_an_out_at_a_folder_of_the_users_is_refused_and_left_alone(tmp_path, capsys, no_run):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "thesis.tex").write_text("months of work")
    assert main(["run", "free_space_circle", "--out", str(folder), *SHORT]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "is not a wbc run directory" in err and MARK in err
    assert (folder / "thesis.tex").read_text() == "months of work"


@pytest.mark.parametrize("out", [".", "..", "", "here/.."])
def test_an_out_at_the_current_folder_or_above_is_refused_before_the_run(
    out, tmp_path, monkeypatch, capsys, no_run
):
    (tmp_path / "here").mkdir()
    monkeypatch.chdir(tmp_path / "here")
    assert main(["run", "free_space_circle", "--out", out, *SHORT]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_the_current_folder_given_by_its_path_is_refused(tmp_path, monkeypatch, no_run, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / MARK).write_text(json.dumps({"wbc_run": 1}))  # even a marked one
    assert main(["run", "free_space_circle", "--out", str(tmp_path), *SHORT]) == 2
    assert "is the current folder" in capsys.readouterr().err


def test_an_over_long_or_nul_out_is_one_line_before_the_run(tmp_path, capsys, no_run):
    for out in (str(tmp_path / ("r" * 300)), str(tmp_path / ("r" * 240)), "a\0b"):
        assert main(["run", "free_space_circle", "--out", out, *SHORT]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: --out") and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_a_symbolic_link_is_not_followed_into_a_folder(tmp_path, capsys, no_run):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (tmp_path / "link").symlink_to(target, target_is_directory=True)
    assert main(["run", "free_space_circle", "--out", str(tmp_path / "link"), *SHORT]) == 2
    assert "symbolic link" in capsys.readouterr().err


def test_an_empty_folder_and_a_marked_run_directory_are_replaced(tmp_path, record):
    out = tmp_path / "run"
    out.mkdir()
    write_run(record, out, artifacts=False)
    assert is_run_dir(out)
    manifest = json.loads((out / MARK).read_text())
    assert manifest["scenario"] == "free_space_circle" and manifest["solver"] == record.solver
    (out / "stale.txt").write_text("from the earlier run")
    write_run(record, out, artifacts=False)
    assert not (out / "stale.txt").exists()
    assert _no_hidden(tmp_path) == []


def test_a_run_directory_is_readable_like_any_folder(tmp_path, record):
    out = write_run(record, tmp_path / "run", artifacts=False)
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~mask


def test_a_folder_that_became_the_users_during_the_run_is_refused_at_writing(tmp_path, record):
    out = check_out_dir(tmp_path / "run")
    out.mkdir()
    (out / "notes.txt").write_text("written while the run ran")
    with pytest.raises(OutputError, match="not a wbc run directory"):
        write_run(record, out, artifacts=False)
    assert (out / "notes.txt").exists() and _no_hidden(tmp_path) == []


def test_a_run_directory_that_cannot_be_moved_keeps_the_new_results_visible(
    tmp_path, record, monkeypatch
):
    out = tmp_path / "run"
    write_run(record, out, artifacts=False)
    real_replace = os.replace

    def busy(src, dst):
        if os.fspath(src) == os.fspath(out):
            raise OSError(16, "Device or resource busy")
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", busy)
    with pytest.raises(OutputError, match=r"cannot be moved .*results are in") as caught:
        write_run(record, out, artifacts=False)
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("run.new-")]
    assert len(kept) == 1 and str(kept[0]) in str(caught.value)
    assert is_run_dir(kept[0]) and (kept[0] / "timeseries.parquet").is_file()
    assert is_run_dir(out)  # the earlier run is where it was
    assert _no_hidden(tmp_path) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_writing_finishes_the_results_then_acts(
    signum, tmp_path, record, monkeypatch
):
    import wbc.viz.figures

    def signal_during_figures(folder, rec):
        os.kill(os.getpid(), signum)

    monkeypatch.setattr(wbc.viz.figures, "write_figures", signal_during_figures)
    heard = []
    old = signal.signal(signal.SIGTERM, lambda s, f: heard.append(s))
    try:
        out = tmp_path / "run"
        if signum == signal.SIGINT:
            with pytest.raises(KeyboardInterrupt):
                write_run(record, out)
        else:
            write_run(record, out)
            assert heard == [signal.SIGTERM]  # acted on once the folder was in place
    finally:
        signal.signal(signal.SIGTERM, old)
    for name in (MARK, "scenario.yaml", "timeseries.parquet", "metrics.json", "report.html"):
        assert (out / name).is_file(), name
    assert not (out / "replay.html").exists()  # the slow parts are skipped
    assert _no_hidden(tmp_path) == []


def test_sigterm_during_wbc_run_writes_what_ran(tmp_path, monkeypatch, capsys):
    real_step = wbc.runs.session.Session.step

    def step_then_terminate(self):
        if self.tick_index == 10:
            os.kill(os.getpid(), signal.SIGTERM)
        return real_step(self)

    monkeypatch.setattr(wbc.runs.session.Session, "step", step_then_terminate)
    out = tmp_path / "run"
    code = main(["run", "free_space_circle", "--out", str(out), "--set", "duration=2", "--quiet"])
    assert code == 130
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["stop_reason"].startswith("interrupted (SIGTERM) at t = ")
    assert metrics["completed"] is False
    assert "what ran is in" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_study_takes_only_a_new_empty_or_own_folder(tmp_path):
    from wbc.runs.rundir import STUDY_MARK, claim_study_dir

    users = tmp_path / "users"
    users.mkdir()
    (users / "summary.md").write_text("the user's own summary")
    with pytest.raises(OutputError, match="not a wbc study directory"):
        claim_study_dir(users, "compare")
    assert (users / "summary.md").read_text() == "the user's own summary"
    study = claim_study_dir(tmp_path / "a" / "study", "sweep")
    assert json.loads((study / STUDY_MARK).read_text()) == {"wbc_study": "sweep"}
    (study / "results.parquet").write_bytes(b"earlier results")
    assert claim_study_dir(study, "sweep") == study  # resumed
    with pytest.raises(OutputError, match="holds a sweep study, not a montecarlo study"):
        claim_study_dir(study, "montecarlo")


@pytest.mark.parametrize(
    "command",
    [
        ["compare", "--solvers", "hqp"],
        ["montecarlo", "--runs", "1", "--sample", "plant.sensor.cutoff_hz=uniform(60,80)"],
    ],
)
def test_a_study_into_a_folder_of_the_users_stops_before_any_run(command, tmp_path, capsys):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    argv = [command[0], "free_space_circle", *command[1:], "--out", str(folder), "--jobs", "1"]
    assert main([*argv, "--set", "duration=0.2"]) == 2
    err = capsys.readouterr().err
    assert "is not a wbc study directory" in err and "Traceback" not in err
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt"]


def test_a_variant_label_cannot_climb_out_of_the_study(tmp_path):
    from wbc.studies.compare import Variant, run_variants

    stack = "../../escaped"
    variants = [Variant(f"{stack}-hqp", "free_space_circle", ("duration=0.1",), "hqp")]
    results = run_variants(variants, tmp_path / "study", jobs=1, progress=False, artifacts=False)
    assert results[0].status == "completed"
    assert results[0].out_dir == tmp_path / "study" / "escaped-hqp"
    assert [p.name for p in (tmp_path / "study").iterdir() if p.is_dir()] == ["escaped-hqp"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]


def test_a_ctrl_c_while_the_metrics_are_computed_keeps_the_run(monkeypatch):
    import wbc.runs.metrics

    real_compute = wbc.runs.metrics.compute

    def interrupted_compute(record):
        os.kill(os.getpid(), signal.SIGINT)
        return real_compute(record)

    monkeypatch.setattr(wbc.runs.metrics, "compute", interrupted_compute)
    # Python's own Ctrl-C handler, whatever this process inherited (a shell's background job
    # starts with SIGINT ignored)
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        record = run(load_scenario("free_space_circle", ["duration=0.2"]), progress=False)
        assert record.metrics["completed"] is True and len(record.columns["t"]) == 10
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, inherited)
