"""The read-only per-tick snapshot that every task reads.

Everything a control tick needs from the robot model is computed once, here, by
:meth:`wbc.model.robot.RobotModel.snapshot`; tasks never call Pinocchio's expensive algorithms.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    r"""Robot state and model quantities at one control tick (all arrays read-only).

    Frames: ``world`` is the base frame (Z up); ``tool`` is the tool frame (origin at the tool
    face centre, Z out of the face). Pose vectors are ``[x, y, z, roll, pitch, yaw]`` with the
    angles of :mod:`wbc.model.rpy` (Solanes eq. 4).

    Attributes:
        t: time [s].
        q: joint configuration (nq,) [rad or m].
        v: joint velocity (nv,) [rad/s].
        wrench_in_tool: measured wrench ``[F; tau]`` exerted by the environment on the tool,
            in the tool frame [N, N m]; zeros without a sensor.
        transform_tool_to_world: 4x4 homogeneous transform of the tool frame.
        pose_tool: ``[x, y, z, roll, pitch, yaw]`` of the tool [m, rad].
        pose_rate_tool: time derivative of ``pose_tool`` [m/s, rad/s].
        jacobian_tool_local: geometric Jacobian ``J_n`` (6, nv), twist in the tool frame.
        jacobian_tool_world: geometric Jacobian ``R J_n`` (6, nv), twist of the tool origin with
            world-aligned axes.
        jacobian_analytic: ``J = L R J_n`` (6, nv), maps ``v`` to ``pose_rate_tool`` (eq. 4).
        drift_analytic: ``dJ/dt v`` (6,) so that ``pose'' = J v' + drift`` (eq. 3).
        drift_tool_local: ``dJ_n/dt v`` (6,) classical acceleration drift in the tool frame.
        mass_matrix: joint-space inertia ``M(q)`` (nv, nv) [kg m^2].
        nonlinear_effects: ``h(q, v)`` (nv,) Coriolis, centrifugal and gravity [N m].
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    wrench_in_tool: np.ndarray
    transform_tool_to_world: np.ndarray
    pose_tool: np.ndarray
    pose_rate_tool: np.ndarray
    jacobian_tool_local: np.ndarray
    jacobian_tool_world: np.ndarray
    jacobian_analytic: np.ndarray
    drift_analytic: np.ndarray
    drift_tool_local: np.ndarray
    mass_matrix: np.ndarray
    nonlinear_effects: np.ndarray

    def __post_init__(self) -> None:
        for name in _ARRAY_FIELDS:
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                value.flags.writeable = False

    @classmethod
    def from_arrays(cls, t: float, *arrays: np.ndarray) -> Snapshot:
        """The snapshot of ``t`` and its arrays in field order, without the generated ``__init__``.

        The per-tick constructor of :meth:`wbc.model.robot.RobotModel.snapshot`: the same frozen
        object as ``Snapshot(t, *arrays)`` (every array made read-only), built without one
        ``object.__setattr__`` per field.

        Args:
            t: time [s].
            *arrays: one ``np.ndarray`` per array field, in the order of the attributes.

        Raises:
            TypeError: not one array per array field.
        """
        if len(arrays) != len(_ARRAY_FIELDS):
            raise TypeError(f"Snapshot needs {len(_ARRAY_FIELDS)} arrays, got {len(arrays)}")
        snap = object.__new__(cls)
        values = snap.__dict__
        values["t"] = t
        values.update(zip(_ARRAY_FIELDS, arrays, strict=True))
        for value in arrays:
            value.setflags(write=False)
        return snap

    @property
    def position_tool(self) -> np.ndarray:
        """Tool origin in world [m]."""
        return self.transform_tool_to_world[:3, 3]

    @property
    def rotation_tool_to_world(self) -> np.ndarray:
        """Rotation of the tool frame into world."""
        return self.transform_tool_to_world[:3, :3]


_ARRAY_FIELDS = tuple(f.name for f in fields(Snapshot) if f.type == "np.ndarray")
"""The array attributes of a snapshot, made read-only on construction."""
