"""The compiled contact law against the law written out plainly, its conservation, and the
compiled functions called directly against small dense computations and with wrong arguments.

The reference below evaluates the law of :mod:`wbc.sim.contact` from its statement, in world
coordinates and with fresh numpy arrays (no shared code with :mod:`wbc.sim.contact_kernel`
beyond the schedules, the surface pose and the tool's point layout): point velocities relative to
the surface material, the defect profile and its gradient, stiffness regions, penalty normal force
with damping, regularised Coulomb friction, obstacle side forces, the wrench about the tool origin.

Tolerance: both sides compute each quantity with O(10) rounded operations per point and sum at
most 40 points, in different orders; the difference is bounded by about ``60 eps`` times the sum
of the magnitudes of the terms (``eps = 2.2e-16``): ~1.3e-14. The tests allow ``1e-12`` of that
scale (a margin of ~80), never of the (possibly cancelling) result itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import CONTACT_OBSTACLES as OBSTACLES

from wbc.model.rpy import rotation_from_urdf_rpy
from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec
from wbc.sim.contact import ContactModel
from wbc.sim.contact_kernel import (
    contact_step,
    defects_height_and_gradient,
    pack_defects,
    pack_regions,
    regions_stiffness,
)
from wbc.sim.obstacle import Obstacle, ObstacleSpec
from wbc.sim.sheet import sheet_deflection, sheet_spring
from wbc.sim.surface import DefectSpec, StiffnessRegionSpec, Surface, SurfaceSpec

RTOL = 1e-12  # of the sum of the terms' magnitudes (module docstring)

DEFECTS = [
    DefectSpec(
        kind="depression",
        center=(0.02, 0.0),
        length=0.1,
        width=0.06,
        flank=0.02,
        depth=0.002,
        direction=0.3,
    ),
    DefectSpec(
        kind="bump", center=(-0.03, 0.03), length=0.08, width=0.05, flank=0.015, height=0.0015
    ),
    DefectSpec(
        kind="tilt",
        center=(0.0, -0.03),
        length=0.1,
        width=0.08,
        flank=0.02,
        slope=0.05,
        direction=-0.6,
    ),
]
MOVING = {
    "translation_schedule": [{"t": 0, "value": [0, 0, 0]}, {"t": 1.5, "value": [0.01, 0, 0.003]}],
    "tilt_schedule": [{"t": 0, "value": [0, 0, 0]}, {"t": 1.5, "value": [0.05, -0.03, 0.1]}],
}
REGIONS = [
    {"x_range": (-0.01, 0.03), "y_range": (-0.02, 0.02), "stiffness": 3e3},
    {"x_range": (0.0, 0.05), "y_range": (-0.05, 0.0), "stiffness": 5e4},  # overlaps: this wins
]
SURFACES = {
    "plain": {"stiffness": 1e4, "mu": 0.3},
    "damped": {"stiffness": 2e4, "damping": 20.0, "mu": 0.02},
    "rotated": {
        "damping": 5.0,
        "mu": 0.1,
        "position": (0.01, -0.02, 0.03),
        "rpy": (0.1, -0.2, 0.7),
    },
    "moving": {"damping": 5.0, "mu": 0.1, **MOVING},
    "defects": {"damping": 10.0, "mu": 0.2, "defects": DEFECTS},
    "regions": {
        "mu": 0.1,
        "regions": REGIONS,
        "stiffness_schedule": [{"t": 0, "value": 1e4}, {"t": 1, "value": 2e4}],
    },
    "everything": {"damping": 10.0, "mu": 0.2, "defects": DEFECTS, "regions": REGIONS, **MOVING},
}
TOOLS = {
    "flat": ToolShapeSpec(kind="flat", size_x=0.04, size_y=0.03),
    "ball": ToolShapeSpec(kind="ball", radius=0.01),
}


# --------------------------------------------------------------------------------------------------
# The law, plainly
# --------------------------------------------------------------------------------------------------


def _window(x, half, flank):
    phi = np.clip(np.pi * (np.abs(x) - (half - flank)) / flank, 0.0, np.pi)
    return 0.5 * (1.0 + np.cos(phi)), -0.5 * np.pi / flank * np.sin(phi) * np.sign(x)


def _profile(defects, xy):
    """Height [m], gradient [-] and the sum of the height terms' magnitudes [m]."""
    h, grad, mag = np.zeros(len(xy)), np.zeros((len(xy), 2)), np.zeros(len(xy))
    for df in defects:
        c, s = np.cos(df.direction), np.sin(df.direction)
        d = xy - df.center
        u, w = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c
        su, dsu = _window(u, df.length / 2, df.flank)
        sw, dsw = _window(w, df.width / 2, df.flank)
        if df.kind == "tilt":
            g = df.slope
            term, gu, gw = g * u * su * sw, g * (su + u * dsu) * sw, g * u * su * dsw
        else:
            a = df.amplitude
            term, gu, gw = a * su * sw, a * dsu * sw, a * su * dsw
        h += term
        mag += np.abs(term)
        grad += np.column_stack([c * gu - s * gw, s * gu + c * gw])
    return h, grad, mag


def _stiffness(spec, surface, xy, t):
    k = np.full(len(xy), surface.base_stiffness(t))
    for r in spec.regions:
        (x0, x1), (y0, y1) = r.x_range, r.y_range
        inside = (xy[:, 0] >= x0) & (xy[:, 0] < x1) & (xy[:, 1] >= y0) & (xy[:, 1] < y1)
        k[inside] = r.stiffness
    return k


def reference(spec, tool_spec, obstacle_specs, t, R, p, v, w):
    """The law of :mod:`wbc.sim.contact` at one instant; arrays and scales for the comparison."""
    surface, tool = Surface(spec), ToolGeometry(tool_spec)
    R_sw, p_sw, v_sw, w_sw = surface.state(t)
    n = tool.n_face
    P = np.vstack([tool.face_points_for(R_sw.T @ R), tool.side_points_in_tool])  # tool frame
    r = P @ R.T  # from the tool origin, world
    x_world = p + r
    v_rel = v + np.cross(w, r) - (v_sw + np.cross(w_sw, x_world - p_sw))  # w.r.t. the material
    X, V = (x_world - p_sw) @ R_sw, v_rel @ R_sw  # surface frame
    F = np.zeros((len(P), 3))  # on the tool, surface axes
    # face: normal force along (-h_x, -h_y, 1), damping on the penetration rate, friction
    h, grad, _ = _profile(spec.defects, X[:n, :2])
    pen = h - X[:n, 2]
    kw = _stiffness(spec, surface, X[:n, :2], t) * tool.face_weights
    rate = np.einsum("ij,ij->i", grad, V[:n, :2]) - V[:n, 2]
    fn = np.where(pen > 0, np.maximum(kw * pen + spec.damping * tool.face_weights * rate, 0), 0)
    vt = V[:n, :2]
    friction = (
        -spec.mu
        * fn[:, None]
        * vt
        / np.sqrt((vt**2).sum(1) + spec.friction_velocity_eps**2)[:, None]
    )
    F[:n, :2] = friction - fn[:, None] * grad
    F[:n, 2] = fn
    energy = 0.5 * float(np.sum(kw * np.maximum(pen, 0) ** 2))
    # obstacles: the nearest side face pushes the side points inside the box out
    touched = []
    ws = tool.side_weights
    for o_spec in obstacle_specs:
        obs = Obstacle(o_spec)
        xs, vs = X[n:], V[n:]
        if not obs.active(t):
            touched.append(False)
            continue
        c, s = np.cos(o_spec.yaw), np.sin(o_spec.yaw)
        d = xs[:, :2] - obs.center(t)
        u, wl = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c
        du, dw = o_spec.size[0] / 2 - np.abs(u), o_spec.size[1] / 2 - np.abs(wl)
        depth = np.minimum(du, dw)
        inside = (depth > 0) & (xs[:, 2] < o_spec.height)
        touched.append(bool(inside.any()))
        e = np.where(inside, depth, 0.0)
        n_local = np.column_stack([np.sign(u) * (du < dw), np.sign(wl) * (dw < du)])
        normal = np.column_stack([c * n_local[:, 0] - s * n_local[:, 1],
                                  s * n_local[:, 0] + c * n_local[:, 1]])  # fmt: skip
        e_rate = -np.einsum("ij,ij->i", normal, vs[:, :2] - obs.center_rate(t))
        f = np.where(
            inside, np.maximum(o_spec.stiffness * ws * e + o_spec.damping * ws * e_rate, 0), 0
        )
        F[n:, :2] += normal * f[:, None]
        energy += 0.5 * float(np.sum(o_spec.stiffness * ws * e * e))
    F_world = F @ R_sw.T
    force, torque = F_world.sum(0), np.cross(r, F_world).sum(0)
    norm_P = np.linalg.norm(P, axis=1)
    mag_F = np.abs(F_world).sum(1)
    return {
        "wrench_world": np.concatenate([force, torque]),
        "wrench_tool": np.concatenate([R.T @ force, R.T @ torque]),
        "force_normal": float(fn.sum()),
        "penetration": pen,
        "elastic_energy": energy,
        "touched": tuple(touched),
        "point_forces_world": F_world[:n],
        "side_forces_world": F_world[n:],
        "points_in_world": x_world[:n],
        "force_friction_world": np.column_stack([friction, np.zeros(n)]).sum(0) @ R_sw.T,
        "force_obstacle_world": F_world[n:].sum(0),
        # scales: sums of the terms' magnitudes
        "scale_force": float(mag_F.sum()),
        "scale_torque": float((norm_P * mag_F).sum()),
        "scale_point_force": mag_F,
        "scale_length": float(np.abs(p).sum() + np.abs(p_sw).sum() + norm_P.max()),
        "scale_energy": energy,
    }


def _pose_on(surface: Surface, rng: np.random.Generator):
    """A random time and tool pose and twist near the surface (face down), in world."""
    t = float(rng.uniform(0.0, 1.2))
    R_sw, p_sw, _, _ = surface.state(t)
    rpy = rng.normal(0.0, 0.1, 3)
    rpy[0] += np.pi
    z = rng.uniform(-0.003, 0.006)
    p_local = np.array([*rng.uniform(-0.08, 0.08, 2), z])
    R = R_sw @ rotation_from_urdf_rpy(rpy)
    return t, R, p_sw + R_sw @ p_local, rng.normal(0, 0.1, 3), rng.normal(0, 0.5, 3)


def _close(a, b, scale):
    a, b = np.asarray(a, float), np.asarray(b, float)
    bound = np.broadcast_to(RTOL * np.asarray(scale, float) + 1e-300, a.shape)
    np.testing.assert_array_less(np.abs(a - b), bound)


@pytest.mark.parametrize("surface_name", list(SURFACES))
@pytest.mark.parametrize("tool_name", list(TOOLS))
def test_the_kernel_is_the_law_written_out(surface_name, tool_name):
    spec = SurfaceSpec(**SURFACES[surface_name])
    tool = TOOLS[tool_name]
    cm = ContactModel(spec, tool, OBSTACLES)
    rng = np.random.default_rng(7)
    seen = {"contact": 0, "touched": 0, "partial": 0, "far": 0}
    for _ in range(150):
        t, R, p, v, w = _pose_on(cm.surface, rng)
        res = cm.compute(t, R, p, v, w)
        ref = reference(spec, tool, OBSTACLES, t, R, p, v, w)
        sf, st = ref["scale_force"], ref["scale_torque"]
        _close(res.wrench_world, ref["wrench_world"], [sf] * 3 + [st] * 3)
        _close(res.wrench_tool, ref["wrench_tool"], [sf] * 3 + [st] * 3)
        _close(res.force_normal, ref["force_normal"], sf)
        _close(res.penetration, ref["penetration"], ref["scale_length"])
        _close(res.points_in_world, ref["points_in_world"], ref["scale_length"])
        _close(res.elastic_energy, ref["elastic_energy"], ref["scale_energy"])
        ps = ref["scale_point_force"][:, None]
        _close(res.point_forces_world, ref["point_forces_world"], ps[: cm.tool.n_face])
        _close(res.side_forces_world, ref["side_forces_world"], ps[cm.tool.n_face :])
        _close(res.force_friction_world, ref["force_friction_world"], sf)
        _close(res.force_obstacle_world, ref["force_obstacle_world"], sf)
        _close(res.force_obstacle_tool, R.T @ ref["force_obstacle_world"], sf)
        assert res.obstacle_touched == ref["touched"]
        assert res.in_contact == bool(np.any(ref["penetration"] > 0))
        seen["contact"] += res.in_contact
        seen["partial"] += res.in_contact and not np.all(res.penetration > 0)
        seen["touched"] += any(res.obstacle_touched)
        seen["far"] += not any(res.obstacle_touched)
    if tool_name == "ball":  # one face point: in contact or not
        del seen["partial"]
    assert min(seen.values()) >= 10, seen  # every branch is exercised


def test_the_defect_profile_is_the_law_written_out():
    surface = Surface(SurfaceSpec(defects=DEFECTS))
    xy = np.random.default_rng(6).uniform(-0.1, 0.1, (2000, 6))  # extra columns are ignored
    h, grad = surface.height_and_gradient(xy)
    h_ref, grad_ref, mag = _profile(DEFECTS, xy[:, :2])
    _close(h, h_ref, mag)
    # the gradient's terms are at most |A| pi / f or |g| (1 + pi |u| / f) per defect: ~0.4
    _close(grad, grad_ref, 1.0)
    assert np.count_nonzero(grad) > 1000
    assert np.array_equal(surface.height_and_gradient(xy[:, :2].copy())[0], h)


# --------------------------------------------------------------------------------------------------
# Conservation
# --------------------------------------------------------------------------------------------------


def _rotated(R, axis, angle):
    k = np.zeros(3)
    k[axis] = angle
    c, s, th = np.cos(angle), np.sin(angle), angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]) / th
    return (np.eye(3) + s * K + (1 - c) * K @ K) @ R


TALL = [  # walls taller than the tool's side points: no point crosses a top
    ObstacleSpec(center=(0.05, 0.0), size=(0.05, 0.08), height=0.05, yaw=0.4),
    ObstacleSpec(center=(-0.045, 0.01), size=(0.04, 0.05), height=0.05, yaw=-0.2, stiffness=8e3),
]


@pytest.mark.parametrize(
    "tool, defects",
    [(TOOLS["flat"], DEFECTS), (TOOLS["flat"], []), (TOOLS["ball"], [])],
    ids=["flat-defects", "flat", "ball"],
)
def test_without_damping_and_friction_the_wrench_is_minus_the_energy_gradient(tool, defects):
    """Central differences of the elastic energy over the tool's pose, translation and rotation.

    The energy is piecewise quadratic and smooth inside each piece (C1 where a point meets the
    surface, kinked where the nearest obstacle face changes), so poses with a point within 10 um of
    such a place are skipped. Error of a central difference with step h = 1e-7 m (rad): rounding
    eps E / h ~ 1e-10 N and truncation h^2 E''' / 6 ~ 1e-9 N for the defect curvatures here; the
    test allows 1e-6 N (N m).
    """
    spec = SurfaceSpec(stiffness=1e4, mu=0.0, damping=0.0, defects=defects)
    cm = ContactModel(spec, tool, TALL)
    rng = np.random.default_rng(9)
    step, checked = 1e-7, 0
    zero = np.zeros(3)
    for _ in range(80):
        t, R, p, _, _ = _pose_on(cm.surface, rng)
        res = cm.compute(t, R, p, zero, zero)
        if not (res.in_contact or any(res.obstacle_touched)):
            continue
        if np.min(np.abs(res.penetration)) < 1e-5 or _near_a_kink(cm, res, t):
            continue
        grad = np.empty(6)
        for k in range(3):
            e = np.zeros(3)
            e[k] = step
            up = cm.compute(t, R, p + e, zero, zero).elastic_energy
            down = cm.compute(t, R, p - e, zero, zero).elastic_energy
            grad[k] = (up - down) / (2 * step)
            up = cm.compute(t, _rotated(R, k, step), p, zero, zero).elastic_energy
            down = cm.compute(t, _rotated(R, k, -step), p, zero, zero).elastic_energy
            grad[3 + k] = (up - down) / (2 * step)
        np.testing.assert_allclose(res.wrench_world, -grad, rtol=0, atol=1e-6)
        checked += 1
    assert checked >= 20


def _near_a_kink(cm, res, t):
    """A side point within 10 um of a box's face or of the diagonal where its nearest face flips."""
    pts = res.side_points_in_world
    R_sw, p_sw, _, _ = cm.surface.state(t)
    xy = ((pts - p_sw) @ R_sw)[:, :2]
    for obs in cm.obstacles:
        c, s = obs.cos_yaw, obs.sin_yaw
        d = xy - obs.center(t)
        du = obs.half_size[0] - np.abs(d[:, 0] * c + d[:, 1] * s)
        dw = obs.half_size[1] - np.abs(-d[:, 0] * s + d[:, 1] * c)
        inside = np.minimum(du, dw) > -1e-5
        if np.any(np.abs(np.minimum(du, dw)) < 1e-5) or np.any(inside & (np.abs(du - dw) < 1e-5)):
            return True
    return False


# --------------------------------------------------------------------------------------------------
# The compiled law called directly, against small dense computations
# --------------------------------------------------------------------------------------------------

FACE_DOWN = np.diag([1.0, -1.0, -1.0])  # tool Z (out of the face) along -Z of the surface
NO_DEFECTS, NO_REGIONS, NO_OBSTACLES = np.zeros((0, 9)), np.zeros((0, 5)), np.zeros((0, 13))


def _step(points, weights, n_face, *, R=FACE_DOWN, p=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0),
          w=(0.0, 0.0, 0.0), k=1e4, k_sheet=0.0, damping=0.0, mu=0.0, v_eps=1e-3,
          defects=NO_DEFECTS, regions=NO_REGIONS, obstacles=NO_OBSTACLES, ball=None):  # fmt: skip
    """One call of the compiled law, the surface frame the world; its outputs and totals."""
    points = np.ascontiguousarray(points, dtype=float)
    n_all = points.shape[0]
    side = points[n_face:]
    vec = [np.ascontiguousarray(x, dtype=float) for x in (R, p, v, w)]
    out = {
        "X": np.full((n_all, 6), np.nan),
        "F": np.full((n_all, 3), np.nan),
        "pen": np.full(n_face, np.nan),
        "coef": np.full(n_face, np.nan),
        "wrench_tool": np.full(6, np.nan),
        "wrench_world": np.full(6, np.nan),
        "touched": np.zeros(len(obstacles), dtype=bool),
    }
    totals = contact_step(
        *vec, np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3),
        points, np.ascontiguousarray(weights, dtype=float), n_face,
        np.zeros(3) if ball is None else np.array(ball[0], dtype=float),
        0.0 if ball is None else float(ball[1]),
        k, k_sheet, damping, mu, v_eps, defects, regions, np.ascontiguousarray(obstacles),
        float(np.max(np.linalg.norm(side, axis=1))) if len(side) else 0.0,
        *out.values(),
    )  # fmt: skip
    return out, totals


def test_one_flat_point_presses_with_k_pen_plus_d_rate_and_never_pulls():
    # the tool origin 2 mm below the surface, sinking at 5 mm/s: delta = 2 mm, delta_dot = 5 mm/s
    out, (energy, fn, n_touched) = _step([[0.0, 0.0, 0.0]], [0.5], 1, p=(0, 0, -2e-3),
                                         v=(0, 0, -5e-3), k=1e4, damping=40.0)  # fmt: skip
    k_w, d_w = 1e4 * 0.5, 40.0 * 0.5
    assert out["pen"][0] == pytest.approx(2e-3, rel=1e-15)
    assert fn == pytest.approx(k_w * 2e-3 + d_w * 5e-3, rel=1e-15)
    np.testing.assert_allclose(out["F"][0], [0.0, 0.0, fn], rtol=1e-15, atol=0)
    assert energy == pytest.approx(0.5 * k_w * 2e-3**2, rel=1e-15)
    assert n_touched == 0
    # pulling out fast: the damping would pull, the force stays 0
    out, (_, fn, _) = _step([[0.0, 0.0, 0.0]], [0.5], 1, p=(0, 0, -2e-3), v=(0, 0, 1.0),
                            damping=40.0)  # fmt: skip
    assert fn == 0.0 and np.all(out["F"] == 0.0)
    # above the surface: no force, negative penetration
    out, (energy, fn, _) = _step([[0.0, 0.0, 0.0]], [0.5], 1, p=(0, 0, 1e-3), v=(0, 0, -1.0),
                                 damping=40.0)  # fmt: skip
    assert out["pen"][0] == pytest.approx(-1e-3, rel=1e-15)
    assert fn == 0.0 and energy == 0.0 and np.all(out["F"] == 0.0)


@pytest.mark.parametrize("speed", [1e-6, 1e-4, 1e-2, 1.0])
def test_friction_opposes_the_sliding_velocity_with_mu_fn_beyond_v_eps(speed):
    v_eps, mu = 1e-3, 0.3
    direction = np.array([np.cos(0.7), np.sin(0.7)])
    v = (*(speed * direction), 0.0)
    out, (_, fn, _) = _step([[0.0, 0.0, 0.0]], [1.0], 1, p=(0, 0, -1e-3), v=v, mu=mu, v_eps=v_eps)
    f_t = out["F"][0, :2]
    v_t = out["X"][0, 3:5]
    np.testing.assert_allclose(v_t, speed * direction, rtol=1e-15)
    expected = -mu * fn * v_t / np.sqrt(speed**2 + v_eps**2)  # the regularised law
    np.testing.assert_allclose(f_t, expected, rtol=1e-14)
    assert out["coef"][0] == pytest.approx(-mu * fn / np.sqrt(speed**2 + v_eps**2), rel=1e-15)
    assert f_t[0] * direction[1] - f_t[1] * direction[0] == pytest.approx(0.0, abs=1e-15 * fn)
    assert float(f_t @ direction) < 0.0
    if speed >= 10 * v_eps:  # Coulomb: mu f_n, to (v_eps / |v|)^2 / 2 relative
        assert np.linalg.norm(f_t) == pytest.approx(mu * fn, rel=0.5 * (v_eps / speed) ** 2 * 1.01)
    if speed <= 0.1 * v_eps:  # viscous near rest: slope mu f_n / v_eps
        assert np.linalg.norm(f_t) == pytest.approx(mu * fn * speed / v_eps, rel=0.01)


def _window_plain(x, half, flank):
    """The raised-cosine window and its slope, from its definition (one point)."""
    phi = min(max(np.pi * (abs(x) - (half - flank)) / flank, 0.0), np.pi)
    return 0.5 * (1.0 + np.cos(phi)), -0.5 * np.pi / flank * np.sin(phi) * np.sign(x)


@pytest.mark.parametrize("kind", ["depression", "tilt"])
def test_a_defect_height_is_the_raised_cosine_formula(kind):
    spec = DefectSpec(kind=kind, center=(0.01, -0.02), length=0.1, width=0.06, flank=0.02,
                      direction=0.5, **({"depth": 0.002} if kind == "depression" else
                                        {"slope": 0.05}))  # fmt: skip
    c, s = np.cos(0.5), np.sin(0.5)
    # (u, w) along and across: the centre, the plateau, the flanks' middles and ends, outside
    uw = np.array([(0.0, 0.0), (0.02, 0.005), (0.04, 0.0), (0.02, 0.02), (-0.045, -0.015),
                   (0.05, 0.0), (0.0, -0.03), (0.07, 0.04), (-0.035, 0.025)])  # fmt: skip
    xy = np.column_stack([0.01 + c * uw[:, 0] - s * uw[:, 1], -0.02 + s * uw[:, 0] + c * uw[:, 1]])
    h, grad = np.empty(len(xy)), np.empty((len(xy), 2))
    defects_height_and_gradient(np.ascontiguousarray(xy), pack_defects([spec]), h, grad)
    for (u, w_), h_i, g_i in zip(uw, h, grad, strict=True):
        su, dsu = _window_plain(u, 0.05, 0.02)
        sw, dsw = _window_plain(w_, 0.03, 0.02)
        if kind == "tilt":
            h_ref, gu, gw = 0.05 * u * su * sw, 0.05 * (su + u * dsu) * sw, 0.05 * u * su * dsw
        else:
            h_ref, gu, gw = -0.002 * su * sw, -0.002 * dsu * sw, -0.002 * su * dsw
        assert h_i == pytest.approx(h_ref, rel=1e-14, abs=1e-18)
        np.testing.assert_allclose(g_i, [c * gu - s * gw, s * gu + c * gw], rtol=1e-13, atol=1e-17)
    if kind == "depression":  # the plateau is the full depth, the flanks' middles half of it
        assert h[0] == h[1] == -0.002
        assert h[2] == pytest.approx(-0.001, rel=1e-14) and h[5] == 0.0 and h[7] == 0.0


def test_the_last_region_holding_a_point_sets_its_stiffness_half_open():
    regions = pack_regions(
        [
            StiffnessRegionSpec(x_range=(0.0, 0.1), y_range=(0.0, 0.1), stiffness=2e3),
            StiffnessRegionSpec(x_range=(0.05, 0.2), y_range=(0.0, 0.1), stiffness=3e3),
        ]
    )
    xy = np.array([[0.02, 0.02], [0.07, 0.02], [0.0, 0.0], [0.1, 0.05], [0.2, 0.05], [0.3, 0.0],
                   [0.02, 0.1], [-1e-12, 0.05]])  # fmt: skip
    k = np.empty(len(xy))
    regions_stiffness(xy, 1e4, regions, k)
    np.testing.assert_array_equal(k, [2e3, 3e3, 2e3, 3e3, 1e4, 1e4, 1e4, 1e4])


def test_a_side_point_in_a_box_is_pushed_out_of_its_nearest_face():
    # a box of 40 x 40 mm centred at x = 25 mm, axis-aligned, 50 mm high; one face point and two
    # side points 20 mm either side of the tool origin in x (tool frame; FACE_DOWN flips y, z)
    box = np.zeros((1, 13))
    box[0] = (1.0, 0.025, 0.0, 0.0, 0.0, 1.0, 0.0, 0.02, 0.02, 0.05, 8e3, 0.0, np.hypot(0.02, 0.02))
    points = [[0.0, 0.0, 0.0], [0.02, 0.0, 0.005], [-0.02, 0.0, 0.005]]
    out, (energy, _, n_touched) = _step(points, [1.0, 0.5, 0.5], 1, p=(0, 0, 0.01), obstacles=box)
    # the point at x = 20 mm is 15 mm behind the box's face at x = 5 mm (20 mm from the others):
    # pushed along -x with k_o w e
    assert n_touched == 1 and out["touched"].tolist() == [True]
    np.testing.assert_allclose(out["F"][1], [-8e3 * 0.5 * 0.015, 0.0, 0.0], rtol=1e-14)
    assert np.all(out["F"][2] == 0.0)
    assert energy == pytest.approx(0.5 * 8e3 * 0.5 * 0.015**2, rel=1e-14)
    box[0, 0] = 0.0  # absent: nothing
    out, (energy, _, n_touched) = _step(points, [1.0, 0.5, 0.5], 1, p=(0, 0, 0.01), obstacles=box)
    assert n_touched == 0 and not out["touched"][0] and np.all(out["F"] == 0.0) and energy == 0


def test_the_wrench_is_the_sum_of_the_point_forces_and_of_r_cross_f():
    """Tool-frame points under a tilted, moving tool on a surface with defects and an obstacle;
    the wrench against ``sum F`` and ``sum r x F`` from the per-point outputs."""
    rng = np.random.default_rng(21)
    g = np.linspace(-0.015, 0.015, 4)
    face = [(x, y, 0.0) for x in g for y in g]
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    side = np.column_stack([0.02 * np.cos(ang), 0.02 * np.sin(ang), np.full(12, 0.004)])
    points = np.vstack([face, side])
    weights = np.concatenate([np.full(16, 1 / 16), np.full(12, 1 / 12)])
    box = np.zeros((1, 13))
    # present at (30, 10) mm, still, yawed 0.3 rad, 40 x 30 mm, 50 mm high, 1e4 N/m, 5 N s/m
    box[0] = (1.0, 0.03, 0.01, 0.0, 0.0, np.cos(0.3), np.sin(0.3), 0.02, 0.015, 0.05, 1e4, 5.0,
              0.03)  # fmt: skip
    defects = pack_defects(DEFECTS)
    checked = 0
    for _ in range(40):
        R = rotation_from_urdf_rpy([np.pi + rng.normal(0, 0.1), *rng.normal(0, 0.1, 2)])
        p = np.array([*rng.uniform(-0.02, 0.02, 2), rng.uniform(-0.002, 0.002)])
        out, (_, fn, n_touched) = _step(points, weights, 16, R=R, p=p, v=rng.normal(0, 0.05, 3),
                                        w=rng.normal(0, 0.3, 3), damping=10.0, mu=0.2,
                                        defects=defects, obstacles=box)  # fmt: skip
        F = out["F"]  # surface = world axes here
        r = points @ R.T  # from the tool origin, world axes
        force, torque = F.sum(axis=0), np.cross(r, F).sum(axis=0)
        scale = np.abs(F).sum() * (1 + np.abs(r).max())
        atol = 1e-14 * scale
        np.testing.assert_allclose(out["wrench_world"], [*force, *torque], rtol=0, atol=atol)
        tool_axes = [*(R.T @ force), *(R.T @ torque)]
        np.testing.assert_allclose(out["wrench_tool"], tool_axes, rtol=0, atol=atol)
        assert fn == pytest.approx(F[:16, 2].sum(), rel=1e-14, abs=1e-300)
        np.testing.assert_allclose(out["X"][:, :3], p + r, rtol=0, atol=1e-16)
        checked += fn > 0 and n_touched > 0
    assert checked >= 5


def test_a_ball_touches_with_its_lowest_point_along_the_normal():
    R = rotation_from_urdf_rpy([np.pi + 0.2, -0.1, 0.4])
    centre, radius = np.array([0.0, 0.0, -0.01]), 0.01  # the tool origin at the tip
    p = np.array([0.003, -0.002, 0.0])  # the tip on the plane; tilted, the lowest point is lower
    out, (_, fn, _) = _step([[9.0, 9.0, 9.0]], [1.0], 1, R=R, p=p, ball=(centre, radius))
    lowest = p + R @ centre - np.array([0.0, 0.0, radius])  # the ball's bottom, world
    np.testing.assert_allclose(out["X"][0, :3], lowest, rtol=0, atol=1e-17)
    assert out["pen"][0] == pytest.approx(-lowest[2], rel=1e-12)
    assert fn == pytest.approx(1e4 * -lowest[2], rel=1e-12)


def test_on_a_sheet_every_point_in_contact_gives_the_series_stiffness():
    k_l, k_s = 1.35e5, sheet_spring(2e4, 1.35e5)
    g = np.linspace(-0.01, 0.01, 3)
    face = [(x, y, 0.0) for x in g for y in g]
    out, (energy, fn, _) = _step(face, np.full(9, 1 / 9), 9, p=(0, 0, -1e-3), k=k_l, k_sheet=k_s)
    s = k_l * 1e-3 / (k_s + k_l)  # every point in contact: s = k_l delta / (K_s + k_l)
    np.testing.assert_allclose(out["pen"], 1e-3 - s, rtol=1e-12)
    assert fn == pytest.approx(2e4 * 1e-3, rel=1e-12)  # the series of K_s and k_l: K_e
    assert energy == pytest.approx(0.5 * k_s * s * s + 0.5 * k_l * (1e-3 - s) ** 2, rel=1e-12)


def test_the_outputs_are_the_buffers_given_written_in_place():
    out, _ = _step([[0.0, 0.0, 0.0], [0.02, 0.0, 0.0]], [1.0, 1.0], 1, p=(0, 0, -1e-3))
    assert not any(np.isnan(a).any() for a in out.values() if a.dtype == float)


def _good_args(n_face=2, n_side=1, n_obstacles=1):
    n = n_face + n_side
    return dict(
        R_tw=np.eye(3), p_tw=np.zeros(3), v_tw=np.zeros(3), w_tw=np.zeros(3), R_sw=np.eye(3),
        p_sw=np.zeros(3), v_sw=np.zeros(3), w_sw=np.zeros(3), points=np.zeros((n, 3)),
        weights=np.ones(n), n_face=n_face, ball_center=np.zeros(3), ball_radius=0.0, k_base=1e4,
        k_sheet=0.0, damping=0.0, mu=0.1, v_eps=1e-3, defects=NO_DEFECTS, regions=NO_REGIONS,
        obstacles=np.zeros((n_obstacles, 13)), side_reach=0.0, X=np.zeros((n, 6)),
        F=np.zeros((n, 3)), pen=np.zeros(n_face), coef=np.zeros(n_face), wrench_tool=np.zeros(6),
        wrench_world=np.zeros(6), touched=np.zeros(n_obstacles, dtype=bool),
    )  # fmt: skip


@pytest.mark.parametrize(
    "name, value, message",
    [
        ("R_tw", np.eye(4), r"contact_step: R_tw must have shape \(3, 3\), got \(4, 4\)"),
        ("p_sw", np.zeros(2), r"contact_step: p_sw must have shape \(3,\), got \(2,\)"),
        ("weights", np.ones(4), r"contact_step: weights must have shape \(3,\), got \(4,\)"),
        ("points", np.zeros((3, 2)), r"points must have shape \(n, 3\), got \(3, 2\)"),
        ("n_face", 4, r"contact_step: n_face must be in \[0, 3\] \(the rows of points\), got 4"),
        ("defects", np.zeros((1, 8)), r"defects must have shape \(n, 9\), got \(1, 8\)"),
        ("regions", np.zeros(5), r"regions must have shape \(n, 5\), got \(5,\)"),
        ("obstacles", np.zeros((1, 12)), r"obstacles must have shape \(n, 13\), got \(1, 12\)"),
        ("X", np.zeros((3, 3)), r"contact_step: X must have shape \(3, 6\), got \(3, 3\)"),
        ("F", np.zeros((2, 3)), r"contact_step: F must have shape \(3, 3\), got \(2, 3\)"),
        ("pen", np.zeros(3), r"contact_step: pen must have shape \(2,\), got \(3,\)"),
        ("coef", np.zeros((2, 1)), r"contact_step: coef must have shape \(2,\), got \(2, 1\)"),
        ("wrench_world", np.zeros(3), r"wrench_world must have shape \(6,\), got \(3,\)"),
        ("touched", np.zeros(2, dtype=bool), r"touched must have shape \(1,\), got \(2,\)"),
    ],
)
def test_a_wrong_shape_is_refused_naming_the_argument(name, value, message):
    args = _good_args()
    contact_step(**args)
    args[name] = value
    with pytest.raises(ValueError, match=message):
        contact_step(**args)


def test_the_other_functions_refuse_wrong_shapes():
    xy, h, grad = np.zeros((3, 2)), np.zeros(3), np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"defects_height_and_gradient: grad must have shape "
                                         r"\(3, 2\), got \(3,\)"):  # fmt: skip
        defects_height_and_gradient(xy, NO_DEFECTS, h, h)
    with pytest.raises(ValueError, match=r"defects_height_and_gradient: xy must have shape"):
        defects_height_and_gradient(np.zeros((3, 3)), NO_DEFECTS, h, grad)
    with pytest.raises(ValueError, match=r"regions_stiffness: k must have shape \(3,\), got "):
        regions_stiffness(xy, 1e4, NO_REGIONS, np.zeros(2))
    with pytest.raises(ValueError, match=r"sheet_deflection: weights must have shape \(2,\)"):
        sheet_deflection(np.zeros(2), np.zeros(3), 1e5, 1e4)


@pytest.mark.parametrize(
    "name, value",
    [
        ("X", np.zeros((3, 6), order="F")),  # a copy would be written instead of the buffer
        ("F", np.zeros((3, 3), dtype=np.float32)),
        ("touched", np.zeros(1)),  # float, not bool
        ("R_tw", np.eye(3)[:, ::-1]),  # not contiguous
        ("p_tw", [0.0, 0.0, 0.0]),  # not an array
    ],
)
def test_an_array_of_another_dtype_or_layout_is_refused_not_copied(name, value):
    args = _good_args()
    args[name] = value
    with pytest.raises(TypeError):
        contact_step(**args)


def test_the_same_inputs_give_the_same_bits():
    rng = np.random.default_rng(5)
    cm = ContactModel(SurfaceSpec(**SURFACES["everything"]), TOOLS["flat"], OBSTACLES)
    for _ in range(30):
        t, R, p, v, w = _pose_on(cm.surface, rng)
        a, b = cm.compute(t, R, p, v, w), cm.compute(t, R, p, v, w)
        assert a.wrench_world.tobytes() == b.wrench_world.tobytes()
        assert a.penetration.tobytes() == b.penetration.tobytes()
        assert a.elastic_energy == b.elastic_energy
