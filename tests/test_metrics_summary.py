"""Every metric a run writes is declared (unit, meaning, group) and has a display order."""

import pytest

from wbc.runs.metric_registry import GROUPS
from wbc.runs.metrics import METRIC_INFO, metric_info, ordered_metrics
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario


@pytest.fixture(scope="module")
def free_space_metrics():
    return run(load_scenario("free_space_circle", ["duration=0.3"]), progress=False).metrics


@pytest.fixture(scope="module")
def torque_metrics():  # the torque formulation: commanded torques against the robot's
    scenario = load_scenario("gierlak2021_disturbance", ["duration=0.3"])
    return run(scenario, progress=False).metrics


@pytest.fixture(scope="module")
def contact_metrics():
    scenario = load_scenario("solanes2018_obstacle_midpoint", ["duration=0.3"])
    return run(scenario, progress=False).metrics


def test_the_declarations_are_grouped_in_display_order():
    groups = [info.group for info in METRIC_INFO.values()]
    blocks = [g for k, g in enumerate(groups) if k == 0 or g != groups[k - 1]]
    # each group once, as one block, in the order shown; the last group is the packs' own
    assert blocks == [g for g in GROUPS if g != "paper"] and GROUPS[-1] == "paper"
    assert all(info.meaning for info in METRIC_INFO.values())


@pytest.mark.parametrize("which", ["free_space_metrics", "contact_metrics", "torque_metrics"])
def test_every_metric_a_run_writes_is_declared(which, request):
    metrics = request.getfixturevalue(which)
    undeclared = [name for name in metrics if metric_info(name) is None]
    assert undeclared == []


def test_the_families_resolve_to_their_declaration(contact_metrics):
    assert metric_info("level3_residual_max") is METRIC_INFO["level<k>_residual_max"]
    assert metric_info("chattering_task_force_limit") is METRIC_INFO["chattering_task_<task>"]
    assert metric_info("level_residual_max") is None
    assert "level3_residual_max" in contact_metrics


def test_ordered_metrics_puts_the_outcome_first_the_timings_last_and_unknowns_at_the_end():
    metrics = {
        "tick_us_median": 400.0,
        "wall_s": 0.1,
        "mystery": 1,
        "level2_residual_max": 0.2,
        "level1_residual_max": 0.1,
        "force_peak": 10.0,
        "tracking_rms": 0.001,
        "completed": True,
    }
    names = [name for name, _, _ in ordered_metrics(metrics)]
    assert names == [
        "completed",
        "tracking_rms",
        "force_peak",
        "level2_residual_max",  # a family keeps its members' own order
        "level1_residual_max",
        "wall_s",
        "tick_us_median",
        "mystery",
    ]
    entries = ordered_metrics(metrics)
    assert entries[-1] == ("mystery", 1, None)
    assert entries[2][2].unit == "N"


def test_the_force_metrics_of_a_force_control_job_are_written_with_units(contact_metrics):
    for name in ("force_peak", "lateral_force_max", "lateral_limit", "limit_excess_max"):
        assert name in contact_metrics
        info = metric_info(name)
        assert info.group == "force" and info.unit == "N"


# Issue 21, item 17: tracking_rms was None without a reason on short runs.
def test_a_run_shorter_than_the_tracking_window_says_why_tracking_rms_is_none(free_space_metrics):
    assert free_space_metrics["tracking_rms"] is None
    assert free_space_metrics["tracking_rms_reason"] == (
        "the run (0.3 s) ended before metrics.tracking_start (10 s), where tracking_rms begins "
        "(after the reference's settling): run longer or lower metrics.tracking_start"
    )


def test_a_force_job_that_never_reached_contact_says_why_force_rms_is_none(contact_metrics):
    assert contact_metrics["contact_start_s"] is None
    assert contact_metrics["force_rms"] is None and "force_rms_reason" in contact_metrics
    assert "never reached 90 % of its reference" in contact_metrics["force_rms_reason"]


def test_a_run_with_a_value_has_no_reason():
    m = run(load_scenario("static_press", ["duration=0.3"]), progress=False).metrics
    assert m["tracking_rms"] is not None and "tracking_rms_reason" not in m
    assert "force_rms_reason" not in m  # no force reference: not a force-control job


def test_the_commanded_limits_follow_the_formulation(free_space_metrics, torque_metrics):
    assert free_space_metrics["joint_acceleration_excess_max_rad_s2"] == 0.0
    assert "joint_torque_excess_max_nm" not in free_space_metrics  # accelerations, no torque
    assert torque_metrics["joint_torque_excess_max_nm"] == 0.0
    assert metric_info("joint_torque_excess_max_nm").unit == "N m"
