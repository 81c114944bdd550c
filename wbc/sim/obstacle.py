r"""Box obstacles standing on the surface plane: their spec and their geometry.

An obstacle is a box of footprint ``size`` [m] centred at ``center`` [m] (surface frame, optionally
scheduled), turned by ``yaw`` [rad] about the surface normal, ``height`` [m] above the nominal
plane, present for ``appear_at <= t < disappear_at`` [s]. Its own axes ``(u, w)`` are the box
axes: ``(u, w) = xy_surface @ rot_surface_to_local`` with ``rot_surface_to_local`` the planar
rotation by ``yaw`` (:func:`wbc.model.rpy.planar_rotation`).

The lateral penalty law of the tool's side points against the side faces (Solanes F_x, F_y) is in
:mod:`wbc.sim.contact`.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np
from pydantic import Field, field_validator, model_validator

from wbc.core.declaration import Declaration
from wbc.model.rpy import planar_rotation
from wbc.sim.schedule import Schedule, ScheduleSpec, check_schedule_dim


def _vector(value: float | np.ndarray) -> np.ndarray:
    """A value of the centre's schedule, a vector one (checked of length 2): an array."""
    return cast(np.ndarray, value)


__all__ = ["Obstacle", "ObstacleSpec"]

Vec2 = tuple[float, float]


class ObstacleSpec(Declaration):
    """A box protrusion standing on the surface; it pushes the tool sideways (Solanes F_x, F_y)."""

    name: str | None = Field(None, description="Optional label for logs and the viewer.")
    center: Vec2 = Field(description="Centre [x, y] of the box footprint in the surface frame [m].")
    size: Vec2 = Field(description="Footprint [sx, sy] along the box's own axes [m].")
    height: float = Field(gt=0, description="Height of the box above the surface plane [m].")
    yaw: float = Field(0.0, description="Rotation of the box about the surface normal [rad].")
    stiffness: float = Field(
        2.0e4,
        gt=0,
        description="Lateral stiffness [N/m]: force per depth for a full tool edge flush against a "
        "side face (a single ball side point takes all of it).",
    )
    damping: float = Field(0.0, ge=0, description="Lateral damping [N s/m], same weighting.")
    appear_at: float | None = Field(None, description="Time the obstacle appears [s].")
    disappear_at: float | None = Field(None, description="Time the obstacle disappears [s].")
    position_schedule: ScheduleSpec | None = Field(
        None, description="Centre [x, y] over time in the surface frame [m]; replaces `center`."
    )

    @field_validator("size")
    @classmethod
    def _positive_size(cls, size: Vec2) -> Vec2:
        if not (size[0] > 0 and size[1] > 0):
            raise ValueError(f"size must be positive [m], got {list(size)}")
        return size

    @model_validator(mode="after")
    def _check(self) -> ObstacleSpec:
        check_schedule_dim(self.position_schedule, 2, "position_schedule")
        if (
            self.appear_at is not None
            and self.disappear_at is not None
            and not self.appear_at < self.disappear_at
        ):
            raise ValueError(
                f"appear_at ({self.appear_at} s) must be before disappear_at "
                f"({self.disappear_at} s)"
            )
        return self


class Obstacle:
    """A box obstacle standing on the surface, built from an :class:`ObstacleSpec`."""

    def __init__(self, spec: ObstacleSpec | dict) -> None:
        if not isinstance(spec, ObstacleSpec):
            spec = ObstacleSpec.model_validate(spec)
        self.spec = spec
        self.name = spec.name
        self._center = np.array(spec.center, dtype=float)
        self._schedule = (
            Schedule.from_spec(spec.position_schedule) if spec.position_schedule else None
        )
        self.half_size = (0.5 * spec.size[0], 0.5 * spec.size[1])
        self.height = float(spec.height)
        # Columns: local (u, w) = xy_rel @ rot_surface_to_local.
        self.rot_surface_to_local = planar_rotation(spec.yaw)
        self.cos_yaw = float(self.rot_surface_to_local[0, 0])
        self.sin_yaw = float(self.rot_surface_to_local[1, 0])
        self.half_size_arr = np.array(self.half_size)
        self.has_yaw = spec.yaw != 0.0
        self._center_local = self._center @ self.rot_surface_to_local
        self.bounding_radius = math.hypot(*self.half_size)
        self.stiffness = float(spec.stiffness)
        self.damping = float(spec.damping)
        self._zero2 = np.zeros(2)
        self._center_xy = tuple(self._center.tolist())
        self.always_active = spec.appear_at is None and spec.disappear_at is None

    def compiled_timing(self) -> tuple[float, float, tuple | None]:
        """``(appear_at, disappear_at, centre schedule)`` for the compiled scene.

        NaN: no bound; None: a fixed centre.
        """
        s = self.spec
        nan = float("nan")
        return (
            nan if s.appear_at is None else float(s.appear_at),
            nan if s.disappear_at is None else float(s.disappear_at),
            None if self._schedule is None else self._schedule.compiled(),
        )

    def center_xy(self, t: float) -> tuple[float, float]:
        """:meth:`center` as two floats ``(x, y)`` [m] (the same values, no array)."""
        return (
            self._center_xy
            if self._schedule is None
            else tuple(_vector(self._schedule.value(t)).tolist())
        )

    def active(self, t: float) -> bool:
        """Whether the obstacle exists at time t [s] (``appear_at <= t < disappear_at``)."""
        s = self.spec
        return (s.appear_at is None or t >= s.appear_at) and (
            s.disappear_at is None or t < s.disappear_at
        )

    def center(self, t: float) -> np.ndarray:
        """Centre [x, y] of the footprint in the surface frame at time t [m]."""
        return self._center.copy() if self._schedule is None else _vector(self._schedule.value(t))

    def center_local(self, t: float) -> np.ndarray:
        """Centre in box-aligned axes, ``center(t) @ rot_surface_to_local`` [m] (may be shared)."""
        if self._schedule is None:
            return self._center_local
        return self._schedule.value(t) @ self.rot_surface_to_local

    def center_rate(self, t: float) -> np.ndarray:
        """Velocity [m/s] of the centre in the surface frame at time t."""
        return self._zero2 if self._schedule is None else _vector(self._schedule.rate(t))

    def corners_in_surface(self, t: float) -> np.ndarray:
        """Footprint corners ``(4, 2)`` in the surface frame [m] (for plotting)."""
        hx, hy = self.half_size
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return local @ self.rot_surface_to_local.T + self.center(t)
