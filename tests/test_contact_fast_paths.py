"""The contact step's reused buffers give the values of the plain formulas, bit for bit.

The obstacle forces of :class:`~wbc.sim.contact.ContactModel` are computed in work buffers that
every obstacle and every step overwrite; here a plain implementation of the same law (fresh arrays,
``np.where``) is run beside it on yawed, scheduled, damped and stacked boxes, across many tool
poses, and must agree to the last bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from wbc.rpy import rotation_from_urdf_rpy
from wbc.sim.contact import ContactModel
from wbc.sim.obstacle import Obstacle, ObstacleSpec
from wbc.sim.surface import DefectSpec, Surface, SurfaceSpec
from wbc.sim.tool_shape import ToolShapeSpec

SCHEDULE = [{"t": 0.0, "value": [0.09, 0.0]}, {"t": 1.0, "value": [0.03, 0.02]}]
OBSTACLES = [
    ObstacleSpec(center=(0.06, 0.0), size=(0.05, 0.08), height=0.01, yaw=0.4, damping=50.0),
    ObstacleSpec(
        center=(0.0, 0.0),
        size=(0.04, 0.04),
        height=0.015,
        position_schedule=SCHEDULE,
        damping=80.0,
        appear_at=0.2,
    ),
    ObstacleSpec(center=(-0.05, 0.02), size=(0.06, 0.03), height=0.004),
]


def _plain_obstacle_forces(cm: ContactModel, t, X_side, near, z_top):
    """The obstacle law of :mod:`wbc.sim.contact` with a fresh array for every quantity."""
    touched = [False] * len(cm.obstacles)
    energy, f_xy = 0.0, None
    xy = X_side[:, :2]
    for j in near:
        obs = cm.obstacles[j]
        if obs.has_yaw:
            local = np.dot(xy, obs.rot_surface_to_local) - obs.center_local(t)
        else:
            local = xy - obs.center_local(t)
        depth2 = obs.half_size_arr - np.abs(local)
        depth = np.minimum(depth2[:, 0], depth2[:, 1])
        if z_top < obs.height:
            depth = np.maximum(depth, 0.0)
        else:
            depth = np.where((depth > 0.0) & (X_side[:, 2] < obs.height), depth, 0.0)
        f = depth * (obs.stiffness * cm._w_side)
        e = 0.5 * float(np.dot(f, depth))
        if e == 0.0:
            continue
        touched[j] = True
        energy += e
        normal = np.copysign(depth2 < depth2[:, ::-1], local)
        if obs.has_yaw:
            normal = np.dot(normal, obs.rot_surface_to_local.T)
        if obs.damping > 0.0:
            v_rel = X_side[:, 3:5] - obs.center_rate(t)
            rate = -np.einsum("ij,ij->i", normal, v_rel) * (depth > 0.0)
            f = np.maximum(f + rate * (obs.damping * cm._w_side), 0.0)
        normal = normal * f[:, None]
        f_xy = normal if f_xy is None else f_xy + normal
    F = np.zeros((X_side.shape[0], 3))
    if f_xy is not None:
        F[:, :2] = f_xy
    return F, tuple(touched), energy


@pytest.mark.parametrize("shape", [ToolShapeSpec(kind="flat", size_x=0.04, size_y=0.03),
                                   ToolShapeSpec(kind="ball", radius=0.01)])  # fmt: skip
def test_obstacle_forces_in_work_buffers_match_the_plain_law_bit_for_bit(shape):
    cm = ContactModel(SurfaceSpec(stiffness=1e4, damping=20.0, mu=0.3), shape, OBSTACLES)
    rng = np.random.default_rng(4)
    m = cm._P_side.shape[0]
    touched_any = 0
    for _ in range(400):
        t = float(rng.uniform(0.0, 1.2))
        X = np.column_stack(
            [
                rng.uniform(-0.1, 0.1, (m, 2)),
                rng.uniform(-0.005, 0.02, m),
                rng.normal(0, 0.2, (m, 3)),
            ]
        )
        near = tuple(j for j in range(len(OBSTACLES)) if cm.obstacles[j].active(t))
        z_top = float(rng.choice([0.0, 0.012, 0.03]))
        F = np.full((m, 3), np.nan)
        touched, energy = cm._obstacle_forces(t, X, F, near, z_top)
        F_ref, touched_ref, energy_ref = _plain_obstacle_forces(cm, t, X, near, z_top)
        assert touched == touched_ref
        assert energy == energy_ref
        assert F.tobytes() == F_ref.tobytes()
        touched_any += any(touched)
    assert touched_any > 50  # the poses do reach into the boxes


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


def test_defect_gradient_with_the_windows_swapped_in_place_is_the_plain_product():

    defects = [
        DefectSpec(
            kind="depression", center=(0.1, 0.0), length=0.2, width=0.12, flank=0.02, depth=0.003
        ),
        DefectSpec(
            kind="bump",
            center=(0.0, 0.05),
            length=0.1,
            width=0.06,
            flank=0.015,
            height=0.002,
            direction=0.7,
        ),
    ]
    surface = Surface(SurfaceSpec(defects=defects))
    xy = np.random.default_rng(6).uniform(-0.1, 0.2, (500, 6))[:, :2]
    h, grad = surface.height_and_gradient(xy)
    # the same raised-cosine windows, the partner window picked by an index array
    local = np.dot(xy, surface._def_rot) - surface._def_off
    phi = np.minimum(
        np.maximum(np.abs(local) * surface._def_scale - surface._def_shift, 0.0), np.pi
    )
    win = (np.cos(phi) + 1.0) * 0.5
    dwin = np.copysign(np.sin(phi), local) * surface._def_dscale
    partner = np.array([1, 0, 3, 2])
    assert np.array_equal(h, np.dot(win[:, 0::2] * win[:, 1::2], surface._def_amp))
    assert grad.tobytes() == np.dot(dwin * win[:, partner], surface._def_grad_map).tobytes()
    assert np.count_nonzero(grad) > 100
