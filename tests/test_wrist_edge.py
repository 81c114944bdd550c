"""The wrist divergence of the relaxed 6.3 runs is the law's, and the run now stops before it.

Pushed sideways by an obstacle's edge with no surface under its face, the tool feels a torque about
its own y axis (the push on its side, 5 mm above the face) that no rotation of the tool removes:
the alpha/beta rows of the force equality (Solanes eq. 5) drive the measured torque to zero by
turning the tool, the edge keeps pushing, and the pitch climbs towards pi/2, where E^-1 of eq. (4)
multiplies the command, and the plant diverges (joints at more than 10 times their speed limits,
within 3 s of the start). :func:`wbc.model.rpy.check_rates_amplification` refuses the angles
where E^-1 amplifies more than ``RATES_AMPLIFICATION_MAX`` (:mod:`wbc.model.rpy` derives the
bound): a controller that applies it stops the run there, well before the divergence.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import configuration_at_angles

from wbc.core.stop import StopKind
from wbc.model import rpy
from wbc.model.robot import load_robot
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

EDGE_WITHOUT_SURFACE = [
    "duration=3",
    "plant.surface.position=[0.0, 0.0, 0.28]",  # [m] 100 mm below the tool's face
    "plant.obstacles[0].center=[0.3015, 0.0]",  # [m] its +x edge 8 mm inside the tool's side
    "plant.obstacles[0].height=0.12",  # [m] its top above the tool
    "references.path.start_time=100",  # [s] no circle: the tool is held where it starts
]
"""The 6.3 scenario, its plate pressing on the tool from the start, nothing under the face."""

DIVERGENCE_SPEED_RATIO = 10.0
"""The plant's divergence stop: a joint faster than 10 times its velocity limit."""


@pytest.fixture(scope="module")
def edge_run():
    scenario = load_scenario("solanes2018_initial_gain_0069_delay", EDGE_WITHOUT_SURFACE)
    session = Session(scenario)
    session.reset()
    while session.step():
        pass
    return session, session.log.columns()


def test_the_amplification_is_the_norm_of_e_inverse():
    rng = np.random.default_rng(0)
    for _ in range(200):
        angles = np.array([rng.uniform(-3, 3), rng.uniform(-1.55, 1.55), rng.uniform(-3, 3)])
        norm = np.linalg.norm(rpy.rates_matrix_inv(angles), 2)
        assert rpy.rates_amplification(angles[1]) == pytest.approx(norm, rel=1e-12)
    assert rpy.rates_amplification(0.0) == 1.0
    assert rpy.rates_amplification(math.acos(rpy.PITCH_STOP_COS)) == pytest.approx(
        rpy.RATES_AMPLIFICATION_MAX, rel=1e-12
    )
    assert rpy.PITCH_SINGULAR_COS < rpy.PITCH_STOP_COS


def test_the_check_refuses_the_angles_where_e_inverse_amplifies_beyond_the_bound():
    robot = load_robot("panda")
    bound = math.acos(rpy.PITCH_STOP_COS)  # [rad] 81.9 deg
    for pitch in (bound - 1e-3, -(bound - 1e-3)):
        q = configuration_at_angles(robot, [0.3, pitch, -0.2])
        snap = robot.snapshot(q, np.zeros(robot.nv))
        assert snap.pose_tool[4] == pytest.approx(pitch, abs=1e-9)
        rpy.check_rates_amplification(snap.pose_tool[4])
    for pitch in (bound + 1e-3, -(bound + 1e-3)):
        # the snapshot still has its kinematics there: only the check refuses
        q = configuration_at_angles(robot, [0.3, pitch, -0.2])
        snap = robot.snapshot(q, np.zeros(robot.nv))
        with pytest.raises(rpy.RpySingularity, match="would amplify the orientation command 10"):
            rpy.check_rates_amplification(snap.pose_tool[4])
    with pytest.raises(rpy.RpySingularity):
        rpy.check_rates_amplification(float("nan"))


def test_pressed_on_an_edge_with_no_surface_under_it_the_tool_tips(edge_run):
    """The law's: the edge's torque stays while the tool turns, the pitch climbs to the bound."""
    session, cols = edge_run
    assert np.all(cols["force_n"] == 0.0)  # the face never touches the surface
    assert cols["true_fx"][0] > 5.0  # [N] the edge pushes the side from the start (8 mm, 1 kN/m)
    pushed = cols["true_fx"] > 1.0  # [N]
    # the edge's torque about the tool's y axis keeps one sign while it pushes: turning the
    # tool does not remove it
    assert np.all(np.sign(cols["true_ty"][pushed]) == np.sign(cols["true_ty"][0]))
    gain = np.array([rpy.rates_amplification(b) for b in cols["tool_pitch"]])
    assert np.max(gain) > 0.5 * rpy.RATES_AMPLIFICATION_MAX
    assert session.stop is not None
    assert session.stop.kind is StopKind.SINGULAR  # the controller's stop, not the plant's


def test_the_command_grows_with_the_amplification_and_the_bound_comes_before_the_divergence(
    edge_run,
):
    """Where the pitch passes the bound the joints are still far from the divergence criterion.

    The run ends there: the controller applies :func:`wbc.model.rpy.check_rates_amplification`
    to the snapshot's pitch (a singular stop); without it the plant diverged a few ticks later.
    """
    session, cols = edge_run
    robot = session.robot
    commands = np.abs(np.column_stack([cols[f"cmd{j + 1}"] for j in range(robot.nv)])).max(axis=1)
    speeds = np.abs(np.column_stack([cols[f"qd{j + 1}"] for j in range(robot.nv)])) / robot.v_max
    gain = np.array([rpy.rates_amplification(b) for b in cols["tool_pitch"]])
    assert session.stop.kind is StopKind.SINGULAR  # the controller's stop at the first tick beyond
    assert "would amplify the orientation command" in session.stop.detail
    last = len(cols["t"]) - 1  # the stopping tick sends no command and is not recorded
    start = float(np.median(commands[:10]))  # [rad/s^2] the first 0.2 s, the tool upright
    # on the way up the command grows about as fast as E^-1 amplifies (measured: 0.75 times the
    # upright command per unit of amplification at the last tick before the bound)
    assert commands[last] >= 0.5 * gain[last] * start
    assert gain[last] > 0.5 * rpy.RATES_AMPLIFICATION_MAX
    # and up to the bound no joint is near the plant's divergence criterion
    assert np.max(speeds[: last + 1]) < 0.5 * DIVERGENCE_SPEED_RATIO
