"""Shared helpers of the tests."""

import os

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
