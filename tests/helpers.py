"""Shared helpers of the tests."""

import os
import signal

import numpy as np


def random_configurations(robot, n, seed=0, margin=0.2):
    """Seeded random configurations inside the joint limits."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_min + margin, robot.q_max - margin
    return [lo + (hi - lo) * rng.random(robot.nq) for _ in range(n)]


def process_alive(pid: int) -> bool:
    """Whether a process with this id exists."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def default_sigint() -> None:
    """``preexec_fn`` of a child a test interrupts: Ctrl-C's default action in the child.

    A shell starts background jobs with SIGINT ignored and children inherit that, so a test run
    in the background would interrupt a child that never hears it.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
