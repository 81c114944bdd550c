"""Ctrl-C and SIGTERM held while finished results are saved, acted on once they are safe.

A run interrupted by a first Ctrl-C still has its record to compute and its folder to write; a
second Ctrl-C (or a SIGTERM from a job scheduler) at that moment would otherwise lose it.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import Any

HELD = (signal.SIGINT, signal.SIGTERM)
"""The signals held."""


class HeldSignals:
    """A context in which Ctrl-C and SIGTERM are noted, not acted on, until it ends.

    On leaving it (without an exception of its own), a held Ctrl-C raises
    :class:`KeyboardInterrupt` and a held SIGTERM takes its earlier action, unless ``act`` is
    False (the signal was only a request to stop early, and what follows stops anyway). Only in
    the main thread: elsewhere Python cannot set handlers (a Dask worker writes in another
    thread and is stopped by its nanny), and the context does nothing.

    Args:
        message: printed to stderr at the first signal held (what is being finished).
        act: act on a held signal when the context ends.

    Attributes:
        received: the first signal received inside the context, or None.
    """

    def __init__(self, message: str, act: bool = True):
        self.message, self.act = message, act
        self.received: int | None = None
        self._old: dict[int, Callable[[int, FrameType | None], Any] | int | None] = {}

    def _note(self, signum: int, frame: FrameType | None) -> None:
        if self.received is None:
            print(f"wbc: {self.message}", file=sys.stderr, flush=True)
            self.received = signum

    def __enter__(self) -> HeldSignals:
        if threading.current_thread() is threading.main_thread():
            self._old = {s: signal.signal(s, self._note) for s in HELD}
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for s, handler in self._old.items():
            signal.signal(s, handler)
        if exc_type is not None or self.received is None or not self.act:
            return
        if self.received == signal.SIGINT:
            raise KeyboardInterrupt
        os.kill(os.getpid(), self.received)  # its earlier action, now that the results are safe


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an interrupt inside :class:`TerminateAsInterrupt`."""


class TerminateAsInterrupt:
    """A context in which SIGTERM acts as Ctrl-C.

    A run stopped by a job scheduler (or ``kill``) is recorded as interrupted and its run
    directory written, like a run stopped by Ctrl-C.

    Only in the main thread; elsewhere it does nothing.
    """

    def __enter__(self) -> TerminateAsInterrupt:
        self._old = None
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGTERM, _raise_interrupt)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    raise Terminated
