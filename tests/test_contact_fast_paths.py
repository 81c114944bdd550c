"""The contact step's caches and reused buffers do not change its values, to the last bit.

:class:`~wbc.sim.contact.ContactModel` caches a static surface's pose, keeps one obstacle table
whose per-step rows (presence, centre, centre rate) it overwrites, reuses the kernel's flag buffer
and hands the kernel C-ordered float arrays whatever the caller passes. Here a model used across
many steps, in any order, must give what a fresh model gives, bit for bit.
"""

from __future__ import annotations

import numpy as np
from helpers import CONTACT_OBSTACLES as OBSTACLES

from wbc.model.rpy import rotation_from_urdf_rpy
from wbc.model.tool_shape import ToolShapeSpec
from wbc.sim.contact import ContactModel
from wbc.sim.obstacle import Obstacle
from wbc.sim.surface import SurfaceSpec


def _pose(rng: np.random.Generator) -> tuple:
    rpy = rng.normal(0.0, 0.05, 3)
    rpy[0] += np.pi  # tool face down
    p = np.array([*rng.uniform(-0.08, 0.08, 2), rng.uniform(-0.002, 0.004)])
    return (
        float(rng.uniform(0.2, 1.0)),
        rotation_from_urdf_rpy(rpy),
        p,
        rng.normal(0, 0.1, 3),
        rng.normal(0, 0.5, 3),
    )


def test_a_contact_step_does_not_depend_on_the_steps_before_it():
    tool = ToolShapeSpec(kind="flat", size_x=0.04, size_y=0.03)
    cm = ContactModel(SurfaceSpec(stiffness=1e4, damping=20.0, mu=0.3), tool, OBSTACLES)
    rng = np.random.default_rng(5)
    poses = [_pose(rng) for _ in range(300)]
    first = [cm.compute(*pose) for pose in poses]
    assert sum(any(r.obstacle_touched) for r in first) > 20
    for pose, before in zip(reversed(poses), reversed(first), strict=True):
        again = cm.compute(*pose)  # the work buffers hold another step's values
        assert again.wrench_world.tobytes() == before.wrench_world.tobytes()
        assert again.side_forces_world.tobytes() == before.side_forces_world.tobytes()
        assert again.obstacle_touched == before.obstacle_touched
        assert again.elastic_energy == before.elastic_energy


def test_obstacle_center_as_floats_is_its_center():
    static, moving = Obstacle(OBSTACLES[0]), Obstacle(OBSTACLES[1])
    for t in (0.0, 0.3, 0.77, 2.0):
        assert static.center_xy(t) == tuple(static.center(t).tolist())
        assert moving.center_xy(t) == tuple(moving.center(t).tolist())
    assert static.always_active and not moving.always_active


def test_timed_obstacle_rows_and_flags_follow_each_steps_time():
    tool = ToolShapeSpec(kind="flat", size_x=0.04, size_y=0.03)
    timed = [*OBSTACLES[:2], OBSTACLES[1].model_copy(update={"disappear_at": 0.6})]
    surface = SurfaceSpec(stiffness=1e4, damping=20.0, mu=0.3)
    cm = ContactModel(surface, tool, timed)
    rng = np.random.default_rng(8)
    flips = set()
    for _ in range(200):
        t, R, p, v, w = _pose(rng)
        t = float(rng.uniform(0.0, 1.2))  # across appear_at and disappear_at
        res = cm.compute(t, R, p, v, w)
        fresh = ContactModel(surface, tool, timed).compute(t, R, p, v, w)
        assert res.wrench_world.tobytes() == fresh.wrench_world.tobytes()
        assert res.obstacle_touched == fresh.obstacle_touched
        assert res.elastic_energy == fresh.elastic_energy
        flips.add(res.obstacle_touched)
    assert len(flips) >= 4  # obstacles touched, untouched, absent in different steps


def test_pinocchio_ordered_and_list_inputs_give_the_same_bits():
    """The model hands the compiled law C-ordered float64 whatever it is given (the law itself
    takes views and refuses other layouts: tests/test_contact_kernel.py)."""
    tool = ToolShapeSpec(kind="flat", size_x=0.04, size_y=0.03)
    cm = ContactModel(SurfaceSpec(stiffness=1e4, damping=20.0, mu=0.3), tool, OBSTACLES)
    rng = np.random.default_rng(3)
    for _ in range(50):
        t, R, p, v, w = _pose(rng)
        ref = cm.compute(t, R, p, v, w)
        for args in ((np.asfortranarray(R), p, v, w), (R.tolist(), list(p), list(v), list(w))):
            res = cm.compute(t, *args)
            assert res.wrench_world.tobytes() == ref.wrench_world.tobytes()
            assert res.side_forces_world.tobytes() == ref.side_forces_world.tobytes()


def test_a_static_surface_gives_what_the_same_pose_given_by_schedules_gives():
    tool = ToolShapeSpec(kind="flat", size_x=0.04, size_y=0.03)
    pose = {"position": (0.01, -0.02, 0.03), "rpy": (0.1, -0.2, 0.7), "damping": 5.0, "mu": 0.2}
    held = [{"t": 0.0, "value": [0.0, 0.0, 0.0]}]
    static = ContactModel(SurfaceSpec(**pose), tool, OBSTACLES)
    scheduled = ContactModel(
        SurfaceSpec(**pose, translation_schedule=held, tilt_schedule=held), tool, OBSTACLES
    )
    assert static.surface.is_static and not scheduled.surface.is_static
    rng = np.random.default_rng(4)
    R_sw, p_sw, _, _ = static.surface.state(0.0)
    for _ in range(100):
        t, R, p, v, w = _pose(rng)
        R, p = R_sw @ R, p_sw + R_sw @ p
        a, b = static.compute(t, R, p, v, w), scheduled.compute(t, R, p, v, w)
        assert a.wrench_world.tobytes() == b.wrench_world.tobytes()
        assert a.penetration.tobytes() == b.penetration.tobytes()
