"""Shared helpers of the tests."""

import numpy as np


def random_configurations(robot, n, seed=0, margin=0.2):
    """Seeded random configurations inside the joint limits."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_min + margin, robot.q_max - margin
    return [lo + (hi - lo) * rng.random(robot.nq) for _ in range(n)]
