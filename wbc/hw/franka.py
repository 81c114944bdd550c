r"""A Franka arm (Panda, FR3) through ``pylibfranka``, its joint velocity interface.

The arm's control interface runs at 1 kHz: every millisecond the client reads one state and
writes one command (``readOnce`` / ``writeOnce`` of ``pylibfranka``'s active control), and the
arm stops itself when commands stop coming. The hardware loop runs slower (the scenario's
``controller.rate_hz``), so this backend keeps the 1 kHz cycle in a thread of its own and the loop
only hands it a command per period.

The conversion. The stacks output joint accelerations ``a = q''_c`` [rad/s^2] (acceleration
formulation); the arm takes joint velocities. The thread integrates the command at every cycle
of the arm, with the cycle's own duration ``dt_i`` (1 ms) from the arm's clock::

    v_c <- v_c + a dt_i          (starting from v_c = 0: the arm starts at rest)

so the commanded velocity is continuous (the arm's motion generator refuses a jump) and its
acceleration is the stack's. A command is applied for at most one control period of the arm's
clock: past it (a late loop), the thread holds ``v_c`` (``a = 0``) until the next command, as
:meth:`FrankaRobot.hold` does on an overrun. The stop ramps ``v_c`` to zero at
:data:`STOP_DECELERATION` [rad/s^2] per joint and ends the motion (``motion_finished``), as the
arm requires a motion to end at rest.

The arm measures no tool wrench here (the arm's own estimate from the joint torques is not a
force sensor on the tool): :attr:`FrankaRobot.measures_wrench` is False and a stack with a force
task is refused before the start. A dry run starts no motion: it only reads the state.

``pylibfranka`` is an extra: ``pip install 'wbc[franka]'``.
"""

from __future__ import annotations

import sys
import threading
from typing import Any

import numpy as np

from wbc.core.defaults import HW_REALTIME_CHOICES
from wbc.core.errors import WbcError
from wbc.hw.interface import Reading

STOP_DECELERATION = 2.0
"""Deceleration [rad/s^2] of each joint's commanded velocity while stopping (a quarter of the
smallest of the arm's joint acceleration limits)."""

FIRST_STATE_WAIT_S = 1.0
"""Longest wait [s] at the start for the 1 kHz thread's first state."""

STOP_WAIT_S = 2.0
"""Longest wait [s] for the 1 kHz thread to bring the arm to rest and end its motion."""

SWITCH_INTERVAL_S = 5e-4
"""Python's thread switch interval [s] while the 1 kHz thread runs (Python's default: 5 ms).

``pylibfranka``'s ``readOnce`` keeps the interpreter's lock while it waits for the arm's next
state, so the loop's thread gets the lock back only when the interpreter asks the 1 kHz thread to
hand it over, every switch interval: at the default 5 ms, a loop faster than 100 Hz wakes late
and overruns nearly every period (measured with 250 Hz: 239 overruns in 500 periods; at 0.5 ms,
none). Set at :meth:`FrankaRobot.start`, restored at :meth:`FrankaRobot.stop`."""


def import_pylibfranka():
    """The ``pylibfranka`` module, or one line saying what to install."""
    try:
        import pylibfranka
    except ImportError:
        raise WbcError("the Franka backend needs pylibfranka: pip install 'wbc[franka]'") from None
    return pylibfranka


class FrankaRobot:
    """A Franka arm's joint velocity interface (:class:`~wbc.hw.interface.RobotInterface`).

    Args:
        host: the arm's address (its control unit; a simulator's 127.0.0.1).
        realtime: one of :data:`HW_REALTIME_CHOICES`.

    Raises:
        WbcError: ``pylibfranka`` is missing, or the arm cannot be reached (one line: the host
            and ``libfranka``'s reason).
    """

    name = "franka"
    measures_wrench = False

    def __init__(self, host: str, realtime: str = "enforce"):
        if realtime not in HW_REALTIME_CHOICES:
            raise WbcError(
                f"--realtime {realtime}: expected one of {', '.join(HW_REALTIME_CHOICES)}"
            )
        self._pf = import_pylibfranka()
        config = self._pf.RealtimeConfig
        policy = config.kEnforce if realtime == "enforce" else config.kIgnore
        self.host = host
        try:
            self._robot = self._pf.Robot(host, policy)
        except self._pf.RealtimeException as exc:
            raise WbcError(
                f"franka {host}: cannot connect ({exc}); --realtime ignore runs without a "
                "real-time kernel (a simulator), at the cost of the loop's timing"
            ) from exc
        except Exception as exc:  # libfranka's NetworkException, IncompatibleVersion, ...
            raise WbcError(f"franka {host}: cannot connect ({exc})") from exc
        self._lock = threading.Lock()
        self._latest: Reading | None = None
        self._fresh = False
        self._fault: str | None = None
        self._acceleration = np.zeros(7)
        self._applied_s = 0.0  # how long the current command has been applied [s]
        self._period_s = 0.0
        self._stopping = threading.Event()
        self._first_state = threading.Event()
        self._thread: threading.Thread | None = None
        self._control: Any = None  # pylibfranka's active control (an untyped library)
        self._switch_interval_before: float | None = None
        self.cycles = 0
        self.commanded_velocity = np.zeros(7)
        """The last joint velocities written to the arm [rad/s] (zero once stopped)."""

    # -- reading -------------------------------------------------------------------------------
    @staticmethod
    def _reading(state) -> Reading:
        return Reading(state.time.to_sec(), np.array(state.q), np.array(state.dq), np.zeros(6))

    def read_state(self) -> Reading:
        """The arm's state, read once before the start."""
        try:
            return self._reading(self._robot.read_once())
        except Exception as exc:
            raise WbcError(f"franka {self.host}: cannot read the state ({exc})") from exc

    def robot_mode(self) -> str:
        """The arm's mode as ``libfranka`` names it (``Idle`` once a motion has ended)."""
        try:
            return self._robot.read_once().robot_mode.name
        except Exception as exc:
            raise WbcError(f"franka {self.host}: cannot read the state ({exc})") from exc

    def _store(self, state) -> None:
        reading = self._reading(state)
        with self._lock:
            self._latest, self._fresh = reading, True
            self.cycles += 1
        self._first_state.set()

    def read(self) -> Reading | None:
        """The latest state of the 1 kHz thread, or None if it brought none since the last call."""
        with self._lock:
            if not self._fresh:
                return None
            self._fresh = False
            return self._latest

    def fault(self) -> str | None:
        """The error that ended the 1 kHz thread (a lost connection, a refused command)."""
        with self._lock:
            return self._fault

    # -- commanding ----------------------------------------------------------------------------
    def start(self, send_commands: bool, period_s: float) -> None:
        """Start the 1 kHz thread: commanding the joint velocities, or (dry run) reading only.

        Returns once the thread has its first state, so that the loop's first period has one.

        Raises:
            WbcError: the motion cannot start, or no state came within
                :data:`FIRST_STATE_WAIT_S` (the arm is stopped again).
        """
        self._period_s = float(period_s)
        target = self._command_cycles if send_commands else self._read_cycles
        if send_commands:
            try:
                self._control = self._robot.start_joint_velocity_control(
                    self._pf.ControllerMode.JointImpedance
                )
            except Exception as exc:
                raise WbcError(f"franka {self.host}: cannot start the motion ({exc})") from exc
        self._switch_interval_before = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        self._thread = threading.Thread(target=target, name="franka-1kHz", daemon=True)
        self._thread.start()
        if not self._first_state.wait(FIRST_STATE_WAIT_S):
            self.stop()
            cause = self.fault() or f"no state within {FIRST_STATE_WAIT_S:g} s"
            raise WbcError(f"franka {self.host}: the control cycle did not start ({cause})")

    def send(self, command: np.ndarray) -> None:
        """The joint accelerations [rad/s^2] to integrate from the next cycle, for one period."""
        a = np.asarray(command, dtype=float)
        if a.shape != (7,):
            raise WbcError(f"franka: a command has 7 joint accelerations, got shape {a.shape}")
        with self._lock:
            self._acceleration = a.copy()
            self._applied_s = 0.0

    def hold(self) -> None:
        """Hold the commanded joint velocity (zero acceleration) until the next command."""
        with self._lock:
            self._acceleration = np.zeros(7)

    def _command_cycles(self) -> None:
        """The 1 kHz cycle: read a state, integrate the acceleration, write a velocity."""
        pf, control = self._pf, self._control
        v_c = np.zeros(7)
        try:
            while True:
                state, duration = control.readOnce()
                self._store(state)
                dt = duration.to_sec()
                if self._stopping.is_set():
                    step = STOP_DECELERATION * dt
                    v_c = np.sign(v_c) * np.maximum(np.abs(v_c) - step, 0.0)
                    command = pf.JointVelocities(v_c.tolist())
                    command.motion_finished = not np.any(v_c)
                    control.writeOnce(command)
                    self.commanded_velocity = v_c
                    if command.motion_finished:
                        return
                    continue
                with self._lock:
                    if self._applied_s < self._period_s:
                        v_c = v_c + self._acceleration * dt
                    self._applied_s += dt
                control.writeOnce(pf.JointVelocities(v_c.tolist()))
                self.commanded_velocity = v_c
        except Exception as exc:  # the connection lost, a command refused by the arm
            with self._lock:
                self._fault = f"{type(exc).__name__}: {exc}"

    def _read_cycles(self) -> None:
        """A dry run's cycle: read the state, command nothing."""
        try:
            while not self._stopping.is_set():
                self._store(self._robot.read_once())
        except Exception as exc:
            with self._lock:
                self._fault = f"{type(exc).__name__}: {exc}"

    def stop(self) -> None:
        """Ramp the commanded velocity to zero and end the motion; wait for the thread.

        If the thread does not end within :data:`STOP_WAIT_S` (the connection is gone: the arm
        stops itself when commands stop coming), the arm's own stop is called as well.
        """
        self._stopping.set()
        thread = self._thread
        if thread is not None and thread.is_alive():
            thread.join(STOP_WAIT_S)
            if thread.is_alive():
                try:
                    self._robot.stop()
                except Exception as exc:
                    with self._lock:
                        self._fault = self._fault or f"{type(exc).__name__}: {exc}"
        if self._switch_interval_before is not None:
            sys.setswitchinterval(self._switch_interval_before)
            self._switch_interval_before = None

    def close(self) -> None:
        """Stop (if not yet stopped) and drop the connection."""
        self.stop()
        self._control = None
