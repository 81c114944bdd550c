"""The per-tick snapshot's fast paths give the values of the plain formulas.

The angle helpers are bit for bit those of :mod:`wbc.model.rpy`; the compiled snapshot
(``src/snapshot.cpp``) evaluates the same products in Eigen's order, so its drift agrees with the
NumPy formula to round-off (``1e-12`` relative).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from wbc.model import rpy
from wbc.model.robot import load_robot
from wbc.model.rpy import rpy_and_rates
from wbc.model.state import Snapshot


def _rotations(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rpy.rotation_from_urdf_rpy(rng.uniform(-3.0, 3.0, 3)) for _ in range(n)] + [
        pin.rpy.rpyToMatrix(rng.uniform(-3.0, 3.0, 3)) for _ in range(n)
    ]


def test_angles_and_rate_matrices_are_those_of_rpy_bit_for_bit():
    rng = np.random.default_rng(1)
    for R in _rotations(200):
        roll, pitch, yaw, E_inv, rates_dot = rpy_and_rates(R)
        angles = rpy.rpy_from_rotation(R)
        assert np.array_equal(np.array([roll, pitch, yaw]), angles)
        assert np.array_equal(E_inv, rpy.rates_matrix_inv(angles))
        rates = rng.normal(size=3)
        assert np.array_equal(rates_dot(*rates[:2].tolist()), rpy.rates_matrix_dot(angles, rates))


def test_singular_pitch_raises_like_rpy():
    R = rpy.rotation_from_urdf_rpy([0.0, 0.5 * np.pi, 0.0]).T  # R = Rx Ry Rz with pitch pi/2
    with pytest.raises(rpy.RpySingularity):
        rpy.rates_matrix_inv(rpy.rpy_from_rotation(R))
    with pytest.raises(rpy.RpySingularity):
        rpy_and_rates(R)


def test_from_arrays_is_the_dataclass_snapshot():
    robot = load_robot("panda")
    rng = np.random.default_rng(2)
    q = robot.q_home + 0.1 * rng.normal(size=robot.nq)
    snap = robot.snapshot(q, rng.normal(size=robot.nv), 0.25, np.arange(6.0))
    values = [getattr(snap, f.name) for f in dataclasses.fields(Snapshot)]
    plain = Snapshot(*[v.copy() if isinstance(v, np.ndarray) else v for v in values])
    for f in dataclasses.fields(Snapshot):
        a, b = getattr(snap, f.name), getattr(plain, f.name)
        assert np.array_equal(a, b), f.name
        if isinstance(a, np.ndarray):
            assert not a.flags.writeable, f.name
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.t = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError, match="needs 13 arrays, got 2"):
        Snapshot.from_arrays(0.0, q, q)


def test_mass_matrix_is_crba_mirrored_and_drift_rotated_per_block():
    robot = load_robot("panda")
    rng = np.random.default_rng(3)
    q = robot.q_home + 0.2 * rng.normal(size=robot.nq)
    v = rng.normal(size=robot.nv)
    snap = robot.snapshot(q, v)
    upper = np.triu(pin.crba(robot.model, robot.model.createData(), q))
    assert np.array_equal(snap.mass_matrix, upper + np.triu(upper, 1).T)
    R = snap.rotation_tool_to_world
    drift = snap.drift_tool_local
    expected = np.concatenate([R @ drift[:3], R @ drift[3:]])
    E_inv = rpy.rates_matrix_inv(snap.pose_tool[3:])
    E_dot = rpy.rates_matrix_dot(snap.pose_tool[3:], snap.pose_rate_tool[3:])
    angular = E_inv @ (expected[3:] - E_dot @ snap.pose_rate_tool[3:])
    np.testing.assert_allclose(snap.drift_analytic[:3], expected[:3], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(snap.drift_analytic[3:], angular, rtol=1e-12, atol=1e-12)
