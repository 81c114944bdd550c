"""The meshcat server process: started on 127.0.0.1 (unless asked otherwise) and always stopped.

meshcat 0.3.2's own server serves its web page on **every** interface and its spawned process
pipes output nobody reads. :class:`MeshcatServer` starts this module instead
(``python -m wbc.viz.server``): the same meshcat bridge (zmq <-> websocket), with the web server
bound to ``host`` only and the zmq socket bound to 127.0.0.1 always. The process writes its
output to a log file, exits when its parent process goes away, and is stopped (terminate, then
kill) by :meth:`MeshcatServer.stop`, by the context manager, and at interpreter exit.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from wbc.core.errors import WbcError

__all__ = ["MeshcatServer", "ViewerServerError", "check_host", "main"]

DEFAULT_HOST = "127.0.0.1"
"""Address the web server listens on unless told otherwise."""

START_TIMEOUT_S = 30.0
"""How long the server may take to report its URLs [s]."""


class ViewerServerError(WbcError):
    """The meshcat server could not be started or does not answer.

    Attributes:
        log: the server's output so far.
    """

    def __init__(self, message: str, log: str = ""):
        self.log = log
        tail = "\n".join(log.strip().splitlines()[-5:])
        super().__init__(f"{message}" + (f"\nserver output:\n{tail}" if tail else ""))


def check_host(host: str) -> None:
    """Raise :class:`ViewerServerError` with the cause unless a server can listen on ``host``.

    Binds a socket to an ephemeral port of the address, as the web server will, so that a name
    that does not resolve or an address of no interface of this machine is refused at once.
    """
    where = f"the viewer cannot listen on host {host!r}"
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError, ValueError) as exc:
        raise ViewerServerError(f"{where}: {getattr(exc, 'strerror', None) or exc}") from exc
    family, kind, proto, _, address = infos[0]
    try:
        with socket.socket(family, kind, proto) as sock:
            sock.bind(address)
    except OSError as exc:
        raise ViewerServerError(f"{where}: {exc.strerror or exc}") from exc


class MeshcatServer:
    """A meshcat server in a child process, bound to ``host``.

    Args:
        host: address of the web server (default 127.0.0.1; ``0.0.0.0`` serves every interface).
        port: port of the web server; None picks the first free one from 7000.

    Attributes:
        zmq_url: where a ``meshcat.Visualizer`` connects (always on 127.0.0.1).
        web_url: the page to open in a browser.
        pid: process id of the server (None when not running).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int | None = None):
        if port is not None and not 0 < int(port) < 65536:
            raise WbcError(f"viewer port must be in 1..65535, got {port}")
        self.host = host
        self.port = port
        self.zmq_url: str | None = None
        self.web_url: str | None = None
        self._proc: subprocess.Popen | None = None
        self._log_dir: tempfile.TemporaryDirectory | None = None
        self._log_path: Path | None = None

    @property
    def pid(self) -> int | None:
        """Process id of the running server, or None."""
        return self._proc.pid if self._proc is not None else None

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def log(self) -> str:
        """The server's output so far ('' if none)."""
        if self._log_path is None or not self._log_path.exists():
            return ""
        return self._log_path.read_text(errors="replace")

    def start(self) -> MeshcatServer:
        """Start the process and wait until it reports its URLs.

        Returns:
            self.

        Raises:
            ViewerServerError: the process exited or did not report within
                :data:`START_TIMEOUT_S`.
        """
        if self.running:
            return self
        check_host(self.host)
        self._log_dir = tempfile.TemporaryDirectory(prefix="wbc-meshcat-")
        self._log_path = Path(self._log_dir.name) / "server.log"
        args = [sys.executable, "-u", "-m", "wbc.viz.server", "--host", self.host]
        args += ["--parent-pid", str(os.getpid())]
        if self.port is not None:
            args += ["--port", str(int(self.port))]
        with open(self._log_path, "wb") as log_file:
            # own session: Ctrl-C in a notebook interrupts the kernel, not the server; the parent
            # stops it (stop(), atexit) and the server exits by itself when the parent is gone
            self._proc = subprocess.Popen(
                args, stdout=log_file, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                start_new_session=True,
            )  # fmt: skip
        atexit.register(self.stop)
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            text = self.log()
            zmq = re.search(r"^zmq_url=(\S+)$", text, re.M)
            web = re.search(r"^web_url=(\S+)$", text, re.M)
            if zmq and web:
                self.zmq_url, self.web_url = zmq.group(1), web.group(1)
                return self
            if self._proc.poll() is not None:
                log = self.log()
                self._cleanup()
                cause = re.search(r"^error=(.+)$", log, re.M)
                if cause:  # the server's own words: the output is no more than its traceback
                    raise ViewerServerError(
                        f"the meshcat server exited at start (host {self.host!r}, port "
                        f"{self.port}): {cause.group(1)}"
                    )
                raise ViewerServerError(
                    f"the meshcat server exited at start (host {self.host!r}, port {self.port})",
                    log,
                )
            time.sleep(0.02)
        log = self.log()
        self.stop()
        raise ViewerServerError(f"the meshcat server did not start in {START_TIMEOUT_S:g} s", log)

    def stop(self) -> None:
        """Stop the process (terminate, then kill after 3 s) and remove its log; idempotent."""
        proc = self._proc
        if proc is not None and proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                proc.terminate()
            try:
                proc.wait(timeout=3.0)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
                proc.wait(timeout=3.0)
        self._cleanup()

    def _cleanup(self) -> None:
        self._proc = None
        if self._log_dir is not None:
            self._log_dir.cleanup()
            self._log_dir = None
        with contextlib.suppress(Exception):
            atexit.unregister(self.stop)

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


# ------------------------------------------------------------------------------------------
# The server process
# ------------------------------------------------------------------------------------------


def _make_bridge(host: str, port: int | None):
    """Meshcat's bridge with the web server on ``host`` and zmq on 127.0.0.1."""
    from wbc.viz._meshcat import meshcat

    class _LocalBridge(meshcat.servers.zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, **kwargs):
                return listen(port, address=host, **kwargs)

            app.listen = listen_on_host
            return app

        def setup_zmq(self, url: str):
            zmq_port = url.rsplit(":", 1)[1]
            return super().setup_zmq(f"tcp://127.0.0.1:{zmq_port}")

    return _LocalBridge(host=host, port=port)


def main(argv: list[str] | None = None) -> int:
    """Run the server until SIGTERM/SIGINT or until the parent process is gone."""
    parser = argparse.ArgumentParser(prog="python -m wbc.viz.server")
    parser.add_argument("--host", default=DEFAULT_HOST)
    parser.add_argument("--port", type=int, default=None)
    parser.add_argument("--parent-pid", type=int, default=None)
    args = parser.parse_args(argv)
    import tornado.ioloop

    try:
        bridge = _make_bridge(args.host, args.port)
    except Exception as exc:  # meshcat: "Could not find an available port", OSError...
        print(f"error={' '.join(str(exc).split())[:200]}", flush=True)
        return 2
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    loop = tornado.ioloop.IOLoop.current()

    def shutdown(*_):
        loop.add_callback_from_signal(loop.stop)

    signal.signal(signal.SIGTERM, shutdown)
    signal.signal(signal.SIGINT, shutdown)
    if args.parent_pid is not None:

        def check_parent():
            if os.getppid() != args.parent_pid:
                loop.stop()

        tornado.ioloop.PeriodicCallback(check_parent, 500).start()
    loop.start()
    return 0


if __name__ == "__main__":
    sys.exit(main())
