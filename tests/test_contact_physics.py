"""Contact physics of wbc.sim.contact against closed-form mechanics (no robot, no Pinocchio).

Set-up used throughout: the surface frame is the world frame unless stated (Z up, outward normal);
a tool "pressing" has its Z axis (out of the face) pointing down, R_tool_to_world = Rx(pi), so tool
X = world X, tool Y = -world Y, tool Z = -world Z. The tool origin at world height -d puts the face
d below the surface: penetration d.
"""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from wbc.model.rpy import rotation_from_urdf_rpy
from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec
from wbc.sim.contact import ContactModel
from wbc.sim.obstacle import ObstacleSpec
from wbc.sim.schedule import Schedule, ScheduleSpec
from wbc.sim.sensor import wrench_transform
from wbc.sim.surface import DefectSpec, Surface, SurfaceSpec

A_X, B_Y = 0.043, 0.043  # Solanes' tool face [m]
ZERO3 = np.zeros(3)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


PRESS = rot_x(math.pi)  # tool Z pointing down into the surface


def flat_tool(size_x=A_X, size_y=B_Y, grid=4, **kw):
    return ToolShapeSpec(kind="flat", size_x=size_x, size_y=size_y, grid=grid, **kw)


def model(surface=None, tool=None, obstacles=()):
    surface = SurfaceSpec(mu=0.0) if surface is None else surface
    return ContactModel(surface, flat_tool() if tool is None else tool, obstacles)


# --------------------------------------------------------------------------------------------------
# Static press
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("stiffness", [1.0e4, 3.3e3])  # [N/m]
@pytest.mark.parametrize("grid", [4, 5])
def test_flat_press_gives_stiffness_times_penetration(stiffness, grid):
    d = 0.002  # [m]
    cm = model(SurfaceSpec(stiffness=stiffness, mu=0.3), flat_tool(grid=grid))
    r = cm.compute(0.0, PRESS, np.array([0.0, 0.0, -d]), ZERO3, ZERO3)
    assert r.force_normal == pytest.approx(stiffness * d, rel=1e-9)
    np.testing.assert_allclose(r.penetration, d, rtol=1e-12)
    # World: the surface pushes the tool up. Tool frame: along -Z_tool (Solanes F_z < 0).
    assert r.force_world[2] == pytest.approx(stiffness * d, rel=1e-9)
    assert r.force_tool[2] == pytest.approx(-stiffness * d, rel=1e-9)
    assert np.all(np.abs(r.torque_tool) < 1e-9)
    assert np.all(np.abs(r.force_tool[:2]) < 1e-9)
    assert r.elastic_energy == pytest.approx(0.5 * stiffness * d * d, rel=1e-9)
    np.testing.assert_allclose(r.point_forces_world.sum(axis=0), r.force_world, atol=1e-12)


def test_flat_press_on_a_tilted_surface_is_the_same_in_surface_axes():
    d, k = 0.0015, 8.0e3
    rpy = (0.3, -0.2, 1.1)
    R_s = rotation_from_urdf_rpy(rpy)
    p_s = np.array([0.4, -0.1, 0.25])
    cm = model(SurfaceSpec(position=tuple(p_s), rpy=rpy, stiffness=k, mu=0.0))
    R_tool = R_s @ rot_z(0.7) @ PRESS  # aligned with the surface, any yaw
    p_tool = p_s + R_s @ np.array([0.02, 0.01, -d])
    r = cm.compute(0.0, R_tool, p_tool, ZERO3, ZERO3)
    assert r.force_normal == pytest.approx(k * d, rel=1e-9)
    np.testing.assert_allclose(r.force_world, k * d * R_s[:, 2], atol=1e-9)
    np.testing.assert_allclose(r.wrench_tool, [0, 0, -k * d, 0, 0, 0], atol=1e-9)


def test_out_of_contact_gives_nothing():
    cm = model()
    r = cm.compute(0.0, PRESS, np.array([0.0, 0.0, 0.001]), np.array([0, 0, -1.0]), ZERO3)
    assert r.force_normal == 0.0 and not r.in_contact
    np.testing.assert_array_equal(r.wrench_world, np.zeros(6))
    np.testing.assert_allclose(r.penetration, -0.001)


def test_tool_geometry_weights_and_second_moments():
    a, b = 0.06, 0.04
    tool = ToolGeometry(flat_tool(a, b, grid=4, side_points_per_edge=5))
    assert tool.face_weights.sum() == pytest.approx(1.0, abs=1e-15)
    ixx, iyy, ixy = tool.face_second_moments()
    assert ixx == pytest.approx(a * a / 12, rel=1e-12)
    assert iyy == pytest.approx(b * b / 12, rel=1e-12)
    assert abs(ixy) < 1e-18
    np.testing.assert_allclose(tool.face_points_in_tool[:, 2], 0.0)
    assert tool.n_side == 16
    np.testing.assert_allclose(tool.side_points_in_tool[:, 2], -0.005)  # mid-thickness
    # the points of one edge (x = +a/2, corners included) carry a total weight of 1
    edge = np.isclose(tool.side_points_in_tool[:, 0], a / 2)
    assert edge.sum() == 5
    assert tool.side_weights[edge].sum() == pytest.approx(1.0)


# --------------------------------------------------------------------------------------------------
# Tilt torque
# --------------------------------------------------------------------------------------------------


def test_small_tilt_about_tool_x_gives_the_continuous_face_torque():
    r"""Torque of a face of a x b tilted by theta about tool X, centre at depth d.

    R = Rx(pi) Rx(theta). A face point (x, y, 0) is at world (x, -y cos(theta), -d - y sin(theta)),
    so its penetration is d + y sin(theta): for theta > 0 the +y_tool side goes deeper. With the
    pressure k = K_e / (a b) per area the force on dA is k (d + y sin(theta)) dA along +Z_world at
    lever r = (x, -y cos(theta), -y sin(theta)); (r x f)_x = r_y f_z = -y cos(theta) f. Hence
    tau_world_x = -k cos(theta) sin(theta) int y^2 dA = -K_e sin(theta) cos(theta) b^2 / 12
    (int y (d) dA = 0, int y^2 dA = a b^3 / 12). Tool X = world X, so tau_tool_x has the same value:
    NEGATIVE for theta > 0, a restoring torque that turns the tool back to the surface. Small angle:
    tau_x ~ -K_e theta b^2 / 12. Gauss-Legendre (n >= 2) integrates this quadratic pressure moment
    exactly, so the discrete torque equals the continuous one to rounding.
    """
    k_e, d, theta = 1.0e4, 0.002, 0.01
    a, b = 0.05, 0.03
    assert d > 0.5 * b * math.sin(theta)  # the whole face is in contact
    cm = model(SurfaceSpec(stiffness=k_e, mu=0.0), flat_tool(a, b, grid=4))
    r = cm.compute(0.0, PRESS @ rot_x(theta), np.array([0.0, 0.0, -d]), ZERO3, ZERO3)
    exact = -k_e * math.sin(theta) * math.cos(theta) * b * b / 12.0
    assert r.torque_tool[0] == pytest.approx(exact, rel=1e-9)
    assert r.torque_tool[0] == pytest.approx(-k_e * theta * b * b / 12.0, rel=2 * theta**2)
    assert abs(r.torque_tool[1]) < 1e-12 and abs(r.torque_tool[2]) < 1e-12
    assert r.force_normal == pytest.approx(k_e * d, rel=1e-9)  # first moment is zero


def test_small_tilt_about_tool_y_uses_the_other_side_length():
    r"""R = Rx(pi) Ry(theta): point (x, 0, 0) -> world (x cos, 0, -d + x sin): penetration
    d - x sin(theta); tau_world_y = -int x cos(theta) f dA = +K_e sin cos a^2/12; tool Y = -world Y,
    so tau_tool_y = -K_e sin(theta) cos(theta) a^2 / 12 (restoring again)."""
    k_e, d, theta = 2.0e4, 0.002, -0.02
    a, b = 0.05, 0.03
    cm = model(SurfaceSpec(stiffness=k_e, mu=0.0), flat_tool(a, b, grid=5))
    r = cm.compute(0.0, PRESS @ rot_y(theta), np.array([0.0, 0.0, -d]), ZERO3, ZERO3)
    exact = -k_e * math.sin(theta) * math.cos(theta) * a * a / 12.0
    assert r.torque_tool[1] == pytest.approx(exact, rel=1e-9)
    assert abs(r.torque_tool[0]) < 1e-12


# --------------------------------------------------------------------------------------------------
# Friction and damping
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("heading", [0.0, 0.3, 2.5])  # [rad]
def test_steady_sliding_friction_opposes_velocity_with_mu_fn(heading):
    k_e, d, mu, speed, eps = 1.0e4, 0.0015, 0.3, 0.05, 1e-3
    cm = model(SurfaceSpec(stiffness=k_e, mu=mu, friction_velocity_eps=eps))
    v = speed * np.array([math.cos(heading), math.sin(heading), 0.0])
    r = cm.compute(0.0, PRESS, np.array([0.0, 0.0, -d]), v, ZERO3)
    f_t = r.force_friction_world
    assert abs(f_t[2]) < 1e-12
    assert np.dot(f_t, v) / (np.linalg.norm(f_t) * speed) == pytest.approx(-1.0, abs=1e-12)
    fn = r.force_normal
    assert np.linalg.norm(f_t) == pytest.approx(mu * fn, rel=5e-3)
    regularised = mu * fn * speed / math.sqrt(speed**2 + eps**2)
    assert np.linalg.norm(f_t) == pytest.approx(regularised, rel=1e-12)
    np.testing.assert_allclose(r.force_world[:2], f_t[:2], atol=1e-12)  # all of it in the wrench
    # friction at the face (z = 0 of the tool) has no lever arm about tool X, Y through the origin
    assert np.all(np.abs(r.torque_tool[:2]) < 1e-12)


def test_friction_uses_the_velocity_relative_to_a_moving_surface():
    # The surface slides along world X at 0.02 m/s; a tool moving with it does not slide.
    sched = [{"t": 0.0, "value": [0.0, 0.0, 0.0]}, {"t": 10.0, "value": [0.2, 0.0, 0.0]}]
    cm = model(SurfaceSpec(mu=0.5, translation_schedule=sched))
    t = 3.0
    p_s = np.array([0.06, 0.0, 0.0])
    v_s = np.array([0.02, 0.0, 0.0])
    r = cm.compute(t, PRESS, p_s + np.array([0, 0, -0.001]), v_s, ZERO3)
    assert r.force_normal == pytest.approx(10.0, rel=1e-9)
    np.testing.assert_allclose(r.force_friction_world, 0.0, atol=1e-12)
    r = cm.compute(
        t, PRESS, p_s + np.array([0, 0, -0.001]), ZERO3, ZERO3
    )  # tool at rest: surface drags it
    assert r.force_friction_world[0] > 0.99 * 0.5 * r.force_normal


def test_spinning_tool_gets_a_friction_torque_against_the_spin():
    cm = model(SurfaceSpec(mu=0.4))
    r = cm.compute(0.0, PRESS, np.array([0, 0, -0.001]), ZERO3, np.array([0.0, 0.0, 2.0]))
    assert r.torque_world[2] < 0.0
    assert np.linalg.norm(r.force_world[:2]) < 1e-12  # symmetric grid: forces cancel


def test_damping_never_pulls():
    k_e, d_e = 1.0e4, 1.0e3
    cm = model(SurfaceSpec(stiffness=k_e, damping=d_e, mu=0.0))
    p = np.array([0.0, 0.0, -1e-4])  # 0.1 mm deep
    withdrawing = cm.compute(0.0, PRESS, p, np.array([0.0, 0.0, 1.0]), ZERO3)  # K d - D v < 0
    assert withdrawing.force_normal == 0.0
    assert np.all(withdrawing.point_forces_world[:, 2] >= 0.0)
    approaching = cm.compute(0.0, PRESS, p, np.array([0.0, 0.0, -0.01]), ZERO3)
    assert approaching.force_normal == pytest.approx(k_e * 1e-4 + d_e * 0.01, rel=1e-9)
    gap = cm.compute(0.0, PRESS, np.array([0.0, 0.0, 1e-4]), np.array([0, 0, -1.0]), ZERO3)
    assert gap.force_normal == 0.0  # no force before contact, however fast the approach


# --------------------------------------------------------------------------------------------------
# Defects
# --------------------------------------------------------------------------------------------------


def _defect(kind, amount, **kw):
    key = "depth" if kind == "depression" else "height"
    base = dict(kind=kind, center=(0.1, 0.0), length=0.2, width=0.12, flank=0.02)
    base.update(kw)
    return DefectSpec(**base, **{key: amount})


@pytest.mark.parametrize(("kind", "sign"), [("depression", -1.0), ("bump", 1.0)])
def test_defect_under_a_tool_held_at_fixed_height_changes_the_force_by_k_h(kind, sign):
    k_e, d, h = 1.0e4, 0.002, 0.001  # Gierlak: a 1 mm deep depression
    cm = model(SurfaceSpec(stiffness=k_e, mu=0.0, defects=[_defect(kind, h)]))
    p = np.array([0.1, 0.0, -d])  # the whole face over the flat part of the defect
    r = cm.compute(0.0, PRESS, p, ZERO3, ZERO3)
    assert r.force_normal == pytest.approx(k_e * (d + sign * h), rel=1e-9)
    np.testing.assert_allclose(r.penetration, d + sign * h, rtol=1e-12)
    flat = model(SurfaceSpec(stiffness=k_e, mu=0.0)).compute(0.0, PRESS, p, ZERO3, ZERO3)
    assert r.force_normal - flat.force_normal == pytest.approx(sign * k_e * h, rel=1e-9)


def test_defect_profile_is_c1_with_the_analytic_gradient():
    surf = Surface(SurfaceSpec(defects=[_defect("depression", 0.001, direction=0.4)]))
    rng = np.random.default_rng(3)
    xy = np.array([0.1, 0.0]) + rng.uniform(-0.13, 0.13, size=(400, 2))
    h, grad = surf.height_and_gradient(xy)
    assert h.min() >= -0.001 - 1e-15 and h.max() <= 1e-15
    assert surf.height_offset(np.array([0.1, 0.0])) == pytest.approx(-0.001)
    assert surf.height_offset(np.array([0.5, 0.5])) == 0.0
    step = 1e-7
    for axis in range(2):
        e = np.zeros(2)
        e[axis] = step
        fd = (surf.height_offset(xy + e) - surf.height_offset(xy - e)) / (2 * step)
        np.testing.assert_allclose(grad[:, axis], fd, atol=1e-7)
    # C1: height and slope are continuous across both flank edges (u = 0.08 m and u = 0.1 m)
    for u in (0.08, 0.1):
        edge = np.array([0.1 + u * math.cos(0.4), u * math.sin(0.4)])
        pts = edge + np.array([[-1e-9, 0.0], [1e-9, 0.0]])
        h, g = surf.height_and_gradient(pts)
        assert abs(h[0] - h[1]) < 1e-12
        assert np.linalg.norm(g[0] - g[1]) < 1e-5


def test_contact_is_conservative_across_a_defect_flank():
    """Without damping and friction the force on the tool is -grad of the elastic energy."""
    cm = model(SurfaceSpec(stiffness=1.0e4, mu=0.0, defects=[_defect("bump", 0.002)]))
    R = PRESS @ rot_x(0.02) @ rot_y(-0.01)
    p0 = np.array([0.02, 0.01, -0.002])  # the face straddles the bump's flank
    r = cm.compute(0.0, R, p0, ZERO3, ZERO3)
    assert abs(r.force_world[0]) > 1e-3  # the slope pushes sideways
    step = 1e-7
    for axis in range(3):
        e = np.zeros(3)
        e[axis] = step
        e_plus = cm.compute(0.0, R, p0 + e, ZERO3, ZERO3).elastic_energy
        e_minus = cm.compute(0.0, R, p0 - e, ZERO3, ZERO3).elastic_energy
        grad = (e_plus - e_minus) / (2 * step)
        assert r.force_world[axis] == pytest.approx(-grad, rel=1e-5, abs=1e-6)


# --------------------------------------------------------------------------------------------------
# Obstacles
# --------------------------------------------------------------------------------------------------


def _obstacle_right_of_tool(overlap, height=0.01, **kw):
    # A 0.1 x 0.1 m box whose -x face lies `overlap` inside the tool's +x edge.
    center = (A_X / 2 - overlap + 0.05, 0.0)
    return ObstacleSpec(center=center, size=(0.1, 0.1), height=height, stiffness=2.0e4, **kw)


@pytest.mark.parametrize("height", [0.01, 0.1])  # [m] (tall: no side point can be above the top)
def test_obstacle_pushes_the_tool_away_in_world_and_tool_frames(height):
    overlap = 0.001
    cm = model(obstacles=[_obstacle_right_of_tool(overlap, height)])
    p = np.array([0.0, 0.0, -0.001])
    r = cm.compute(0.0, PRESS, p, ZERO3, ZERO3)
    assert r.obstacle_touched == (True,)
    # A full edge flush against the face: weights sum to 1, force = stiffness * depth, along -X.
    np.testing.assert_allclose(r.force_obstacle_world, [-2.0e4 * overlap, 0.0, 0.0], atol=1e-9)
    assert r.force_world[0] == pytest.approx(-2.0e4 * overlap, rel=1e-9)
    assert r.force_tool[0] < 0.0  # tool X = world X: pointing away from the obstacle
    np.testing.assert_allclose(
        r.force_obstacle_tool, r.force_tool - [0, 0, r.force_tool[2]], atol=1e-12
    )
    assert r.elastic_energy == pytest.approx(0.5 * 1e4 * 0.001**2 + 0.5 * 2e4 * overlap**2)
    # the push acts at mid-thickness, 5 mm behind the face: tau = r x F about tool Y
    assert r.torque_tool[1] == pytest.approx(0.005 * 2.0e4 * overlap, rel=1e-9)
    assert np.abs(r.side_forces_world).sum() > 0


@pytest.mark.parametrize("yaw", [0.0, 0.8, -2.0])  # [rad] of the tool about the surface normal
@pytest.mark.parametrize("box_yaw", [0.0, 0.4])  # [rad]
def test_obstacle_force_points_away_from_the_obstacle_in_the_tool_frame(yaw, box_yaw):
    c = np.array([0.07, 0.03])
    obs = ObstacleSpec(center=tuple(c), size=(0.08, 0.06), height=0.02, yaw=box_yaw)
    cm = model(obstacles=[obs])
    # Tool centre 1.5 mm inside the -x face of the box, measured along the box axes.
    u = np.array([math.cos(box_yaw), math.sin(box_yaw)])
    reach = 0.5 * A_X * max(abs(math.cos(yaw - box_yaw)) + abs(math.sin(yaw - box_yaw)), 1e-9)
    centre = c - (0.04 + reach - 0.0015) * u
    R = rot_z(yaw) @ PRESS
    p = np.array([centre[0], centre[1], -0.001])
    r = cm.compute(0.0, R, p, ZERO3, ZERO3)
    assert r.obstacle_touched == (True,)
    away_world = np.append(-u, 0.0)
    f_w = r.force_obstacle_world
    assert np.dot(f_w, away_world) / np.linalg.norm(f_w) == pytest.approx(1.0, abs=1e-12)
    f_tool = r.force_obstacle_tool
    assert np.dot(f_tool, R.T @ away_world) > 0.99 * np.linalg.norm(f_tool)
    assert abs(f_tool[2]) < 1e-12  # lateral: in the tool's X-Y plane when the tool is upright


def test_obstacle_timing_and_height():
    obs = _obstacle_right_of_tool(0.001, appear_at=1.0, disappear_at=2.0)
    cm = model(obstacles=[obs])
    p = np.array([0.0, 0.0, -0.001])
    assert cm.compute(0.5, PRESS, p, ZERO3, ZERO3).obstacle_touched == (False,)
    assert cm.compute(1.5, PRESS, p, ZERO3, ZERO3).obstacle_touched == (True,)
    assert cm.compute(2.0, PRESS, p, ZERO3, ZERO3).obstacle_touched == (False,)
    above = np.array([0.0, 0.0, 0.006])  # side points at z = 11 mm > the 10 mm top
    r = cm.compute(1.5, PRESS, above, ZERO3, ZERO3)
    assert r.obstacle_touched == (False,) and np.all(r.force_obstacle_world == 0.0)


def test_moving_obstacle_follows_its_schedule_and_damps_the_approach():
    sched = [{"t": 0.0, "value": [0.2, 0.0]}, {"t": 1.0, "value": [0.07, 0.0]}]
    obs = ObstacleSpec(center=(0.0, 0.0), size=(0.1, 0.1), height=0.01, position_schedule=sched,
                       stiffness=2.0e4, damping=100.0)  # fmt: skip
    cm = model(obstacles=[obs])
    p = np.array([0.0, 0.0, -0.001])
    assert cm.compute(0.0, PRESS, p, ZERO3, ZERO3).obstacle_touched == (False,)
    # centre x(t) = 0.2 - 0.13 t: its -x face is 1 mm inside the tool's +x edge when
    # x(t) - 0.05 = A_X / 2 - 0.001, approaching at 0.13 m/s (depth rate +0.13 m/s)
    t = (0.2 - (A_X / 2 + 0.05 - 0.001)) / 0.13
    r = cm.compute(t, PRESS, p, ZERO3, ZERO3)
    assert r.force_obstacle_world[0] == pytest.approx(-(2.0e4 * 0.001 + 100.0 * 0.13), rel=1e-9)


# --------------------------------------------------------------------------------------------------
# Moving surface, stiffness schedule, soft region, ball tool
# --------------------------------------------------------------------------------------------------


def test_surface_moving_up_into_a_fixed_tool_increases_penetration():
    k_e, d_e, d0, rise, t_end = 1.0e4, 20.0, 0.001, 0.003, 2.0
    sched = [{"t": 0.0, "value": [0.0, 0.0, 0.0]}, {"t": t_end, "value": [0.0, 0.0, rise]}]
    cm = model(SurfaceSpec(stiffness=k_e, damping=d_e, mu=0.0, translation_schedule=sched))
    p = np.array([0.0, 0.0, -d0])
    for t in (0.0, 0.5, 1.3):
        r = cm.compute(t, PRESS, p, ZERO3, ZERO3)
        pen = d0 + rise * t / t_end
        np.testing.assert_allclose(r.penetration, pen, rtol=1e-12)
        # the surface approaches the tool at rise / t_end: damping adds D * rate
        assert r.force_normal == pytest.approx(k_e * pen + d_e * rise / t_end, rel=1e-9)
    r = cm.compute(5.0, PRESS, p, ZERO3, ZERO3)  # after the last key: held, at rest
    assert r.force_normal == pytest.approx(k_e * (d0 + rise), rel=1e-9)
    surf = cm.surface
    np.testing.assert_allclose(surf.pose(1.0)[1], [0, 0, rise / 2])
    np.testing.assert_allclose(surf.velocity_at(np.array([1.0, 2.0, 0.0]), 1.0), [0, 0, 1.5e-3])


def test_tilting_surface_schedule_gives_the_tilt_torque_and_rotation_velocity():
    k_e, d, theta = 1.0e4, 0.002, 0.01
    sched = [{"t": 0.0, "value": [0.0, 0.0, 0.0]}, {"t": 1.0, "value": [theta, 0.0, 0.0]}]
    cm = model(SurfaceSpec(stiffness=k_e, mu=0.0, tilt_schedule=sched))
    r = cm.compute(1.0, PRESS, np.array([0.0, 0.0, -d]), ZERO3, ZERO3)
    # surface rolled by +theta about world X = tool tilted by -theta relative to it: torque about
    # tool X is +K_e sin cos b^2/12 (restoring towards the new surface orientation)
    exact = k_e * math.sin(theta) * math.cos(theta) * B_Y**2 / 12.0
    assert r.torque_tool[0] == pytest.approx(exact, rel=1e-9)
    np.testing.assert_allclose(cm.surface.state(0.5)[3], [theta, 0.0, 0.0], rtol=1e-12)


def test_soft_region_and_stiffness_schedule():
    region = {"x_range": (0.1, 0.3), "y_range": (-0.1, 0.1), "stiffness": 2.0e3}
    sched = [{"t": 0.0, "value": 1.0e4}, {"t": 10.0, "value": 3.0e4}]
    cm = model(SurfaceSpec(stiffness_schedule=sched, regions=[region], mu=0.0))
    d = 0.002
    inside = cm.compute(5.0, PRESS, np.array([0.2, 0.0, -d]), ZERO3, ZERO3)
    assert inside.force_normal == pytest.approx(2.0e3 * d, rel=1e-9)
    outside = cm.compute(5.0, PRESS, np.array([-0.2, 0.0, -d]), ZERO3, ZERO3)
    assert outside.force_normal == pytest.approx(2.0e4 * d, rel=1e-9)
    surf = cm.surface
    np.testing.assert_allclose(surf.stiffness_at(np.array([[0.2, 0.0], [0.0, 0.0]]), 5.0),
                               [2.0e3, 2.0e4])  # fmt: skip
    assert surf.stiffness_at(np.array([0.0, 0.0]), 20.0) == 3.0e4


def test_ball_tool_touches_with_its_lowest_point():
    k_e, r_ball, d = 1.0e4, 0.01, 0.0007
    cm = ContactModel(SurfaceSpec(stiffness=k_e, mu=0.2), ToolShapeSpec(kind="ball", radius=r_ball))
    R = PRESS @ rot_x(0.3) @ rot_y(-0.2)  # the ball's orientation does not matter
    centre = np.array([0.0, 0.0, r_ball - d])
    p_tool = centre - R @ np.array([0.0, 0.0, -r_ball])  # ball centre at (0, 0, -r) in the tool
    r = cm.compute(0.0, R, p_tool, ZERO3, ZERO3)
    assert r.force_normal == pytest.approx(k_e * d, rel=1e-9)
    np.testing.assert_allclose(r.points_in_world, [[0.0, 0.0, -d]], atol=1e-15)
    # the normal force passes through the centre: no torque about it
    w_centre = wrench_transform(R, -R @ cm.tool.ball_center_in_tool, r.wrench_tool)
    np.testing.assert_allclose(w_centre[3:], 0.0, atol=1e-12)


# --------------------------------------------------------------------------------------------------
# Specs and schedules
# --------------------------------------------------------------------------------------------------


def test_bad_specs_raise_with_a_clear_message():
    with pytest.raises(ValidationError, match="a flat tool needs `size_x` and `size_y`"):
        ToolShapeSpec(kind="flat", size_x=0.04)
    with pytest.raises(ValidationError, match="a ball tool needs `radius`"):
        ToolShapeSpec(kind="ball")
    with pytest.raises(ValidationError, match="2\\*flank must be <= min"):
        _defect("bump", 0.001, flank=0.07)
    with pytest.raises(ValidationError, match="a depression needs `depth`"):
        DefectSpec(kind="depression", center=(0, 0), length=0.1, width=0.1, height=0.001,
                   flank=0.01)  # fmt: skip
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        SurfaceSpec(stifness=1e4)
    with pytest.raises(ValidationError, match="greater than 0"):
        SurfaceSpec(stiffness=-1.0)
    with pytest.raises(ValidationError, match="tilt_schedule must hold vectors of length 3"):
        SurfaceSpec(tilt_schedule=[{"t": 0.0, "value": 0.1}])
    with pytest.raises(ValidationError, match=r"appear_at .* must be before disappear_at"):
        ObstacleSpec(center=(0, 0), size=(0.1, 0.1), height=0.01, appear_at=2.0, disappear_at=1.0)
    with pytest.raises(ValidationError, match="x_range must be \\[min, max\\]"):
        SurfaceSpec(regions=[{"x_range": (0.3, 0.1), "y_range": (0, 1), "stiffness": 1e3}])


def test_schedule_interpolates_and_holds():
    s = Schedule.from_spec([{"t": 1.0, "value": [0.0, 2.0]}, {"t": 3.0, "value": [4.0, 2.0]}])
    np.testing.assert_allclose(s.value(0.0), [0.0, 2.0])
    np.testing.assert_allclose(s.value(2.0), [2.0, 2.0])
    np.testing.assert_allclose(s.value(9.0), [4.0, 2.0])
    np.testing.assert_allclose(s.rate(0.5), [0.0, 0.0])
    np.testing.assert_allclose(s.rate(1.0), [2.0, 0.0])  # right-sided at a key
    np.testing.assert_allclose(s.rate(3.0), [0.0, 0.0])
    value, rate = s.value_and_rate(2.5)
    np.testing.assert_allclose(value, [3.0, 2.0])
    np.testing.assert_allclose(rate, [2.0, 0.0])
    scalar = Schedule.constant(5.0)
    assert scalar.value(-1.0) == 5.0 and scalar.rate(3.0) == 0.0 and scalar.is_constant


def test_schedule_spec_validation():
    with pytest.raises(ValidationError, match=r"strictly increasing: key 1 has t=1\.0 s"):
        ScheduleSpec.model_validate([{"t": 1.0, "value": 0.0}, {"t": 1.0, "value": 1.0}])
    with pytest.raises(ValidationError, match="key 0 is a vector of length 2, key 1 is a scalar"):
        ScheduleSpec.model_validate([{"t": 0.0, "value": [0.0, 1.0]}, {"t": 1.0, "value": 1.0}])
    with pytest.raises(ValidationError, match="at least one key"):
        ScheduleSpec.model_validate([])
