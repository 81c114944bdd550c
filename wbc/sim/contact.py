r"""Penalty contact between a tool and a (moving, deformable, defective) surface, in pure numpy.

Frames and conventions
----------------------
* World: Z up. SI units everywhere: [m], [s], [N], [N m], [rad].
* Surface frame ``s``: origin on the nominal plane, Z along the **outward** surface normal. Its
  pose in world is ``position`` / ``rpy`` (``R = Rz(yaw) Ry(pitch) Rx(roll)``, the Pinocchio
  convention, not :mod:`wbc.rpy`) plus optional schedules (:class:`SurfaceSpec`).
* Tool frame: origin at the centre of the tool face (flat tool) or at the tip of the ball (ball
  tool); Z points **out of** the tool face, i.e. towards the surface when pressing. The tool body
  lies at ``z < 0`` in its own frame.
* Wrenches are ``[F; tau]`` (force first, then torque), the wrench **exerted by the environment on
  the tool**, taken about the tool-frame origin. Pressing a tool straight down therefore gives
  ``F_z < 0`` in the tool frame (``F_z = -force_normal``), the sign of Solanes' ``F_z,ref = -15 N``.

Model (per contact point ``i``)
-------------------------------
The surface height above the nominal plane is the defect profile :math:`h(x, y)` (negative in a
depression). For a point at :math:`(x_i, y_i, z_i)` in the surface frame the penetration is

.. math::  \delta_i = h(x_i, y_i) - z_i \qquad (> 0 \text{ in contact}).

Its rate uses the point velocity **relative to the (possibly moving) surface**, expressed in the
surface frame, :math:`\dot\delta_i = \nabla h \cdot \dot{\mathbf x}_{i,xy} - \dot z_i`. The normal
force magnitude (penalty, Gierlak (A17) normal term plus damping) is

.. math::  f_{n,i} = \max(0,\; k_i \delta_i + d_i \dot\delta_i) \quad \text{if } \delta_i > 0,
           \text{ else } 0,

so it never pulls. It acts along :math:`(-h_x, -h_y, 1)` (surface frame), which is
:math:`-\nabla` of the elastic energy :math:`\tfrac12 k_i \delta_i^2`: the model is conservative
without damping and friction, also across defects. Coulomb friction (Gierlak (A17) tangential
terms) opposes the sliding velocity :math:`v_{t,i}` (in-plane components of the relative
velocity) and is regularised near zero:

.. math::  \mathbf f_{t,i} = -\mu f_{n,i} \frac{\mathbf v_{t,i}}{\sqrt{|\mathbf v_{t,i}|^2
           + v_\varepsilon^2}},

which tends to :math:`\mu f_{n,i}` for :math:`|v_t| \gg v_\varepsilon` (the error is
:math:`\tfrac12 (v_\varepsilon / |v_t|)^2` relative) and to a viscous law of slope
:math:`\mu f_{n,i} / v_\varepsilon` near rest.

For the flat tool the per-point stiffness and damping are :math:`k_i = K_e w_i`,
:math:`d_i = D_e w_i` with Gauss-Legendre weights :math:`\sum w_i = 1` (see
:class:`ToolGeometry`).

Obstacles are boxes standing on the surface plane. A tool side point inside a box (below its top)
is pushed out along the outward normal of the nearest side face with
:math:`\max(0, k_o w_j e_j + d_o w_j \dot e_j)`, :math:`e_j` the depth behind that face. Obstacles
act only on the side points (lateral forces); the tool face does not see the top of an obstacle
and there is no friction at obstacles.

Limits of the model: the plane is unbounded; the friction plane is the nominal plane (defect
slopes are assumed small); the ball tool's contact point is its lowest point along the nominal
normal (valid when the defect is much wider than the ball); stiffness regions are sharp (a point
crossing a region boundary sees a step in stiffness).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from wbc.sim.schedule import Schedule, ScheduleSpec

__all__ = [
    "ContactModel",
    "ContactResult",
    "DefectSpec",
    "Obstacle",
    "ObstacleSpec",
    "StiffnessRegionSpec",
    "Surface",
    "SurfaceSpec",
    "ToolGeometry",
    "ToolShapeSpec",
    "rpy_to_matrix",
]

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


# --------------------------------------------------------------------------------------------------
# Specs
# --------------------------------------------------------------------------------------------------


def _check_schedule_dim(spec: ScheduleSpec | None, dim: int | None, what: str) -> None:
    if spec is None:
        return
    if spec.dim != dim:
        want = "scalars" if dim is None else f"vectors of length {dim}"
        got = "scalars" if spec.dim is None else f"vectors of length {spec.dim}"
        raise ValueError(f"{what} must hold {want}, got {got}")


class DefectSpec(BaseModel):
    r"""A local depression or bump of the surface (Gierlak's 1 mm depression).

    The profile is a separable product of raised-cosine windows, C1 everywhere:

    .. math::  h(u, w) = \pm A\, s_L(u)\, s_W(w), \quad
               s(x) = \tfrac12 \bigl(1 + \cos(\pi r)\bigr),\;
               r = \operatorname{clip}\bigl((|x| - (\tfrac{L}{2} - f)) / f, 0, 1\bigr),

    with ``u`` along ``direction`` and ``w`` across it, measured from ``center``. The footprint on
    the surface is ``length x width``; the flat bottom (or top) is
    ``(length - 2 flank) x (width - 2 flank)``.
    """

    model_config = ConfigDict(extra="forbid")

    kind: Literal["depression", "bump"] = Field(description="depression (h < 0) or bump (h > 0).")
    center: Vec2 = Field(description="Centre [x, y] of the defect in the surface frame [m].")
    length: float = Field(gt=0, description="Overall extent along `direction` [m].")
    width: float = Field(gt=0, description="Overall extent across `direction` [m].")
    direction: float = Field(
        0.0, description="Angle of the length axis from the surface X axis, about surface Z [rad]."
    )
    depth: float | None = Field(None, gt=0, description="Depth of a depression [m].")
    height: float | None = Field(None, gt=0, description="Height of a bump [m].")
    flank: float = Field(
        gt=0, description="Length of the raised-cosine transition at each edge [m]."
    )

    @model_validator(mode="after")
    def _check(self) -> DefectSpec:
        if self.kind == "depression" and (self.depth is None or self.height is not None):
            raise ValueError("a depression needs `depth` [m] (and no `height`)")
        if self.kind == "bump" and (self.height is None or self.depth is not None):
            raise ValueError("a bump needs `height` [m] (and no `depth`)")
        if 2.0 * self.flank > min(self.length, self.width):
            raise ValueError(
                f"flank {self.flank} m is too long: 2*flank must be <= min(length, width) = "
                f"{min(self.length, self.width)} m"
            )
        return self

    @property
    def amplitude(self) -> float:
        """Signed height of the flat part [m]: ``-depth`` or ``+height``."""
        return -self.depth if self.kind == "depression" else self.height  # type: ignore[operator]


class StiffnessRegionSpec(BaseModel):
    """Axis-aligned rectangle of the surface frame with its own stiffness (Solanes 6.5 soft object).

    The region's stiffness replaces the surface's (scheduled) stiffness inside the rectangle; where
    regions overlap, the last one listed wins.
    """

    model_config = ConfigDict(extra="forbid")

    x_range: Vec2 = Field(description="[x_min, x_max] in the surface frame [m].")
    y_range: Vec2 = Field(description="[y_min, y_max] in the surface frame [m].")
    stiffness: float = Field(gt=0, description="Contact stiffness inside the region [N/m].")

    @model_validator(mode="after")
    def _check(self) -> StiffnessRegionSpec:
        for name, (lo, hi) in (("x_range", self.x_range), ("y_range", self.y_range)):
            if not lo < hi:
                raise ValueError(f"{name} must be [min, max] with min < max [m], got [{lo}, {hi}]")
        return self


class SurfaceSpec(BaseModel):
    """The surface: a plane with pose schedules, stiffness (schedule, regions), friction, defects.

    The plane is unbounded.
    """

    model_config = ConfigDict(extra="forbid")

    position: Vec3 = Field((0.0, 0.0, 0.0), description="Origin of the surface frame in world [m].")
    rpy: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="Roll, pitch, yaw of the surface frame in world, R = Rz Ry Rx [rad].",
    )
    translation_schedule: ScheduleSpec | None = Field(
        None,
        description="Offset [x, y, z] added to `position` over time, in world [m] (Solanes 7.3).",
    )
    tilt_schedule: ScheduleSpec | None = Field(
        None, description="Offset [roll, pitch, yaw] added to `rpy` over time [rad] (Solanes 7.3)."
    )
    stiffness: float = Field(
        1.0e4, gt=0, description="Contact stiffness K_e [N/m] (Gierlak Table A1: 1e4 N/m)."
    )
    stiffness_schedule: ScheduleSpec | None = Field(
        None, description="K_e over time [N/m]; replaces `stiffness` when given."
    )
    regions: list[StiffnessRegionSpec] = Field(
        default_factory=list, description="Rectangles with their own stiffness [N/m]."
    )
    damping: float = Field(0.0, ge=0, description="Contact damping D_e [N s/m].")
    mu: float = Field(0.04, ge=0, description="Coulomb friction coefficient [-] (Gierlak: 0.04).")
    friction_velocity_eps: float = Field(
        1.0e-3, gt=0, description="Friction regularisation velocity v_eps [m/s]."
    )
    defects: list[DefectSpec] = Field(
        default_factory=list, description="Depressions and bumps (heights [m])."
    )

    @model_validator(mode="after")
    def _check(self) -> SurfaceSpec:
        _check_schedule_dim(self.translation_schedule, 3, "translation_schedule")
        _check_schedule_dim(self.tilt_schedule, 3, "tilt_schedule")
        _check_schedule_dim(self.stiffness_schedule, None, "stiffness_schedule")
        if self.stiffness_schedule is not None:
            for i, key in enumerate(self.stiffness_schedule.root):
                if not key.value > 0:  # type: ignore[operator]
                    raise ValueError(f"stiffness_schedule key {i}: stiffness must be > 0 [N/m]")
        return self


class ObstacleSpec(BaseModel):
    """A box protrusion standing on the surface; it pushes the tool sideways (Solanes F_x, F_y)."""

    model_config = ConfigDict(extra="forbid")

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
        _check_schedule_dim(self.position_schedule, 2, "position_schedule")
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


class ToolShapeSpec(BaseModel):
    """Contact geometry of the tool: a ball or a flat rectangular face.

    Solanes' tool is a 43 x 43 x 10 mm block: ``{kind: flat, size_x: 0.043, size_y: 0.043}``.
    """

    model_config = ConfigDict(extra="forbid")

    kind: Literal["ball", "flat"] = Field(description="ball or flat.")
    radius: float | None = Field(None, gt=0, description="Ball radius [m] (ball only).")
    size_x: float | None = Field(None, gt=0, description="Face extent along tool X [m] (flat).")
    size_y: float | None = Field(None, gt=0, description="Face extent along tool Y [m] (flat).")
    thickness: float = Field(
        0.01, gt=0, description="Tool thickness behind the face [m] (flat; side points at half)."
    )
    grid: int = Field(4, ge=2, le=12, description="Gauss-Legendre face points per side [-] (flat).")
    side_points_per_edge: int = Field(
        5, ge=2, le=50, description="Side points per face edge incl. both corners [-] (flat)."
    )
    ring_points: int = Field(
        16, ge=3, le=200, description="Side points on the ball's equator [-] (ball)."
    )

    @model_validator(mode="after")
    def _check(self) -> ToolShapeSpec:
        if self.kind == "ball":
            if self.radius is None:
                raise ValueError("a ball tool needs `radius` [m]")
            if self.size_x is not None or self.size_y is not None:
                raise ValueError("size_x / size_y are for a flat tool; a ball tool has `radius`")
        else:
            if self.size_x is None or self.size_y is None:
                raise ValueError("a flat tool needs `size_x` and `size_y` [m]")
            if self.radius is not None:
                raise ValueError("`radius` is for a ball tool; a flat tool has size_x / size_y")
        return self


# --------------------------------------------------------------------------------------------------
# Geometry helpers
# --------------------------------------------------------------------------------------------------


def rpy_to_matrix(rpy: Sequence[float]) -> np.ndarray:
    """Rotation matrix ``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` from ``[roll, pitch, yaw]`` [rad]."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _rpy_rate_to_omega_world(rpy: Sequence[float], rpy_rate: Sequence[float]) -> np.ndarray:
    """World angular velocity [rad/s] of ``Rz(y) Ry(p) Rx(r)`` for rpy rates [rad/s]."""
    _, p, y = rpy
    dr, dp, dy = rpy_rate
    cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([dr * cy * cp - dp * sy, dr * sy * cp + dp * cy, -dr * sp + dy])


# --------------------------------------------------------------------------------------------------
# Surface
# --------------------------------------------------------------------------------------------------


class Surface:
    """The contact surface built from a :class:`SurfaceSpec`.

    Args:
        spec: Validated surface spec (a dict is validated).
    """

    def __init__(self, spec: SurfaceSpec | dict) -> None:
        if not isinstance(spec, SurfaceSpec):
            spec = SurfaceSpec.model_validate(spec)
        self.spec = spec
        self._position = np.array(spec.position, dtype=float)
        self._rpy = np.array(spec.rpy, dtype=float)
        self._translation = (
            Schedule.from_spec(spec.translation_schedule) if spec.translation_schedule else None
        )
        self._tilt = Schedule.from_spec(spec.tilt_schedule) if spec.tilt_schedule else None
        self._stiffness_schedule = (
            Schedule.from_spec(spec.stiffness_schedule) if spec.stiffness_schedule else None
        )
        self.is_static = self._translation is None and self._tilt is None
        self.has_defects = bool(spec.defects)
        self.has_regions = bool(spec.regions)
        self.has_constant_stiffness = self._stiffness_schedule is None and not self.has_regions
        self.damping = float(spec.damping)
        self.mu = float(spec.mu)
        self.friction_velocity_eps = float(spec.friction_velocity_eps)

        # Static pose cache.
        self._R_static = rpy_to_matrix(self._rpy)
        self._rpy_list = self._rpy.tolist()
        self._position_list = self._position.tolist()
        self._zero3 = np.zeros(3)

        # Defects, vectorised: column 2d of `local = xy @ rot - off` is u (along the length of
        # defect d), column 2d + 1 is w (across); the windows act column-wise.
        d = spec.defects
        nd = len(d)
        rot = np.zeros((2, 2 * nd))
        off = np.zeros(2 * nd)
        half = np.zeros(2 * nd)
        flank = np.ones(2 * nd)
        amp = np.zeros(nd)
        for i, df in enumerate(d):
            c, s_ = math.cos(df.direction), math.sin(df.direction)
            rot[:, 2 * i] = (c, s_)
            rot[:, 2 * i + 1] = (-s_, c)
            off[2 * i : 2 * i + 2] = np.dot(df.center, rot[:, 2 * i : 2 * i + 2])
            half[2 * i : 2 * i + 2] = (0.5 * df.length, 0.5 * df.width)
            flank[2 * i : 2 * i + 2] = df.flank
            amp[i] = df.amplitude
        self._def_rot = rot
        self._def_off = off
        self._def_scale = np.pi / flank  # [rad/m]
        self._def_shift = (half - flank) * self._def_scale  # [rad]
        self._def_dscale = -0.5 * self._def_scale  # d window / d phi times d phi / dx [1/m]
        self._def_amp = amp
        self._def_perm = np.arange(2 * nd).reshape(nd, 2)[:, ::-1].ravel()
        self._def_grad_map = rot.T * np.repeat(amp, 2)[:, None]  # (2D, 2)
        self._pi = np.array(np.pi)
        self._zero = np.array(0.0)
        self._one = np.array(1.0)
        self._half = np.array(0.5)

        self._regions = [
            (r.x_range[0], r.x_range[1], r.y_range[0], r.y_range[1], float(r.stiffness))
            for r in spec.regions
        ]

    # --- pose --------------------------------------------------------------------------------

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pose and twist of the surface frame at time t [s].

        Returns:
            ``(R_surface_to_world, p_surface_in_world [m], v_surface_origin_world [m/s],
            w_surface_world [rad/s])``; the arrays of a static surface are shared, do not modify.
        """
        if self.is_static:
            return self._R_static, self._position, self._zero3, self._zero3
        if self._tilt is None:
            R, w = self._R_static, self._zero3
        else:
            d_rpy, rpy_rate = self._tilt.value_and_rate(t)
            rpy = [a + b for a, b in zip(self._rpy_list, d_rpy, strict=True)]
            R = rpy_to_matrix(rpy)
            w = _rpy_rate_to_omega_world(rpy, rpy_rate)
        if self._translation is None:
            p, v = self._position, self._zero3
        else:
            dp, rate = self._translation.value_and_rate(t)
            p = np.array([a + b for a, b in zip(self._position_list, dp, strict=True)])
            v = np.array(rate)
        return R, p, v, w

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(R_surface_to_world, p_surface_in_world [m])`` at time t [s] (copies)."""
        R, p, _, _ = self.state(t)
        return R.copy(), p.copy()

    def velocity_at(self, p_point_in_world: np.ndarray, t: float) -> np.ndarray:
        """Velocity [m/s] in world of the surface material point at ``p_point_in_world`` [m].

        Args:
            p_point_in_world: One point ``(3,)`` or many ``(N, 3)`` [m].
            t: Time [s].
        """
        _, p, v, w = self.state(t)
        r = np.asarray(p_point_in_world, dtype=float) - p
        return v + np.cross(w, r)

    # --- shape -------------------------------------------------------------------------------

    def height_and_gradient(self, xy_surface: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Defect height [m] and its gradient [-] at points of the surface frame.

        Each defect is :math:`A\, s(u)\, s(w)` with the raised-cosine window
        :math:`s = \tfrac12 (1 + \cos \phi)`,
        :math:`\phi = \operatorname{clip}(\pi (|x| - (L/2 - f)) / f, 0, \pi)`; defects add up.

        Args:
            xy_surface: Points ``(N, 2)`` [m] in the surface frame (extra columns are ignored).

        Returns:
            ``h`` of shape ``(N,)`` [m] and ``grad_h`` of shape ``(N, 2)`` = ``(dh/dx, dh/dy)``.
        """
        xy = np.asarray(xy_surface, dtype=float)[:, :2]
        if not self.has_defects:
            n = xy.shape[0]
            return np.zeros(n), np.zeros((n, 2))
        local = np.dot(xy, self._def_rot)
        local -= self._def_off
        phi = np.abs(local)
        phi *= self._def_scale
        phi -= self._def_shift
        np.maximum(phi, self._zero, out=phi)
        np.minimum(phi, self._pi, out=phi)
        win = np.cos(phi)
        win += self._one
        win *= self._half
        dwin = np.sin(phi)
        np.copysign(dwin, local, out=dwin)
        dwin *= self._def_dscale  # d window / d local coordinate [1/m]
        nd = self._def_amp.shape[0]
        win3 = win.reshape(-1, nd, 2)
        h = np.dot(win3[:, :, 0] * win3[:, :, 1], self._def_amp)
        dwin *= win[:, self._def_perm]  # [ds(u) s(w), s(u) ds(w)] per defect
        grad = np.dot(dwin, self._def_grad_map)
        return h, grad

    def height_offset(self, xy_surface: np.ndarray) -> np.ndarray | float:
        """Height of the surface above its nominal plane [m] (negative in a depression).

        Args:
            xy_surface: One point ``(2,)`` or many ``(N, 2)`` [m] in the surface frame.

        Returns:
            A float for one point, ``(N,)`` otherwise.
        """
        xy = np.asarray(xy_surface, dtype=float)
        h, _ = self.height_and_gradient(xy.reshape(-1, xy.shape[-1]))
        return float(h[0]) if xy.ndim == 1 else h

    # --- stiffness ---------------------------------------------------------------------------

    def base_stiffness(self, t: float) -> float:
        """Stiffness outside every region at time t [N/m]."""
        if self._stiffness_schedule is None:
            return float(self.spec.stiffness)
        return self._stiffness_schedule.value(t)  # type: ignore[return-value]

    def stiffness_at(self, xy_surface: np.ndarray, t: float) -> np.ndarray | float:
        """Contact stiffness K_e [N/m] at points of the surface frame at time t [s].

        Args:
            xy_surface: One point ``(2,)`` or many ``(N, 2)`` [m] (extra columns ignored).
            t: Time [s].

        Returns:
            A float for one point, ``(N,)`` otherwise.
        """
        xy = np.asarray(xy_surface, dtype=float)
        pts = xy.reshape(-1, xy.shape[-1])
        k = self._stiffness_points(pts, t)
        return float(k[0]) if xy.ndim == 1 else k

    def _stiffness_points(self, xy: np.ndarray, t: float) -> np.ndarray:
        k = np.full(xy.shape[0], self.base_stiffness(t))
        if self._regions:
            x, y = xy[:, 0], xy[:, 1]
            for x0, x1, y0, y1, k_region in self._regions:
                inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
                k[inside] = k_region
        return k


# --------------------------------------------------------------------------------------------------
# Obstacles
# --------------------------------------------------------------------------------------------------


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
        self.cos_yaw = math.cos(spec.yaw)
        self.sin_yaw = math.sin(spec.yaw)
        # Columns: local (u, w) = xy_rel @ rot_surface_to_local.
        self.rot_surface_to_local = np.array(
            [[self.cos_yaw, -self.sin_yaw], [self.sin_yaw, self.cos_yaw]]
        )
        self.half_size_arr = np.array(self.half_size)
        self.has_yaw = spec.yaw != 0.0
        self._center_local = self._center @ self.rot_surface_to_local
        self.bounding_radius = math.hypot(*self.half_size)
        self.stiffness = float(spec.stiffness)
        self.damping = float(spec.damping)
        self._zero2 = np.zeros(2)

    def active(self, t: float) -> bool:
        """Whether the obstacle exists at time t [s] (``appear_at <= t < disappear_at``)."""
        s = self.spec
        return (s.appear_at is None or t >= s.appear_at) and (
            s.disappear_at is None or t < s.disappear_at
        )

    def center(self, t: float) -> np.ndarray:
        """Centre [x, y] of the footprint in the surface frame at time t [m]."""
        return self._center.copy() if self._schedule is None else self._schedule.value(t)

    def center_local(self, t: float) -> np.ndarray:
        """Centre in box-aligned axes, ``center(t) @ rot_surface_to_local`` [m] (may be shared)."""
        if self._schedule is None:
            return self._center_local
        return self._schedule.value(t) @ self.rot_surface_to_local

    def center_rate(self, t: float) -> np.ndarray:
        """Velocity [m/s] of the centre in the surface frame at time t."""
        return self._zero2 if self._schedule is None else self._schedule.rate(t)

    def corners_in_surface(self, t: float) -> np.ndarray:
        """Footprint corners ``(4, 2)`` in the surface frame [m] (for plotting)."""
        hx, hy = self.half_size
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return local @ self.rot_surface_to_local.T + self.center(t)


# --------------------------------------------------------------------------------------------------
# Tool geometry
# --------------------------------------------------------------------------------------------------


class ToolGeometry:
    r"""Contact points of the tool, in the TOOL frame.

    Flat tool (face ``a x b`` = ``size_x x size_y`` in the tool's ``z = 0`` plane): an ``n x n``
    tensor Gauss-Legendre grid, points :math:`(\tfrac a2 \xi_i, \tfrac b2 \xi_j, 0)` with weights
    :math:`w_{ij} = W_i W_j / 4` (:math:`\sum w_{ij} = 1`). Gauss-Legendre of order ``n >= 2``
    integrates polynomials up to degree ``2n - 1`` exactly, so the discrete zeroth, first and second
    moments equal those of the continuous face: :math:`\sum w x^2 = a^2/12`,
    :math:`\sum w y^2 = b^2/12`, :math:`\sum w x y = 0`. With the whole face in contact a flat
    press gives exactly ``K_e * delta`` and a tilted press gives exactly the continuous face's force
    and torque (the pressure is linear in position). Gauss points lie inside the face, so partial
    contact near an edge is resolved only to about ``a / n``.

    Side points (obstacle contact): ``side_points_per_edge`` points along each edge of the face
    perimeter, corners shared, at mid-thickness ``z = -thickness / 2``. Trapezoid weights per edge,
    normalised so the points of one edge sum to 1 (corners ``1 / (2 (m - 1))``, others
    ``1 / (m - 1)``): a full edge flush against an obstacle face at depth ``e`` gets exactly
    ``stiffness * e``.

    Ball tool (radius ``r``): the tool origin is the tip, the centre is at ``(0, 0, -r)``; the
    single face point is the sphere's lowest point along the surface normal, ``c - r n`` (it
    depends on the orientation, see :meth:`face_points_for`), weight 1. Side points:
    ``ring_points`` points on the equator (``z = -r``), weight 1 each.
    """

    def __init__(self, spec: ToolShapeSpec | dict) -> None:
        if not isinstance(spec, ToolShapeSpec):
            spec = ToolShapeSpec.model_validate(spec)
        self.spec = spec
        self.kind = spec.kind
        if spec.kind == "flat":
            a, b = float(spec.size_x), float(spec.size_y)  # type: ignore[arg-type]
            xi, wi = np.polynomial.legendre.leggauss(spec.grid)
            gx, gy = np.meshgrid(0.5 * a * xi, 0.5 * b * xi, indexing="ij")
            gw = np.outer(wi, wi) / 4.0
            self.face_points_in_tool = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
            self.face_weights = gw.ravel()
            m = spec.side_points_per_edge
            s = np.linspace(-1.0, 1.0, m)[:-1]  # each edge without its end corner
            corners = np.array([[1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
            pts, wts = [], []
            for k in range(4):
                c0, c1 = corners[k], corners[(k + 1) % 4]
                for j, sj in enumerate(s):
                    pts.append(c0 + 0.5 * (sj + 1.0) * (c1 - c0))
                    wts.append(0.5 / (m - 1) if j == 0 else 1.0 / (m - 1))
            side = np.array(pts) * [0.5 * a, 0.5 * b]
            self.side_points_in_tool = np.column_stack(
                [side, np.full(len(side), -0.5 * spec.thickness)]
            )
            self.side_weights = np.array(wts)
            self.radius = None
            self.ball_center_in_tool = None
            self.bounding_radius = 0.5 * math.hypot(a, b)
        else:
            r = float(spec.radius)  # type: ignore[arg-type]
            self.radius = r
            self.ball_center_in_tool = np.array([0.0, 0.0, -r])
            self.face_points_in_tool = np.zeros((1, 3))
            self.face_weights = np.ones(1)
            ang = np.linspace(0.0, 2.0 * np.pi, spec.ring_points, endpoint=False)
            self.side_points_in_tool = np.column_stack(
                [r * np.cos(ang), r * np.sin(ang), np.full(ang.size, -r)]
            )
            self.side_weights = np.ones(ang.size)
            self.bounding_radius = r
        for arr in (
            self.face_points_in_tool,
            self.face_weights,
            self.side_points_in_tool,
            self.side_weights,
        ):
            arr.setflags(write=False)

    @property
    def n_face(self) -> int:
        """Number of face contact points."""
        return self.face_points_in_tool.shape[0]

    @property
    def n_side(self) -> int:
        """Number of side (obstacle) points."""
        return self.side_points_in_tool.shape[0]

    def face_points_for(self, R_tool_to_surface: np.ndarray) -> np.ndarray:
        """Face contact points ``(N, 3)`` in the tool frame [m] for a tool orientation.

        Fixed for the flat tool; for the ball the lowest point along the surface normal.
        """
        if self.kind == "flat":
            return self.face_points_in_tool.copy()
        normal_in_tool = np.asarray(R_tool_to_surface)[2, :]
        return (self.ball_center_in_tool - self.radius * normal_in_tool)[None, :]

    def face_second_moments(self) -> tuple[float, float, float]:
        """Weighted discrete moments ``(sum w x^2, sum w y^2, sum w x y)`` of the face [m^2]."""
        x, y = self.face_points_in_tool[:, 0], self.face_points_in_tool[:, 1]
        w = self.face_weights
        return float(w @ (x * x)), float(w @ (y * y)), float(w @ (x * y))


# --------------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------------

# wrench_tool = _SELECT @ H.ravel() with H = [P^T F_tool; sum F_tool] (4 x 3), P the tool-frame
# points: sum p x f = (S[1,2] - S[2,1], S[2,0] - S[0,2], S[0,1] - S[1,0]) with S = P^T F.
_SELECT = np.zeros((6, 12))
_SELECT[0, 9] = _SELECT[1, 10] = _SELECT[2, 11] = 1.0
_SELECT[3, 5], _SELECT[3, 7] = 1.0, -1.0
_SELECT[4, 6], _SELECT[4, 2] = 1.0, -1.0
_SELECT[5, 1], _SELECT[5, 3] = 1.0, -1.0
_ZERO = np.zeros(())  # 0-d constants: numpy broadcasts them faster than Python floats


class ContactResult:
    """Contact forces of one :meth:`ContactModel.compute`; its arrays are fresh and owned by it.

    Built by :class:`ContactModel` only. The per-point arrays and the friction/obstacle totals are
    computed on first access.

    Attributes:
        t: Time [s].
        wrench_world: ``[F; tau]`` (6,) on the tool about the tool origin, world axes [N], [N m].
        wrench_tool: Same wrench in tool axes [N], [N m] (pressing: ``F_z = -force_normal``).
        force_normal: Total normal contact force (sum over the face points) [N], >= 0.
        penetration: Signed penetration (N,) of the face points [m] (> 0 in contact, < 0 gap).
        elastic_energy: Sum of ``1/2 k_i delta_i^2`` over surface and obstacle contacts [J].
        obstacle_touched: One bool per obstacle of the model (in its order).
    """

    __slots__ = (
        "_R_surface_to_world",
        "_R_tool_to_world",
        "_forces_surface",
        "_friction_coef",
        "_n_face",
        "_p_surface_in_world",
        "_p_tool_in_world",
        "_points_surface",
        "_side_points_tool",
        "elastic_energy",
        "force_normal",
        "obstacle_touched",
        "penetration",
        "t",
        "wrench_tool",
        "wrench_world",
    )

    def __init__(
        self,
        t: float,
        wrench_world: np.ndarray,
        wrench_tool: np.ndarray,
        force_normal: float,
        penetration: np.ndarray,
        elastic_energy: float,
        obstacle_touched: tuple[bool, ...],
        forces_surface: np.ndarray,
        points_surface: np.ndarray,
        friction_coef: np.ndarray,
        side_points_tool: np.ndarray,
        R_surface_to_world: np.ndarray,
        p_surface_in_world: np.ndarray,
        R_tool_to_world: np.ndarray,
        p_tool_in_world: np.ndarray,
    ) -> None:
        self.t = t
        self.wrench_world = wrench_world
        self.wrench_tool = wrench_tool
        self.force_normal = force_normal
        self.penetration = penetration
        self.elastic_energy = elastic_energy
        self.obstacle_touched = obstacle_touched
        self._forces_surface = forces_surface
        self._points_surface = points_surface
        self._n_face = penetration.shape[0]
        self._friction_coef = friction_coef
        self._side_points_tool = side_points_tool
        self._R_surface_to_world = R_surface_to_world
        self._p_surface_in_world = p_surface_in_world
        self._R_tool_to_world = R_tool_to_world
        self._p_tool_in_world = p_tool_in_world

    @property
    def force_world(self) -> np.ndarray:
        """Total force on the tool in world [N]."""
        return self.wrench_world[:3]

    @property
    def torque_world(self) -> np.ndarray:
        """Total torque on the tool about the tool origin, world axes [N m]."""
        return self.wrench_world[3:]

    @property
    def force_tool(self) -> np.ndarray:
        """Total force on the tool in tool axes [N]."""
        return self.wrench_tool[:3]

    @property
    def torque_tool(self) -> np.ndarray:
        """Total torque on the tool about the tool origin, tool axes [N m]."""
        return self.wrench_tool[3:]

    @property
    def force_friction_world(self) -> np.ndarray:
        """Total tangential friction force on the tool in world [N]."""
        xy = self._friction_coef @ self._points_surface[: self._n_face, 3:5]
        return self._R_surface_to_world[:, :2] @ xy

    @property
    def force_obstacle_world(self) -> np.ndarray:
        """Total lateral obstacle force on the tool in world [N]."""
        if self._forces_surface.shape[0] == self._n_face:
            return np.zeros(3)
        xy = self._forces_surface[self._n_face :, :2].sum(axis=0)
        return self._R_surface_to_world[:, :2] @ xy

    @property
    def force_obstacle_tool(self) -> np.ndarray:
        """Total lateral obstacle force in tool axes [N] (Solanes F_x, F_y)."""
        return self._R_tool_to_world.T @ self.force_obstacle_world

    @property
    def in_contact(self) -> bool:
        """True if any face point penetrates the surface."""
        return bool(np.any(self.penetration > 0.0))

    @property
    def point_forces_world(self) -> np.ndarray:
        """Force on the tool at each face point ``(N, 3)`` in world [N]."""
        return self._forces_surface[: self._n_face] @ self._R_surface_to_world.T

    @property
    def points_in_world(self) -> np.ndarray:
        """Face contact points ``(N, 3)`` in world [m]."""
        pts = self._points_surface[: self._n_face, :3]
        return pts @ self._R_surface_to_world.T + self._p_surface_in_world

    @property
    def side_forces_world(self) -> np.ndarray:
        """Obstacle force on the tool at each side point ``(M, 3)`` in world [N]."""
        if self._forces_surface.shape[0] == self._n_face:
            return np.zeros((self._side_points_tool.shape[0], 3))
        return self._forces_surface[self._n_face :] @ self._R_surface_to_world.T

    @property
    def side_points_in_world(self) -> np.ndarray:
        """Side points ``(M, 3)`` in world [m]."""
        return self._side_points_tool @ self._R_tool_to_world.T + self._p_tool_in_world


# --------------------------------------------------------------------------------------------------
# Contact model
# --------------------------------------------------------------------------------------------------


class ContactModel:
    """Penalty contact of a tool with a surface and its obstacles (see the module docstring).

    Args:
        surface: The surface (or its spec).
        tool: The tool geometry (or its shape spec).
        obstacles: Obstacles (or their specs); ``obstacle_touched`` follows this order.
    """

    def __init__(
        self,
        surface: Surface | SurfaceSpec | dict,
        tool: ToolGeometry | ToolShapeSpec | dict,
        obstacles: Sequence[Obstacle | ObstacleSpec | dict] = (),
    ) -> None:
        self.surface = surface if isinstance(surface, Surface) else Surface(surface)
        self.tool = tool if isinstance(tool, ToolGeometry) else ToolGeometry(tool)
        self.obstacles = [o if isinstance(o, Obstacle) else Obstacle(o) for o in obstacles]
        tool_g, surf = self.tool, self.surface
        self._n_face = tool_g.n_face
        self._is_ball = tool_g.kind == "ball"
        pts = np.vstack([tool_g.face_points_in_tool, tool_g.side_points_in_tool])
        # Homogeneous points [P, 1], face rows first, then side rows, and their transposes.
        self._P_h_all = np.column_stack([pts, np.ones(pts.shape[0])])
        self._P_h_face = self._P_h_all[: self._n_face]
        self._P_side = np.array(tool_g.side_points_in_tool)
        self._P_side.setflags(write=False)
        self._w_face = np.array(tool_g.face_weights)
        self._w_side = np.array(tool_g.side_weights)
        # Side-point reach from the tool origin, for a cheap obstacle proximity test [m].
        self._side_reach = float(np.max(np.linalg.norm(self._P_side, axis=1)))
        # Work buffers (never handed out).
        self._A = np.zeros((4, 6))
        self._B = np.zeros((3, 6))
        self._B[:, :3] = np.eye(3)
        self._eps2 = np.array(surf.friction_velocity_eps**2)
        self._neg_mu = np.array(-surf.mu)
        self._kw_const = surf.base_stiffness(0.0) * self._w_face
        self._dw_const = surf.damping * self._w_face
        self._has_damping = surf.damping > 0.0
        self._no_touch = (False,) * len(self.obstacles)
        self._obs_kw = [obs.stiffness * self._w_side for obs in self.obstacles]
        self._obs_dw = [obs.damping * self._w_side for obs in self.obstacles]
        # Static surface: cache its pose; identity orientation skips the rotations.
        R_sw, p_sw, _, _ = surf.state(0.0)
        self._R_sw = R_sw
        self._R_ws = np.ascontiguousarray(R_sw.T)
        self._p_sw = p_sw
        self._surface_axes_are_world = surf.is_static and bool(np.array_equal(R_sw, np.eye(3)))

    @property
    def n_obstacles(self) -> int:
        """Number of obstacles."""
        return len(self.obstacles)

    def compute(
        self,
        t: float,
        R_tool_to_world: np.ndarray,
        p_tool_in_world: np.ndarray,
        v_tool_origin_world: np.ndarray,
        w_tool_world: np.ndarray,
    ) -> ContactResult:
        """Contact forces on the tool at time t.

        Args:
            t: Time [s] (for surface, stiffness and obstacle schedules).
            R_tool_to_world: Tool orientation (3, 3).
            p_tool_in_world: Tool-frame origin in world (3,) [m].
            v_tool_origin_world: Linear velocity of the tool origin in world (3,) [m/s].
            w_tool_world: Angular velocity of the tool in world axes (3,) [rad/s].

        Returns:
            The :class:`ContactResult` (wrench about the tool origin in world and tool axes).
        """
        R = np.asarray(R_tool_to_world, dtype=float)
        p = np.asarray(p_tool_in_world, dtype=float)
        v = np.asarray(v_tool_origin_world, dtype=float)
        w = np.asarray(w_tool_world, dtype=float)
        surf = self.surface
        dot = np.dot

        # ---- tool state in the surface frame ------------------------------------------------
        # o: tool origin, a: its velocity relative to the surface material point at the same place,
        # wr: relative angular velocity, R_ts: tool -> surface; all in surface axes.
        if surf.is_static:
            R_sw, p_sw = self._R_sw, self._p_sw
            if self._surface_axes_are_world:
                o, a, wr, R_ts = p - p_sw, v, w, R
            else:
                R_ws = self._R_ws
                o = dot(R_ws, p - p_sw)
                a = dot(R_ws, v)
                wr = dot(R_ws, w)
                R_ts = dot(R_ws, R)
        else:
            R_sw, p_sw, v_sw, w_sw = surf.state(t)
            R_ws = R_sw.T
            dp = p - p_sw
            o = dot(R_ws, dp)
            a = dot(R_ws, v - v_sw - _cross3(w_sw, dp))
            wr = dot(R_ws, w - w_sw)
            R_ts = dot(R_ws, R)
        # A maps homogeneous tool points [P, 1] to [position, relative velocity] (surface frame):
        # x = R_ts P + o,  xdot = a + wr x (R_ts P) = a + (R_ts P) @ (-skew(wr))^T ... as rows:
        # [P, 1] @ [[R_ts^T, R_ts^T (-skew(wr))], [o, a]].
        wx, wy, wz = wr.tolist()
        B = self._B
        B[:, 3:] = ((0.0, wz, -wy), (-wz, 0.0, wx), (wy, -wx, 0.0))
        A = self._A
        dot(R_ts.T, B, out=A[:3])
        A[3, :3] = o
        A[3, 3:] = a

        near = self._near_obstacles(t, o) if self.obstacles else ()
        P_h = self._P_h_all if near else self._P_h_face
        if self._is_ball:
            P_h[0, :3] = self.tool.ball_center_in_tool - self.tool.radius * R_ts[2]
        X = dot(P_h, A)  # (N[+M], 6): [x, y, z, xdot, ydot, zdot] in the surface frame
        n = self._n_face
        Xf = X[:n]

        # ---- normal force -------------------------------------------------------------------
        zf = Xf[:, 2]
        if surf.has_defects:
            h, grad = surf.height_and_gradient(Xf)
            pen = h - zf
        else:
            grad = None
            pen = np.negative(zf)
        kw = (
            self._kw_const
            if surf.has_constant_stiffness
            else surf._stiffness_points(Xf, t) * self._w_face
        )
        pen_pos = np.maximum(pen, _ZERO)
        k_pen = kw * pen_pos
        energy = 0.5 * float(dot(k_pen, pen_pos))
        if self._has_damping:
            pen_rate = np.negative(Xf[:, 5])
            if grad is not None:
                pen_rate += grad[:, 0] * Xf[:, 3] + grad[:, 1] * Xf[:, 4]
            fn = self._dw_const * pen_rate
            fn += k_pen
            np.maximum(fn, _ZERO, out=fn)
            fn[pen <= 0.0] = 0.0
        else:
            fn = k_pen

        # ---- friction: f_t = -mu fn v_t / sqrt(|v_t|^2 + v_eps^2) ----------------------------
        vx = Xf[:, 3]
        vy = Xf[:, 4]
        speed = vx * vx
        speed += vy * vy
        speed += self._eps2
        np.sqrt(speed, out=speed)
        coef = fn * self._neg_mu
        coef /= speed
        F_s = np.empty((X.shape[0], 3))  # forces on the tool, surface axes
        np.multiply(coef, vx, out=F_s[:n, 0])
        np.multiply(coef, vy, out=F_s[:n, 1])
        F_s[:n, 2] = fn
        if grad is not None:  # normal of the defect surface (-h_x, -h_y, 1)
            F_s[:n, 0] -= fn * grad[:, 0]
            F_s[:n, 1] -= fn * grad[:, 1]

        # ---- obstacles ----------------------------------------------------------------------
        if near:
            z_top = float(o[2]) + self._side_reach
            touched, e_obs = self._obstacle_forces(t, X[n:], F_s[n:], near, z_top)
            energy += e_obs
        else:
            touched = self._no_touch

        # ---- wrench about the tool origin ---------------------------------------------------
        # G = P_h^T F_s = [sum P_i F_i^T; sum F_i^T]; times R_ts turns the forces into tool axes.
        G = dot(P_h.T, F_s)
        wrench_tool = dot(_SELECT, dot(G, R_ts).ravel())
        wrench_world = dot(wrench_tool.reshape(2, 3), R.T).ravel()
        force_normal = float(G[-1, 2]) if grad is None and not near else float(fn.sum())

        return ContactResult(
            t,
            wrench_world,
            wrench_tool,
            force_normal,
            pen,
            energy,
            touched,
            F_s,
            X,
            coef,
            self._P_side,
            R_sw,
            p_sw,
            R,
            p,
        )

    def _near_obstacles(self, t: float, o_surface: np.ndarray) -> tuple[int, ...]:
        """Indices of active obstacles whose box may hold a side point (cheap bound test)."""
        ox, oy, oz = o_surface.tolist()
        reach = self._side_reach
        near = []
        for j, obs in enumerate(self.obstacles):
            if not obs.active(t) or oz - reach >= obs.height:
                continue
            cx, cy = obs.center(t).tolist()
            if math.hypot(ox - cx, oy - cy) < obs.bounding_radius + reach:
                near.append(j)
        return tuple(near)

    def _obstacle_forces(
        self,
        t: float,
        X_side: np.ndarray,
        F_side: np.ndarray,
        near: Sequence[int],
        z_top: float,
    ) -> tuple[tuple[bool, ...], float]:
        """Fill ``F_side`` (surface axes) with the obstacle forces on the side points.

        Args:
            t: Time [s].
            X_side: Side points ``[x, y, z, xdot, ydot, zdot]`` in the surface frame.
            F_side: Output ``(M, 3)`` forces on the side points, surface axes [N].
            near: Indices of the obstacles to test.
            z_top: Upper bound of the side points' heights in the surface frame [m].

        Returns:
            Touched flags (all obstacles) and the obstacle elastic energy [J].
        """
        touched = [False] * len(self.obstacles)
        energy = 0.0
        f_xy = None
        xy = X_side[:, :2]
        for j in near:
            obs = self.obstacles[j]
            if obs.has_yaw:
                local = np.dot(xy, obs.rot_surface_to_local)  # (M, 2): along the box axes
                local -= obs.center_local(t)
            else:
                local = xy - obs.center_local(t)
            depth2 = obs.half_size_arr - np.abs(local)  # distance behind the +-u and +-w faces
            depth = np.minimum(depth2[:, 0], depth2[:, 1])  # behind the nearest side face
            if z_top < obs.height:  # every side point is below the top
                np.maximum(depth, _ZERO, out=depth)
            else:
                inside = depth > 0.0
                inside &= X_side[:, 2] < obs.height
                depth = np.where(inside, depth, _ZERO)
            f = depth * self._obs_kw[j]  # per side point [N]
            e = 0.5 * float(np.dot(f, depth))
            if e == 0.0:  # no side point inside (depths are >= 0, weights > 0)
                continue
            touched[j] = True
            energy += e
            # Outward normal of the nearest face in box axes: (+-1, 0) or (0, +-1).
            normal = np.copysign(depth2 < depth2[:, ::-1], local)
            if obs.has_yaw:
                normal = np.dot(normal, obs.rot_surface_to_local.T)
            if obs.damping > 0.0:
                v_rel = X_side[:, 3:5] - obs.center_rate(t)
                depth_rate = np.einsum("ij,ij->i", normal, v_rel)
                np.negative(depth_rate, out=depth_rate)
                depth_rate *= depth > 0.0
                f += depth_rate * self._obs_dw[j]
                np.maximum(f, _ZERO, out=f)
            normal *= f[:, None]
            f_xy = normal if f_xy is None else f_xy + normal
        if f_xy is None:
            F_side[:] = 0.0
        else:
            F_side[:, :2] = f_xy
            F_side[:, 2] = 0.0
        return tuple(touched), energy


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (faster than ``np.cross`` for one pair)."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    return np.array((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx))
