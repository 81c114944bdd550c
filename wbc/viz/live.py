"""Live meshcat view of a running session, paced at a chosen speed.

:class:`LiveView` starts a meshcat server (:class:`~wbc.viz.server.MeshcatServer`, on 127.0.0.1
unless ``host`` says otherwise), builds the scene of the first session it is called with, and
then draws the session after each control tick, sleeping so that simulated time runs at
``speed`` x wall time and skipping frames when the loop falls behind. It is the ``on_step``
callback of :func:`wbc.runs.runner.run` (``wbc run --viz``, ``wbc view``) and works by hand from a
notebook::

    session = Session(load_scenario("free_space_circle")); session.reset()
    view = LiveView().start(); print(view.url)
    for _ in range(100):
        session.step(); view(session)
    session.stack.tasks[0].params.kp = 10.0   # change a gain, keep stepping, see the effect
    view.stop()
"""

from __future__ import annotations

import contextlib
import io
import math
import time
from collections import deque
from typing import Any

import numpy as np
import zmq

from wbc.core.errors import WbcError
from wbc.viz.scene import FORCE_SCALE, FrameState, Scene
from wbc.viz.server import DEFAULT_HOST, MeshcatServer, ViewerServerError

__all__ = ["LiveView"]

REPLY_TIMEOUT_MS = 10_000
"""How long a draw command waits for the server before giving up [ms]."""


class LiveView:
    """Streams sessions to a meshcat viewer at ``speed`` x real time.

    Args:
        host: address the viewer's web server listens on (default 127.0.0.1).
        port: its port; None picks a free one from 7000.
        speed: simulated seconds per wall second (1 = real time; ``math.inf``: no waiting).
        max_fps: most frames drawn per wall second [1/s].
        trail_points: how many recent tool positions the trail keeps.
        force_scale: force arrow length per force [m/N].

    Attributes:
        frames_drawn: frames sent to the viewer.
        ticks_seen: calls (control ticks) seen.
    """

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int | None = None,
        speed: float = 1.0,
        max_fps: float = 30.0,
        trail_points: int = 5000,
        force_scale: float = FORCE_SCALE,
    ):
        if not speed > 0:
            raise WbcError(f"speed must be > 0 (1 = real time), got {speed}")
        if not max_fps > 0:
            raise WbcError(f"max_fps must be > 0, got {max_fps}")
        self.server = MeshcatServer(host=host or DEFAULT_HOST, port=port)
        self.speed = float(speed)
        self.max_fps = float(max_fps)
        self.force_scale = force_scale
        self._trail: deque[np.ndarray] = deque(maxlen=int(trail_points))
        self._vis: Any = None
        self._scene: Scene | None = None
        self._scene_key: Any = None
        self._shown: dict = {}  # what the viewer shows (Scene.draw cache)
        self._anchor: tuple[float, float] | None = None  # (wall [s], simulated [s])
        self._last_t = -math.inf
        self._last_call = -math.inf
        self._last_draw = -math.inf
        self._last_trail = -math.inf
        self._first_wall: float | None = None
        self._first_t = 0.0
        self.frames_drawn = 0
        self.ticks_seen = 0

    # -- server ---------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The viewer's web page (starts the server if needed)."""
        self.start()
        return str(self.server.web_url)

    @property
    def visualizer(self) -> Any:
        """The ``meshcat.Visualizer`` connected to the server (starts it if needed)."""
        self.start()
        return self._vis

    def start(self) -> LiveView:
        """Start the server and connect to it; idempotent.

        Returns:
            self.
        """
        if self._vis is not None and self.server.running:
            return self
        from wbc.viz._meshcat import meshcat

        self.server.start()
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            vis = meshcat.Visualizer(zmq_url=self.server.zmq_url)
        sock = vis.window.zmq_socket
        sock.setsockopt(zmq.RCVTIMEO, REPLY_TIMEOUT_MS)
        sock.setsockopt(zmq.SNDTIMEO, REPLY_TIMEOUT_MS)
        sock.setsockopt(zmq.LINGER, 0)
        self._vis = vis
        return self

    def stop(self) -> None:
        """Close the connection and stop the server process; idempotent."""
        if self._vis is not None:
            with contextlib.suppress(Exception):
                self._vis.window.zmq_socket.close(linger=0)
        self._vis = None
        self._scene = None
        self._scene_key = None
        self.server.stop()

    def __enter__(self) -> LiveView:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    # -- drawing --------------------------------------------------------------------------------
    def _send(self, func, *args) -> Any:
        try:
            return func(*args)
        except zmq.Again as exc:
            log = self.server.log()
            self.stop()
            raise ViewerServerError("the meshcat server stopped answering", log) from exc

    def use_scene(self, scene: Scene, key: Any = None) -> None:
        """Build ``scene`` in the viewer (replacing the current one) and reset trail and clock.

        Args:
            scene: the scene to show.
            key: identifies what the scene belongs to (default: the scene itself).
        """
        self.start()
        self._send(scene.build, self._vis)
        self._shown = {}
        self._scene = scene
        self._scene_key = scene if key is None else key
        self._trail.clear()
        self._anchor = None
        self._last_t = -math.inf

    def __call__(self, session: Any) -> None:
        """Show ``session`` after a control tick (the ``on_step`` callback of ``run``).

        The first call builds the scene of the session; a different session rebuilds it.
        """
        self.draw_frame(self._scene_of(session), self._state_of(session))

    def show(self, session: Any) -> None:
        """Draw ``session`` now, without pacing (for notebooks, between steps)."""
        self._draw(self._scene_of(session), self._state_of(session), time.perf_counter())

    def _scene_of(self, session: Any) -> Scene:
        if self._scene is None or self._scene_key is not session:
            self.use_scene(Scene.from_session(session, self.force_scale), key=session)
        assert self._scene is not None  # use_scene has just set it
        return self._scene

    @staticmethod
    def _state_of(session: Any) -> FrameState:
        """The plant's configuration, the current sensor reading and the desired force."""
        q, _, wrench_in_tool = session.measure()
        ref = session.controller.desired_normal_force()
        return FrameState(float(session.plant.t), np.array(q), np.array(wrench_in_tool[:3]),
                          float(ref))  # fmt: skip

    def draw_frame(self, scene: Scene, state: FrameState) -> bool:
        """Pace and maybe draw one frame of ``scene``.

        Waits until ``state.t`` is due at ``speed`` x real time; draws when at most ``max_fps``
        frames per wall second are exceeded otherwise. A jump back in time (a reset) or a pause
        of more than 0.5 s between calls restarts the clock; being more than 0.25 s late drops
        the backlog instead of racing to catch up.

        Returns:
            Whether the frame was drawn.
        """
        if scene is not self._scene:
            self.use_scene(scene)
        now = time.perf_counter()
        self.ticks_seen += 1
        if self._first_wall is None:
            self._first_wall, self._first_t = now, state.t
        if self._anchor is None or state.t < self._last_t or now - self._last_call > 0.5:
            if state.t < self._last_t:
                self._trail.clear()
            self._anchor = (now, state.t)
        self._last_t = state.t
        if math.isfinite(self.speed):
            due = self._anchor[0] + (state.t - self._anchor[1]) / self.speed
            if due > now:
                time.sleep(due - now)
                now = time.perf_counter()
            elif now - due > 0.25:
                self._anchor = (now, state.t)
        self._trail.append(self._tool_position(scene, state))
        self._last_call = now
        if now - self._last_draw < 1.0 / self.max_fps:
            return False
        self._draw(scene, state, now)
        return True

    def _tool_position(self, scene: Scene, state: FrameState) -> np.ndarray:
        return scene.tool_transform(state.q)[:3, 3].copy()

    def _draw(self, scene: Scene, state: FrameState, now: float) -> None:
        self._send(scene.draw, self._vis, state, False, self._shown)
        if now - self._last_trail > 0.25 and len(self._trail) > 1:
            self._send(scene.draw_trail, self._vis, np.array(self._trail))
            self._last_trail = now
        self._last_draw = now
        self.frames_drawn += 1

    def stats(self) -> dict[str, float]:
        """Achieved rates since the first frame.

        Returns:
            ``sim_s`` simulated [s], ``wall_s`` [s], ``real_time_factor`` (simulated per wall
            second), ``frames_drawn``, ``ticks_seen``, ``fps`` drawn per wall second [1/s].
        """
        if self._first_wall is None:
            return {"sim_s": 0.0, "wall_s": 0.0, "real_time_factor": 0.0,
                    "frames_drawn": 0, "ticks_seen": 0, "fps": 0.0}  # fmt: skip
        wall = max(time.perf_counter() - self._first_wall, 1e-9)
        sim = self._last_t - self._first_t
        return {
            "sim_s": sim,
            "wall_s": wall,
            "real_time_factor": sim / wall,
            "frames_drawn": self.frames_drawn,
            "ticks_seen": self.ticks_seen,
            "fps": self.frames_drawn / wall,
        }
