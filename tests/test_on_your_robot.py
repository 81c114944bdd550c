"""A controller built from a robot file and a stack file (no scenario), as on a real robot."""

from types import SimpleNamespace

import numpy as np
import pytest

from wbc.control.controller import Controller
from wbc.core.errors import ScenarioError
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

CIRCLE = {"type": "circle", "radius": 0.08, "period": 10.0, "ramp_time": 1.0}


@pytest.mark.parametrize(
    ("scenario", "robot", "stack", "solver", "path", "updaters"),
    [
        ("free_space_circle", "panda", "free_space", "hqp", CIRCLE, []),
        (
            "solanes2018_obstacle_midpoint",
            "panda",
            "solanes2018_asmc",
            "nullspace",
            {**CIRCLE, "start_time": 3.0},
            [
                {"type": "switching_gain", "task": "force_equality", "mu": 0.02},
                {"type": "inequality_switching_gain", "task": "force_limit", "mu": 0.2},
            ],
        ),
    ],
)
def test_from_files_commands_what_the_scenario_commands_bit_for_bit(
    scenario, robot, stack, solver, path, updaters
):
    """The same declarations fed the same measurements give the same bits, tick by tick."""
    session = Session(load_scenario(scenario))
    session.reset()
    ctrl = Controller.from_files(
        robot, stack, solver, rate_hz=50.0, references={"path": path}, updaters=updaters
    )
    assert [type(u) for u in ctrl.updaters] == [type(u) for u in session.controller.updaters]
    for _ in range(100 if updaters else 50):  # 2 s: contact and the first adaptations
        out = ctrl.tick(session.obs)  # the measurement the scenario's controller reads
        assert session.step()
        assert np.array_equal(out.command, session.last.command)
    if updaters:  # the adapted gains went the same way
        mine = next(t for t in ctrl.stack.tasks if t.name == "force_equality")
        theirs = next(t for t in session.stack.tasks if t.name == "force_equality")
        assert np.array_equal(mine.gains, theirs.gains)
        assert session.plant.t > 1.0 and np.max(np.abs(session.log.columns()["force_n"])) > 5.0


@pytest.mark.parametrize(
    ("kwargs", "place", "words"),
    [
        ({"solver": "hqpp"}, "solver", "did you mean 'hqp'"),
        ({"robot": "pandaa"}, "robot", "panda"),
        ({"solver_options": {"hqp": {"polsh": True}}}, "solver_options.hqp.polsh", "polish"),
        ({"rate_hz": 0.0}, "rate_hz", "greater than 0"),
        ({"stack": "no_such_stack"}, "stack", "no_such_stack"),
        ({"updaters": [{"type": "switching_gain", "task": "nope"}]}, "updaters[0].task", "nope"),
        (
            {"updaters": [{"type": "switching_gain", "task": "pose_tracking"}]},
            "updaters[0].task",
            "ForceEquality",
        ),
        ({"references": {"path": {"type": "circle", "radius": -1}}}, "references.path", "radius"),
        ({"anchor_q": [0.0, 1.0]}, "anchor_q", "7 finite values"),
    ],
)
def test_bad_arguments_name_their_place(kwargs, place, words):
    args = {"robot": "panda", "stack": "solanes2018_asmc", "references": {"path": CIRCLE}}
    args.update(kwargs)
    with pytest.raises(ScenarioError) as err:
        Controller.from_files(**args)
    assert err.value.path.startswith(place), err.value
    assert words in str(err.value)


def test_a_stack_without_its_reference_names_the_stack_file_and_the_task():
    with pytest.raises(ScenarioError) as err:
        Controller.from_files("panda", "free_space", "hqp")  # no `path` reference given
    assert err.value.file.endswith("free_space.yaml")
    assert err.value.path == "levels[0].tasks[0]" and "path" in err.value.cause


def test_references_start_at_the_anchor_configuration():
    """A fixed offset of 0 from the anchor: at the anchor, at rest, the tracking error is 0."""
    from wbc.model.robot import load_robot

    robot = load_robot("panda")
    q = robot.q_home + 0.05
    ctrl = Controller.from_files(
        robot, "free_space", "hqp", references={"path": CIRCLE}, anchor_q=q
    )

    # what a robot driver hands over: time [s], joints [rad, rad/s], wrench [N, N m]
    reading = SimpleNamespace(t=0.0, q=q, v=np.zeros(7), wrench_in_tool=np.zeros(6))
    out = ctrl.tick(reading)
    assert out.stop is None
    tracking = ctrl.stack.tasks[1]
    assert np.max(np.abs(tracking.error)) < 1e-12
