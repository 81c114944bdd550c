"""Sliders from the declared task parameters: they reach the task between ticks and change the
next command by the amount the task's law says."""

import asyncio
import math

import numpy as np
import pytest

pytest.importorskip("ipywidgets")

from wbc.control.controller import Controller
from wbc.control.tasks import TASKS
from wbc.control.tuning import (
    LiveTuning,
    TuningPanel,
    declared_bounds,
    declared_tuning,
    tunables,
)
from wbc.core.errors import WbcError
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

CIRCLE = {"type": "circle", "radius": 0.08, "period": 10.0, "ramp_time": 1.0}


class Reading:
    """A measurement as a robot driver gives it: t [s], q [rad], v [rad/s], wrench [N, N m]."""

    def __init__(self, t, q, v, wrench):
        self.t, self.q, self.v, self.wrench_in_tool = t, q, v, wrench


@pytest.mark.parametrize("name", TASKS.names())
def test_every_tuning_range_lies_inside_the_validated_bounds(name):
    for field, info in TASKS.get(name).Params.model_fields.items():
        declared = declared_tuning(info)
        if declared is None:
            continue
        unit, rng = declared
        lo_ok, hi_ok = declared_bounds(info)
        ranges = rng.items() if isinstance(rng, dict) else [(unit, rng)]
        for u, (lo, hi) in ranges:
            assert u, f"{name}.{field}: no unit"
            assert lo < hi, f"{name}.{field}"
            assert lo >= lo_ok and hi <= hi_ok, f"{name}.{field}: {lo}..{hi} outside the bounds"
            gt = any(getattr(m, "gt", None) is not None for m in info.metadata)
            assert not (gt and lo == lo_ok), f"{name}.{field}: {lo} is excluded (gt)"


def _asmc(solver="nullspace"):
    """The Solanes stack without updaters (fixed gains), as on a robot."""
    return Controller.from_files(
        "panda", "solanes2018_asmc", solver, references={"path": {**CIRCLE, "start_time": 3.0}}
    )


def test_the_sliders_are_the_declared_parameters_with_units_and_ranges():
    ctrl = _asmc()
    panel = TuningPanel(ctrl)
    names = set(panel.sliders)
    for expected in ("force_equality.targets.z", "force_equality.targets.alpha",
                     "force_equality.gains.z", "force_equality.switching_gain",
                     "force_equality.k", "force_limit.f_max", "force_limit.gains.x",
                     "pose_tracking.kp", "pose_tracking.kv", "pose_tracking.switching_gain",
                     "posture.kp", "posture.kv"):  # fmt: skip
        assert expected in names
    assert not any(n.startswith("joint_limits") for n in names)
    z = panel.sliders["force_equality.targets.z"]
    assert (z.min, z.max, z.value) == (-40.0, 40.0, -15.0) and "[N]" in z.description
    assert "[N m]" in panel.sliders["force_equality.targets.alpha"].description
    kp = panel.sliders["pose_tracking.kp"]
    assert (kp.min, kp.max, kp.value) == (0.0, 50.0, 3.0) and "[1/s^2]" in kp.description
    w = panel.sliders["force_limit.gains.y"]
    assert w.value == pytest.approx(2.3) and "[-]" in w.description
    assert len(tunables(ctrl)) == len(panel.sliders)


def _normal_acceleration(out):
    """(J_n q'')_z [m/s^2]: the commanded acceleration of the tool along its own Z axis."""
    return float(out.snapshot.jacobian_tool_local[2] @ out.command)


@pytest.mark.parametrize("solver", ["nullspace", "hqp"])
def test_a_force_reference_slider_changes_the_normal_acceleration_with_its_sign(solver):
    """Eq. (27)-(30): K_eq (J_n q'')_z = W_z u+ sign(phi_z) (wbc's restoring sign folded in).

    Measured F_z = -15 N at rest. With the reference at -15 N, phi = 0: no normal acceleration.
    Asking -25 N (press harder) makes phi = +10 N: +W u+ / K_eq = 0.33 * 0.06 / 0.15 =
    0.132 m/s^2 along the tool's Z (into the surface); asking -5 N, the same away from it.
    """
    ctrl = _asmc(solver)
    rel = 1e-6 if solver == "nullspace" else 1e-4  # exact recursion; the QP's tolerance
    task = next(t for t in ctrl.stack.tasks if t.name == "force_equality")
    panel = TuningPanel(ctrl)
    q = ctrl.robot.q_home
    reading = Reading(0.0, q, np.zeros(7), np.array([0.0, 0.0, -15.0, 0.0, 0.0, 0.0]))
    assert _normal_acceleration(ctrl.tick(reading)) == pytest.approx(0.0, abs=1e-9)
    expected = 0.33 * 0.06 / 0.15
    for target, sign in ((-25.0, 1.0), (-5.0, -1.0)):
        panel.sliders["force_equality.targets.z"].value = target
        reading.t += 0.02
        assert task.reference[0] != target  # queued: nothing changes inside a tick
        assert panel.apply() == ["force_equality.targets.z"]
        assert task.reference[0] == target and task.params.targets["z"] == target
        assert ctrl.desired_normal_force() == -target  # the force_n_ref column follows
        a_n = _normal_acceleration(ctrl.tick(reading))
        assert a_n == pytest.approx(sign * expected, rel=rel)
    # the gain weight W_z doubles it, and a reset keeps the tuned values
    panel.sliders["force_equality.gains.z"].value = 0.66
    panel.apply()
    ctrl.reset()
    assert task.gains[0] == 0.66 and task.reference[0] == -5.0
    ctrl.tick(reading)  # the rate estimate starts again after a reset
    reading.t += 0.02
    assert _normal_acceleration(ctrl.tick(reading)) == pytest.approx(-2 * expected, rel=rel)


def test_a_tracking_gain_slider_changes_the_task_acceleration_by_the_gain_step_times_error():
    """Eq. (37): J q'' = p''_ref + K_Tv e' + K_Tp e - J'q'; a K_Tp step adds dK_Tp e."""
    # (the QP solves to its tolerance: 1e-6 m/s^2 here)
    ctrl = Controller.from_files("panda", "free_space", "hqp", references={"path": CIRCLE})
    tracking = next(t for t in ctrl.stack.tasks if t.name == "pose_tracking")
    panel = TuningPanel(ctrl)
    reading = Reading(2.0, ctrl.robot.q_home, np.zeros(7), np.zeros(6))  # the path has moved
    before = ctrl.tick(reading)
    error = tracking.error.copy()
    assert np.linalg.norm(error[:3]) > 5e-3  # [m]
    a_before = before.snapshot.jacobian_analytic @ before.command
    panel.sliders["pose_tracking.kp"].value = 10.0
    panel.apply()
    assert tracking.params.kp == 10.0
    after = ctrl.tick(reading)
    a_after = after.snapshot.jacobian_analytic @ after.command
    np.testing.assert_allclose(a_after - a_before, (10.0 - 3.0) * error, rtol=1e-4, atol=1e-6)


def test_a_value_the_declaration_refuses_is_refused_naming_the_parameter():
    ctrl = Controller.from_files("panda", "free_space", "hqp", references={"path": CIRCLE})
    kv = next(t for t in tunables(ctrl) if t.name == "pose_tracking.kv")
    with pytest.raises(WbcError, match=r"pose_tracking\.kv = 0: .*greater than 0"):
        kv.set(0.0)
    assert kv.value() == 5.0
    panel = TuningPanel(ctrl)
    panel._pending["posture.kp"] = -1.0  # what no slider can send, but a caller could
    with pytest.raises(WbcError, match=r"posture\.kp = -1"):
        panel.apply()
    assert panel.sliders["posture.kp"].value == 1.0


def test_live_tuning_applies_slider_changes_between_ticks_of_a_session_and_plots():
    session = Session(load_scenario("solanes2018_obstacle_midpoint", ["duration=2"]))
    session.reset()
    live = LiveTuning(session, plot_every=20)
    assert live.run(30) == 30
    force = next(t for t in session.stack.tasks if t.name == "force_equality")
    live.panel.sliders["force_equality.targets.z"].value = -25.0
    assert live.panel.pending == {"force_equality.targets.z": -25.0}
    asyncio.run(live.run_async(10))  # the loop that keeps widgets live applies it
    assert live.panel.pending == {} and force.reference[0] == -25.0
    cols = session.log.columns()
    assert cols["force_n_ref"][29] == 15.0 and cols["force_n_ref"][30] == 25.0
    assert live.marks and math.isclose(live.marks[0][0], 0.6, abs_tol=1e-9)
    assert live.plot.value[:8] == b"\x89PNG\r\n\x1a\n"
    s = live.series()
    assert len(s["t"]) == 40 and np.all(np.isfinite(s["tracking_error"]))
    live.panel.refresh()  # the adapted gains shown, nothing queued
    assert live.panel.pending == {}
