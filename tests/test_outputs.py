"""Outputs are checked before the work and survive interruption."""

import contextlib
import fcntl
import json
import os
import pty
import re
import select
import signal
import struct
import subprocess
import sys
import termios
import time

import pandas as pd
import pytest
from helpers import default_sigint

import wbc.runs.runner
from wbc.cli.main import main
from wbc.core.stop import StopKind
from wbc.runs.rundir import OutputError, check_out_dir
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.viz.artifacts import write_run

SHORT = ["--set", "duration=0.2", "--quiet"]


def test_an_out_that_is_a_file_or_lies_under_one_is_refused_before_the_run(
    tmp_path, capsys, monkeypatch
):
    def no_run(*args, **kwargs):
        raise AssertionError("the run started although its output cannot be written")

    monkeypatch.setattr(wbc.runs.runner, "run", no_run)
    a_file = tmp_path / "taken"
    a_file.write_text("not a run directory")
    assert main(["run", "free_space_circle", "--out", str(a_file), *SHORT]) == 2
    assert "is an existing file" in capsys.readouterr().err
    assert main(["run", "free_space_circle", "--out", str(a_file / "run"), *SHORT]) == 2
    assert "is a file, not a directory" in capsys.readouterr().err
    with pytest.raises(OutputError, match="cannot write there"):
        check_out_dir("/proc/wbc-cannot-write-here/run")


def test_a_rerun_replaces_the_run_directory_whole(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "free_space_circle", "--out", str(out), *SHORT]) == 0
    (out / "stale_figure.png").write_bytes(b"from an earlier scenario")
    assert main(["run", "static_press", "--out", str(out), *SHORT]) == 0
    assert not (out / "stale_figure.png").exists()
    assert json.loads((out / "metrics.json").read_text())["scenario"] == "static_press"
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []  # no temporary folder left beside it


def test_an_interrupted_run_is_a_record_with_its_reason(tmp_path):
    def interrupt_after_30_ticks(session):
        if session.tick_index == 30:
            raise KeyboardInterrupt

    scenario = load_scenario("free_space_circle", ["duration=2"])
    record = run(scenario, progress=False, on_step=interrupt_after_30_ticks)
    assert record.stop.kind is StopKind.INTERRUPTED
    assert len(record.columns["t"]) == 30 and record.metrics["completed"] is False
    write_run(record, tmp_path / "run", artifacts=False)
    df = pd.read_parquet(tmp_path / "run" / "timeseries.parquet")
    assert len(df) == 30
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert "interrupted" in metrics["stop_reason"]


def _wait_for_loop(fd: int, timeout_s: float) -> str:
    """Reads a terminal's output until the progress bar has counted ticks; returns what it read."""
    seen = ""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 1.0)
        if ready:
            try:
                seen += os.read(fd, 4096).decode(errors="replace")
            except OSError:  # the child closed the terminal
                break
            if re.search(r"[1-9]\d*/\d+ \[", seen):  # tqdm's "ticks done/total [" once past 0
                return seen
    raise AssertionError(f"the loop did not start within {timeout_s} s: {seen[-500:]!r}")


def test_ctrl_c_during_wbc_run_writes_what_ran(tmp_path):
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "wbc.cli.main",
        "run",
        "gierlak2021_depression",
        "--out",
        str(out),
    ]  # fmt: skip  (70 s at 1 kHz: still in its loop when interrupted)
    # stderr on a terminal, so that the progress bar shows when the loop runs: the interrupt is
    # sent inside the loop whatever the machine's speed, never during the imports.
    leader, follower = pty.openpty()
    # a terminal of 24 x 120 characters: tqdm draws nothing on one of width 0
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=follower, text=True, preexec_fn=default_sigint
    )
    os.close(follower)
    try:
        _wait_for_loop(leader, timeout_s=300.0)
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=300)
        err = ""
        with contextlib.suppress(OSError):
            while select.select([leader], [], [], 0.5)[0]:
                err += os.read(leader, 4096).decode(errors="replace")
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(leader)
    assert proc.returncode == 130, err
    df = pd.read_parquet(out / "timeseries.parquet")
    assert 0 < len(df) < 70000  # part of the 70000 ticks
    assert "interrupted" in json.loads((out / "metrics.json").read_text())["stop_reason"]
    assert os.path.isfile(out / "scenario.yaml")
