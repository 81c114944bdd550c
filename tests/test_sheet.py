"""The sheet's deflection balances the face points, minimises the energy, keeps K_e normal;
on it a flat face keeps K_e pressed flat, meets k_l tilted and stays conservative."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from wbc.model.rpy import rotation_from_urdf_rpy
from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec
from wbc.papers.solanes2018 import claims as claims
from wbc.sim.contact import ContactModel
from wbc.sim.sheet import sheet_deflection, sheet_spring
from wbc.sim.surface import SurfaceSpec

K_E = 20000.0  # [N/m] the Solanes target
K_L = 135000.0  # [N/m]


def _energy(s, pen, w, k_l, k_s):
    """``1/2 K_s s^2 + 1/2 k_l sum w (delta - s)_+^2`` [J]."""
    comp = np.maximum(pen - s, 0.0)
    return 0.5 * k_s * s * s + 0.5 * k_l * float(np.dot(w, comp * comp))


faces = st.integers(1, 30).flatmap(
    lambda n: st.tuples(
        st.lists(st.floats(-2e-3, 2e-3), min_size=n, max_size=n),
        st.lists(st.floats(0.01, 1.0), min_size=n, max_size=n),
    )
)


@settings(max_examples=300, deadline=None)
@given(faces, st.floats(1e3, 1e6), st.floats(1e3, 1e6))
def test_the_deflection_balances_the_points_and_minimises_the_energy(face, k_l, k_s):
    pen, w = (np.array(x) for x in face)
    w = w / w.sum()
    s = sheet_deflection(pen, w, k_l, k_s)
    assert s >= 0.0
    if pen.max() <= 0.0:
        assert s == 0.0
        return
    push = k_l * float(np.dot(w, np.maximum(pen - s, 0.0)))
    # both sides are sums of products of numbers of the size of k * delta: round-off is
    # ~1e-15 of the larger one
    assert k_s * s == pytest.approx(push, rel=1e-12, abs=1e-15 * k_l * abs(pen).max())
    best = minimize_scalar(
        _energy, bounds=(0.0, pen.max()), args=(pen, w, k_l, k_s), method="bounded",
        options={"xatol": 1e-14},
    )  # fmt: skip
    assert _energy(s, pen, w, k_l, k_s) <= best.fun * (1 + 1e-12) + 1e-18


def test_a_face_pressed_flat_feels_the_surface_stiffness():
    """Every point at the same depth: the series of K_s and k_l is K_e."""
    w = np.full(16, 1 / 16)
    pen = np.full(16, 0.75e-3)  # [m] 15 N on 20 kN/m
    k_s = sheet_spring(K_E, K_L)
    s = sheet_deflection(pen, w, K_L, k_s)
    force = K_L * float(np.dot(w, pen - s))
    assert force == pytest.approx(K_E * 0.75e-3, rel=1e-12)
    assert k_s * s == pytest.approx(force, rel=1e-12)


def test_a_tilted_face_meets_the_local_stiffness():
    """A tilt about the face's centre leaves the mean depth, and the sheet, where they were."""
    x = np.linspace(-0.02, 0.02, 9)  # [m] one row of points of a face
    w = np.full(9, 1 / 9)
    k_s = sheet_spring(K_E, K_L)
    s_flat = sheet_deflection(np.full(9, 1e-3), w, K_L, k_s)
    # [rad]: the edge moves 0.1 mm; the local layer is compressed 0.15 mm, so it stays in contact
    theta = 0.005
    pen = 1e-3 + theta * x
    s = sheet_deflection(pen, w, K_L, k_s)
    assert s == pytest.approx(s_flat, rel=1e-12)
    torque = K_L * float(np.dot(w, (pen - s) * x))  # [N m] about the face's centre
    assert torque == pytest.approx(K_L * float(np.dot(w, x * x)) * theta, rel=1e-12)


def test_a_point_above_the_deflected_sheet_carries_nothing():
    w = np.array([0.5, 0.5])
    pen = np.array([1e-3, 1e-6])
    s = sheet_deflection(pen, w, K_L, sheet_spring(K_E, K_L))
    assert 1e-6 < s < 1e-3  # the deep point pushes the sheet below the shallow one
    assert sheet_spring(K_E, K_L) * s == pytest.approx(K_L * 0.5 * (1e-3 - s), rel=1e-12)


def test_the_local_layer_must_be_stiffer_than_the_surface():
    with pytest.raises(ValueError, match="must be above the surface stiffness"):
        sheet_spring(K_E, K_E)


# --- the contact model on a sheet -----------------------------------------------------------

FACE = ToolShapeSpec(kind="flat", size_x=0.043, size_y=0.043)  # Solanes' 43 x 43 mm block


def _model(local_stiffness=K_L) -> ContactModel:
    surface = SurfaceSpec(stiffness=K_E, local_stiffness=local_stiffness, mu=0.0)
    return ContactModel(surface, FACE)


def _press(model: ContactModel, depth: float, tilt: float):
    """The face ``depth`` [m] below the plane at its centre, tilted ``tilt`` [rad] about tool x."""
    R = rotation_from_urdf_rpy([np.pi + tilt, 0.0, 0.0])  # tool z down, into the surface
    zero = np.zeros(3)
    return model.compute(0.0, R, np.array([0.0, 0.0, -depth]), zero, zero)


def test_on_a_sheet_the_face_keeps_k_e_pressed_flat_and_meets_k_l_tilted():
    model, winkler = _model(), _model(None)
    flat = _press(model, 0.75e-3, 0.0)
    assert flat.force_normal == pytest.approx(K_E * 0.75e-3, rel=1e-12)
    assert flat.force_normal == pytest.approx(_press(winkler, 0.75e-3, 0.0).force_normal, 1e-12)
    tool = ToolGeometry(FACE)
    theta = 1e-3  # [rad]: the edge moves 21 um, the layer is pressed 94 um
    for m, k_face in ((model, K_L), (winkler, K_E)):
        torque = _press(m, 0.75e-3, theta).wrench_tool[3]
        k_alpha, _ = claims.face_rotational_stiffness(tool, k_face)
        # small-angle error: the points move by y sin(theta) ~ y theta (1 - theta^2 / 6)
        assert abs(torque) == pytest.approx(k_alpha * theta, rel=1e-5)
    assert claims.face_rotational_stiffness(tool, K_L)[0] == pytest.approx(K_L * 0.043**2 / 12)


@pytest.mark.parametrize("tilt", [0.0, 4e-3, 1.5e-2])  # all points pressed; edge lifted; most
def test_on_a_sheet_force_and_torque_are_the_gradients_of_the_elastic_energy(tilt):
    """Conservative (no damping, no friction): F_n = dE/d(depth), tau_x = -dE/d(tilt)."""
    model, depth = _model(), 0.3e-3
    res = _press(model, depth, tilt)
    h_z, h_t = 1e-9, 1e-7  # [m], [rad]: central differences, error ~ h^2 E''' / 6, far below
    dE_dz = (
        _press(model, depth + h_z, tilt).elastic_energy
        - _press(model, depth - h_z, tilt).elastic_energy
    ) / (2 * h_z)
    dE_dt = (
        _press(model, depth, tilt + h_t).elastic_energy
        - _press(model, depth, tilt - h_t).elastic_energy
    ) / (2 * h_t)
    assert res.force_normal == pytest.approx(dE_dz, rel=1e-6)
    assert -res.wrench_tool[3] == pytest.approx(dE_dt, rel=1e-6, abs=1e-9)
    if tilt > 1e-2:
        assert 0 < np.count_nonzero(res.penetration > 0) < FACE.grid**2  # partly lifted


def test_a_sheet_needs_one_surface_stiffness_below_its_layer():
    with pytest.raises(ValueError, match="must be above stiffness"):
        SurfaceSpec(stiffness=K_E, local_stiffness=K_E)
    with pytest.raises(ValueError, match="cannot be combined with stiffness_schedule or regions"):
        SurfaceSpec(
            stiffness=K_E,
            local_stiffness=K_L,
            stiffness_schedule=[{"t": 0.0, "value": K_E}, {"t": 1.0, "value": 2 * K_E}],
        )
