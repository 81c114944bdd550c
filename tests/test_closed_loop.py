"""Closed-loop behaviour in free space: tracking with every solver, joint limits."""

import numpy as np
import pytest
import yaml

from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario


@pytest.mark.parametrize("solver", ["nullspace", "hqp", "weighted"])
def test_free_space_circle_is_tracked_by_every_solver(solver):
    result = run(load_scenario("free_space_circle"), solver=solver, progress=False)
    m = result.metrics
    assert m["completed"], m["stop_reason"]
    assert m["tracking_axes"] == ["x", "y", "z"]
    assert m["tracking_rms"] < 2e-3  # [m] after the first period
    # the reference moved the whole circle: the tool really went round (2 r in x)
    x = result.columns["tool_x"]
    assert x.max() - x.min() == pytest.approx(0.16, abs=4e-3)


def test_torque_formulation_tracks_the_circle():
    result = run(load_scenario("free_space_circle_torque"), progress=False)
    m = result.metrics
    assert m["completed"], m["stop_reason"]
    assert m["tracking_rms"] < 2e-3
    # torques realise the dynamics: the commanded torques stay within the limits
    tau = np.stack([result.columns[f"cmd{i}"] for i in range(1, 8)], axis=1)
    from wbc.model.robot import load_robot

    assert np.all(np.abs(tau) <= load_robot("panda").tau_max + 1e-6)


def _posture_beyond_limit_scenario(tmp_path, solver):
    """The posture target puts joint 4 beyond its upper limit (-0.0698 rad)."""
    from wbc.model.robot import load_robot

    robot = load_robot("panda")
    q0 = robot.q_home.copy()
    q0[3] = 0.4  # [rad] 0.47 rad beyond the upper limit
    doc = {
        "name": "limit_crossing",
        "robot": "panda",
        "duration": 4.0,
        "plant": {"dt": 0.001},
        "controller": {
            "rate_hz": 50,
            "solver": solver,
            "stack": {
                "hard": [{"type": "joint_limits", "horizon": 0.2}],
                "levels": [
                    {"tasks": [{"type": "posture", "kp": 4.0, "kv": 4.0, "q0": q0.tolist()}]}
                ],
            },
        },
    }
    path = tmp_path / "limit.yaml"
    path.write_text(yaml.safe_dump(doc))
    return load_scenario(path), robot


@pytest.mark.parametrize("solver", ["hqp", "weighted", "nullspace"])
def test_joint_limit_kept_by_qp_solvers_crossed_by_nullspace(tmp_path, solver):
    scenario, robot = _posture_beyond_limit_scenario(tmp_path, solver)
    result = run(scenario, progress=False)
    q4 = result.columns["q4"]
    upper = robot.q_max[3]
    if solver == "nullspace":
        # the pseudoinverse cannot express the inequality: the joint goes through the limit
        assert q4.max() > upper + 0.2
    else:
        assert q4.max() <= upper + 1e-3  # [rad] within the joint controller's tracking error
        assert q4.max() > upper - 0.05  # and it did go up to the limit
