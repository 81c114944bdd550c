"""The per-task chattering and the path spread of ``metrics.json`` on known signals."""

import numpy as np
import pytest

from wbc.runs.metrics import path_spread, task_chattering

DT = 0.02  # [s]


def test_task_chattering_is_each_task_s_total_variation_per_second():
    t = np.arange(100) * DT  # 2 s
    square = np.where(np.arange(100) % 2 == 0, 1.0, -1.0)  # 99 jumps of 2
    cols = {
        "t": t,
        "taskcmd_force_limit.x": square,
        "taskcmd_force_limit.y": np.zeros(100),
        "taskcmd_pose_tracking.x": np.linspace(0.0, 1.0, 100),  # total variation 1
        "cmd1": square,  # not a task column
    }
    out = task_chattering(cols, DT)
    assert set(out) == {"force_limit", "pose_tracking"}
    assert out["force_limit"] == pytest.approx(99 * 2.0 / 2.0)
    assert out["pose_tracking"] == pytest.approx(1.0 / 2.0)


def _circle_run(radial_noise, laps=3, n_per_lap=500, push_from=0.4, push_to=0.5):
    """A tool going round a circle of 80 mm about (0.35, 0) [m], its radius perturbed."""
    n = laps * n_per_lap + 10
    t = np.arange(n) * DT
    th = 2 * np.pi * np.arange(n) / n_per_lap
    r = 0.08 + radial_noise(np.arange(n))
    phase = (np.arange(n) % n_per_lap) / n_per_lap
    fx = np.where((phase >= push_from) & (phase < push_to), 19.0, 0.0)  # [N] the obstacle
    return {
        "t": t,
        "ref_x": 0.35 + 0.08 * np.cos(th),
        "ref_y": 0.08 * np.sin(th),
        "tool_x": 0.35 + r * np.cos(th),
        "tool_y": r * np.sin(th),
        "true_fx": fx,
        "true_fy": np.zeros(n),
    }


def test_path_spread_is_the_thickness_of_the_laps_band_at_the_obstacle():
    center = np.array([0.35, 0.0])
    exact = path_spread(_circle_run(lambda k: 0.0 * k), center, 0.0, 20.0)
    assert exact["path_laps"] == 3
    assert exact["path_spread_mm"] == pytest.approx(0.0, abs=1e-9)
    # +-1 mm zig-zag every tick: a band of 2 mm, standard deviation 1 mm
    zig = path_spread(_circle_run(lambda k: 1e-3 * (-1.0) ** k), center, 0.0, 20.0)
    assert zig["path_spread_obstacle_mm"] == pytest.approx(1.0, rel=0.02)
    assert zig["path_range_obstacle_mm"] == pytest.approx(2.0, rel=1e-6)
    # the obstacle covers a tenth of the lap: 7 of the 72 bins of 5 degrees (two partly)
    assert 7 <= zig["path_obstacle_bins"] <= 9

    # a lap pushed 3 mm further out at the obstacle only: the spread is there
    def outward(k):
        phase = (k % 500) / 500
        return np.where((k // 500 == 1) & (phase >= 0.4) & (phase < 0.5), 3e-3, 0.0)

    out = path_spread(_circle_run(outward), center, 0.0, 20.0)
    assert out["path_range_obstacle_mm"] == pytest.approx(3.0, rel=1e-6)
    assert out["path_spread_obstacle_mm"] == pytest.approx(3.0 * np.sqrt(2) / 3, rel=0.1)
