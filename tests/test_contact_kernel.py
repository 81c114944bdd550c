"""The compiled contact kernel against the law written out plainly, and its conservation.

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

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import CONTACT_OBSTACLES as OBSTACLES

from wbc.rpy import rotation_from_urdf_rpy
from wbc.sim.contact import ContactModel
from wbc.sim.obstacle import Obstacle, ObstacleSpec
from wbc.sim.surface import DefectSpec, Surface, SurfaceSpec
from wbc.sim.tool_shape import ToolGeometry, ToolShapeSpec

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
# Compilation
# --------------------------------------------------------------------------------------------------


REPO = Path(__file__).resolve().parents[1]


def test_importing_the_cli_does_not_import_numba():
    code = "import sys, wbc.cli; assert 'numba' not in sys.modules, 'numba imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_validating_a_contact_scenario_does_not_import_numba():
    """``wbc validate`` builds the contact model and resets the session, leaving the initial
    contact to the first step; a run evaluates it at reset, through the kernel."""
    code = (
        "import sys\n"
        "from wbc.cli import main\n"
        "assert main(['validate', 'scenarios/solanes2018_obstacle_midpoint.yaml']) == 0\n"
        "assert 'numba' not in sys.modules, 'numba imported'\n"
        "from wbc.scenario import load_scenario\n"
        "from wbc.session import Session\n"
        "Session(load_scenario('solanes2018_obstacle_midpoint')).reset()\n"
        "assert 'numba' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)


_CACHED_RUN = """
import numpy as np
from wbc.sim.contact import ContactModel
from wbc.sim.contact_kernel import contact_step
cm = ContactModel({"stiffness": 1e4, "damping": 5.0}, {"kind": "flat", "size_x": 0.04,
                  "size_y": 0.03}, [{"center": [0.03, 0.0], "size": [0.02, 0.02], "height": 0.01}])
p, v = np.array([0.0, 0.0, -0.001]), np.ones(3)
r = cm.compute(0.1, np.diag([1.0, -1.0, -1.0]), p, v, v)
print(r.wrench_world.tobytes().hex(), sum(contact_step.stats.cache_hits.values()))
"""


def test_the_kernel_is_compiled_once_into_a_cache_and_loaded_from_it(tmp_path):
    """With the cache directory elsewhere (as when the package's is not writable)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    first, second = (
        subprocess.run(
            [sys.executable, "-c", _CACHED_RUN], env=env, capture_output=True, text=True, check=True
        ).stdout.split()
        for _ in range(2)
    )
    assert first[1] == "0" and int(second[1]) > 0  # compiled, then loaded
    assert first[0] == second[0]  # the same bits
    assert any(tmp_path.rglob("*.nbi"))
