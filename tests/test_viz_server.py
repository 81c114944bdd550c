"""The live viewer's server: 127.0.0.1 only, and no server process left behind."""

import math
import re
import signal
import socket
import subprocess
import sys
import time
from urllib.parse import urlparse

import pytest
from helpers import default_sigint, process_alive

from wbc.core.errors import WbcError
from wbc.viz.live import LiveView
from wbc.viz.server import MeshcatServer

# the meshcat viewers these tests start take the first free port from 7000: one worker runs
# them all, one after the other (pytest -n with --dist loadgroup), so none takes another's
pytestmark = pytest.mark.xdist_group("meshcat")


def _connects(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=1.0):
            return True
    except OSError:
        return False


def _other_addresses() -> list[str]:
    """IPv4 addresses of this machine other than loopback."""
    found = set()
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            found.add(info[4][0])
    except OSError:
        pass
    try:  # the address of the default route's interface (no packet is sent)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.123", 9))
            found.add(s.getsockname()[0])
    except OSError:
        pass
    return sorted(a for a in found if not a.startswith("127."))


def _wait_gone(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not process_alive(pid):
            return True
        time.sleep(0.05)
    return False


def test_server_answers_on_loopback_only_and_stops():
    with LiveView() as view:
        url = urlparse(view.url)
        assert url.hostname == "127.0.0.1"
        zmq_port = int(view.server.zmq_url.rsplit(":", 1)[1])
        pid = view.server.pid
        assert _connects("127.0.0.1", url.port)
        others = _other_addresses()
        if not others:
            pytest.skip("this machine has no non-loopback IPv4 address to try")
        for addr in others:
            assert not _connects(addr, url.port), f"the viewer answers on {addr}"
            assert not _connects(addr, zmq_port), f"the zmq socket answers on {addr}"
    assert not process_alive(pid)
    assert not _connects("127.0.0.1", url.port)


def test_host_option_is_honoured():
    with MeshcatServer(host="0.0.0.0") as server:
        port = urlparse(server.web_url).port
        others = _other_addresses()
        for addr in others:
            assert _connects(addr, port)
        # zmq stays on loopback whatever the web host
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        for addr in others:
            assert not _connects(addr, zmq_port)


def test_keyboard_interrupt_stops_the_server():
    pid = None
    with pytest.raises(KeyboardInterrupt), LiveView() as view:
        pid = view.server.pid
        assert process_alive(pid)
        raise KeyboardInterrupt
    assert pid is not None and not process_alive(pid)


def test_server_exits_when_its_parent_is_killed(tmp_path):
    script = (
        "import sys, time\n"
        "from wbc.viz.server import MeshcatServer\n"
        "s = MeshcatServer().start()\n"
        "print(s.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        server_pid = int(parent.stdout.readline())
        assert process_alive(server_pid)
        parent.send_signal(signal.SIGKILL)  # no atexit, no context manager: the worst case
        parent.wait(timeout=5)
        assert _wait_gone(server_pid), "the server outlived its killed parent"
    finally:
        if parent.poll() is None:
            parent.kill()


def test_bad_arguments_are_clear_errors():
    with pytest.raises(WbcError, match="speed must be > 0"):
        LiveView(speed=0)
    with pytest.raises(WbcError, match=r"port must be in 1\.\.65535"):
        LiveView(port=70000)


def test_a_host_that_cannot_be_bound_exits_2_with_the_cause():
    for host in ("192.0.2.1", "no.such.host.invalid"):  # no interface has it; no such name
        with pytest.raises(WbcError, match=f"cannot listen on host '{host}': ."):
            MeshcatServer(host=host).start()
    r = _wbc("run", "free_space_circle", "--viz", "--host", "192.0.2.1", "--set", "duration=0.1")
    assert r.returncode == 2
    assert re.fullmatch(r"error: the viewer cannot listen on host '192\.0\.2\.1': \w.*\n", r.stderr)
    # the server process itself says why it cannot start, in one line the parent reports
    r = subprocess.run([sys.executable, "-m", "wbc.viz.server", "--host", "192.0.2.1"],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert r.returncode == 2
    assert re.search(r"^error=Could not find an available port", r.stdout, re.M)


def test_busy_port_is_reported(tmp_path):
    with MeshcatServer() as first:
        port = urlparse(first.web_url).port
        with pytest.raises(WbcError, match="exited at start"):
            MeshcatServer(port=port).start()


def _wbc(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "wbc.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_wbc_view_scenario_and_run_dir(tmp_path):
    out = tmp_path / "run"
    r = _wbc("run", "free_space_circle", "--set", "duration=1.0", "--viz", "--speed", "inf",
             "--quiet", "--out", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert re.search(r"viewer: http://127\.0\.0\.1:\d+/", r.stdout)
    assert (out / "replay.html").is_file() and (out / "force.png").is_file()

    r = _wbc("view", "free_space_circle", "--set", "duration=1.0", "--speed", "5", "--exit")
    assert r.returncode == 0, r.stderr
    port = int(re.search(r"viewer: http://127\.0\.0\.1:(\d+)/", r.stdout).group(1))
    rate = float(re.search(r"real-time factor ([\d.]+)", r.stdout).group(1))
    # paced at 5x real time: never faster (a loaded machine may make it slower, not a failure)
    assert 0.0 < rate <= 5.0 * 1.05, r.stdout
    assert not _connects("127.0.0.1", port)

    r = _wbc("view", str(out), "--speed", "inf", "--exit")
    assert r.returncode == 0, r.stderr
    assert "replayed 50 ticks" in r.stdout


def test_wbc_view_bad_input(tmp_path):
    r = _wbc("view", str(tmp_path / "missing" / "run"), "--exit")
    assert r.returncode == 2
    assert "no such run directory or scenario" in r.stderr
    r = _wbc("view", str(tmp_path), "--exit")
    assert r.returncode == 2
    assert "not a run directory (no scenario.yaml" in r.stderr
    r = _wbc("view", "free_space_circle", "--speed", "-1", "--exit")
    assert r.returncode == 2 and "--speed must be > 0" in r.stderr


def test_speed_paces_the_loop(monkeypatch):
    """At speed 2 the view waits: 1 s of simulated ticks takes 0.5 s of the view's clock.

    The view's clock is a fake one that only its sleeps advance, so the pacing is checked
    exactly, whatever else the machine is doing.
    """
    import types

    import wbc.viz.live as live
    from wbc.runs.scenario import load_scenario
    from wbc.runs.session import Session

    clock = {"now": 1000.0}
    fake_time = types.SimpleNamespace(
        perf_counter=lambda: clock["now"],
        sleep=lambda seconds: clock.__setitem__("now", clock["now"] + seconds),
    )
    monkeypatch.setattr(live, "time", fake_time)
    session = Session(load_scenario("free_space_circle", ["duration=2"]))
    session.reset()
    with LiveView(speed=2.0) as view:
        for _ in range(10):  # build the scene, settle
            session.step()
            view(session)
        t0, sim0 = clock["now"], session.plant.t
        for _ in range(50):
            session.step()
            view(session)
        wall = clock["now"] - t0
        sim = session.plant.t - sim0
    assert sim == pytest.approx(1.0, abs=0.03)
    assert wall == pytest.approx(sim / 2.0, abs=1e-9)
    assert math.isfinite(view.stats()["real_time_factor"])


def _start_view(duration: str, speed: str, ready: str):
    """``wbc view free_space_circle`` in a child, read until the line ``ready``; its port."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "wbc.cli.main", "view", "free_space_circle", "--set",
         f"duration={duration}", "--speed", speed],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint,
    )  # fmt: skip
    port = None
    for line in proc.stdout:
        m = re.search(r"viewer: http://127\.0\.0\.1:(\d+)/", line)
        if m:
            port = int(m.group(1))
        if ready in line:
            break
    return proc, port


def test_ctrl_c_stops_wbc_view_and_its_server():
    proc, port = _start_view("0.5", "inf", "Ctrl-C to quit")
    try:
        assert port is not None and _connects("127.0.0.1", port)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 130
        assert not _connects("127.0.0.1", port)
    finally:
        if proc.poll() is None:
            proc.kill()


def test_one_ctrl_c_stops_the_run_of_wbc_view_as_interrupted():
    # issue 21, item 16: the first Ctrl-C stopped only the simulation, reported it as a safety
    # stop and kept the viewer open; a second one was needed to quit
    proc, port = _start_view("600", "1", "running: Ctrl-C stops the run")
    try:
        assert port is not None and _connects("127.0.0.1", port)
        proc.send_signal(signal.SIGINT)  # once, in the loop
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert "interrupted at t = " in err and "(Ctrl-C)" in err
        assert "stopped:" not in err and "safety stop" not in err
        assert "Ctrl-C to quit" not in out  # no viewer left waiting for a second one
        assert not _connects("127.0.0.1", port)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
