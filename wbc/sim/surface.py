r"""The contact surface: a plane with pose and stiffness schedules, stiffness regions and defects.

Frames and conventions
----------------------
* World: Z up. SI units everywhere: [m], [s], [N/m], [rad].
* Surface frame ``s``: origin on the nominal plane, Z along the **outward** surface normal. Its
  pose in world is ``position`` / ``rpy`` in the URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``
  (:func:`wbc.rpy.rotation_from_urdf_rpy`, not the Solanes angles of :mod:`wbc.rpy`) plus optional
  translation and tilt schedules (Solanes 7.3), see :class:`SurfaceSpec`.
* The surface height above the nominal plane is the defect profile :math:`h(x, y)` [m] (negative
  in a depression), a sum of raised-cosine windows (:class:`DefectSpec`): depressions, bumps and
  tilted patches (a plane of slope ``slope`` [m/m] through the centre, faded out at the edges).
* The contact stiffness :math:`K_e` [N/m] is constant or scheduled in time, and replaced inside
  axis-aligned rectangles of the surface frame (:class:`StiffnessRegionSpec`, Solanes 6.5).

Limits: the plane is unbounded; stiffness regions are sharp (a point crossing a region boundary
sees a step in stiffness). The contact law that uses the surface is in :mod:`wbc.sim.contact`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from wbc.declaration import Declaration
from wbc.rpy import omega_world_from_urdf_rpy_rate, planar_rotation, rotation_from_urdf_rpy
from wbc.sim.schedule import Schedule, ScheduleSpec, check_schedule_dim
from wbc.sim.sheet import sheet_spring

__all__ = ["DefectSpec", "StiffnessRegionSpec", "Surface", "SurfaceSpec"]

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]

MAX_PATCHES = 100
"""Most stiffness regions, and most defects, of a surface (each is evaluated every plant step)."""


# --------------------------------------------------------------------------------------------------
# Specs
# --------------------------------------------------------------------------------------------------


class DefectSpec(Declaration):
    r"""A local depression, bump or tilted patch of the surface (Gierlak's 1 mm depression).

    The profile is a separable product of raised-cosine windows, C1 everywhere:

    .. math::  h(u, w) = \pm A\, s_L(u)\, s_W(w), \quad
               s(x) = \tfrac12 \bigl(1 + \cos(\pi r)\bigr),\;
               r = \operatorname{clip}\bigl((|x| - (\tfrac{L}{2} - f)) / f, 0, 1\bigr),

    with ``u`` along ``direction`` and ``w`` across it, measured from ``center``. The footprint on
    the surface is ``length x width``; the flat bottom (or top) is
    ``(length - 2 flank) x (width - 2 flank)``.

    A ``tilt`` is a patch of the surface that is a plane tilted about the patch's centre line
    (the ``w`` axis) instead of a step, faded out by the same windows:

    .. math::  h(u, w) = g\, u\, s_L(u)\, s_W(w),

    ``g = slope`` [m/m], so inside ``(length - 2 flank) x (width - 2 flank)`` the surface is the
    plane ``h = g u`` (rising along ``direction`` for ``g > 0``), heights ``|g| (L/2 - f)`` at its
    ends; across the flanks it returns to the nominal plane.
    """

    kind: Literal["depression", "bump", "tilt"] = Field(
        description="depression (h < 0), bump (h > 0) or tilt (a tilted plane patch)."
    )
    center: Vec2 = Field(description="Centre [x, y] of the defect in the surface frame [m].")
    length: float = Field(gt=0, description="Overall extent along `direction` [m].")
    width: float = Field(gt=0, description="Overall extent across `direction` [m].")
    direction: float = Field(
        0.0, description="Angle of the length axis from the surface X axis, about surface Z [rad]."
    )
    depth: float | None = Field(None, gt=0, description="Depth of a depression [m].")
    height: float | None = Field(None, gt=0, description="Height of a bump [m].")
    slope: float | None = Field(
        None,
        ge=-0.5,
        le=0.5,
        description="Slope of a tilt along `direction` [m/m] (rise per metre; small: |g| <= 0.5).",
    )
    flank: float = Field(
        gt=0, description="Length of the raised-cosine transition at each edge [m]."
    )

    @model_validator(mode="after")
    def _check(self) -> DefectSpec:
        given = {"depth": self.depth, "height": self.height, "slope": self.slope}
        needed = {"depression": "depth", "bump": "height", "tilt": "slope"}[self.kind]
        others = [k for k in given if k != needed]
        if given[needed] is None or any(given[k] is not None for k in others):
            unit = "[m/m]" if needed == "slope" else "[m]"
            no = "`, `".join(others)
            raise ValueError(f"a {self.kind} needs `{needed}` {unit} (and no `{no}`)")
        if self.kind == "tilt" and self.slope == 0.0:
            raise ValueError("a tilt needs a slope other than 0 [m/m]")
        if 2.0 * self.flank > min(self.length, self.width):
            raise ValueError(
                f"flank {self.flank} m is too long: 2*flank must be <= min(length, width) = "
                f"{min(self.length, self.width)} m"
            )
        return self

    @property
    def amplitude(self) -> float:
        """Signed height of the flat part [m]: ``-depth``, ``+height``, a tilt's upper end.

        A tilt's is ``slope (length / 2 - flank)``.
        """
        if self.kind == "tilt":
            return self.slope * (0.5 * self.length - self.flank)  # type: ignore[operator]
        return -self.depth if self.kind == "depression" else self.height  # type: ignore[operator]


class StiffnessRegionSpec(Declaration):
    """Axis-aligned rectangle of the surface frame with its own stiffness (Solanes 6.5 soft object).

    The region's stiffness replaces the surface's (scheduled) stiffness inside the rectangle; where
    regions overlap, the last one listed wins.
    """

    x_range: Vec2 = Field(description="[x_min, x_max] in the surface frame [m].")
    y_range: Vec2 = Field(description="[y_min, y_max] in the surface frame [m].")
    stiffness: float = Field(gt=0, description="Contact stiffness inside the region [N/m].")

    @model_validator(mode="after")
    def _check(self) -> StiffnessRegionSpec:
        for name, (lo, hi) in (("x_range", self.x_range), ("y_range", self.y_range)):
            if not lo < hi:
                raise ValueError(f"{name} must be [min, max] with min < max [m], got [{lo}, {hi}]")
        return self


class SurfaceSpec(Declaration):
    """The surface: a plane with pose schedules, stiffness (schedule, regions), friction, defects.

    The plane is unbounded.
    """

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
        default_factory=list,
        max_length=MAX_PATCHES,
        description="Rectangles with their own stiffness [N/m].",
    )
    local_stiffness: float | None = Field(
        None,
        gt=0,
        description=(
            "Stiffness k_l [N/m] of the layer under the tool face, above `stiffness`: the surface "
            "is then a sheet on a spring K_s = K_e k_l / (k_l - K_e) under that layer "
            "(wbc.sim.sheet), so a face pressed flat still meets K_e while a tilted one meets "
            "k_l (rotational stiffness k_l a^2 / 12 for a square face of side a). None: every "
            "face point on its own spring K_e w_i."
        ),
    )
    damping: float = Field(0.0, ge=0, description="Contact damping D_e [N s/m].")
    mu: float = Field(0.04, ge=0, description="Coulomb friction coefficient [-] (Gierlak: 0.04).")
    friction_velocity_eps: float = Field(
        1.0e-3, gt=0, description="Friction regularisation velocity v_eps [m/s]."
    )
    defects: list[DefectSpec] = Field(
        default_factory=list,
        max_length=MAX_PATCHES,
        description="Depressions and bumps (heights [m]).",
    )

    @model_validator(mode="after")
    def _check(self) -> SurfaceSpec:
        check_schedule_dim(self.translation_schedule, 3, "translation_schedule")
        check_schedule_dim(self.tilt_schedule, 3, "tilt_schedule")
        check_schedule_dim(self.stiffness_schedule, None, "stiffness_schedule")
        if self.stiffness_schedule is not None:
            for i, key in enumerate(self.stiffness_schedule.root):
                if not key.value > 0:  # type: ignore[operator]
                    raise ValueError(f"stiffness_schedule key {i}: stiffness must be > 0 [N/m]")
        if self.local_stiffness is not None:
            if self.stiffness_schedule is not None or self.regions:
                raise ValueError(
                    "local_stiffness needs one surface stiffness: it cannot be combined with "
                    "stiffness_schedule or regions"
                )
            if not self.local_stiffness > self.stiffness:
                raise ValueError(
                    f"local_stiffness ({self.local_stiffness:g} N/m) must be above stiffness "
                    f"({self.stiffness:g} N/m): the sheet's spring is in series with it"
                )
        return self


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
        self.local_stiffness = spec.local_stiffness
        """k_l [N/m] of the layer on a sheet (:mod:`wbc.sim.sheet`), or None (Winkler)."""
        self.sheet_stiffness = (
            None if spec.local_stiffness is None
            else sheet_spring(float(spec.stiffness), float(spec.local_stiffness))
        )  # fmt: skip
        """K_s [N/m] of the sheet's support, or None."""
        self.friction_velocity_eps = float(spec.friction_velocity_eps)

        # Static pose cache.
        self._R_static = rotation_from_urdf_rpy(self._rpy)
        self._rpy_list = self._rpy.tolist()
        self._position_list = self._position.tolist()
        self._zero3 = np.zeros(3)

        # Defects, vectorised: column 2d of `local = xy @ rot - off` is u (along the length of
        # defect d), column 2d + 1 is w (across); the windows act column-wise.
        d = [df for df in spec.defects if df.kind != "tilt"]
        nd = len(d)
        rot = np.zeros((2, 2 * nd))
        off = np.zeros(2 * nd)
        half = np.zeros(2 * nd)
        flank = np.ones(2 * nd)
        amp = np.zeros(nd)
        for i, df in enumerate(d):
            rot[:, 2 * i : 2 * i + 2] = planar_rotation(df.direction)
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
        self._def_grad_map = rot.T * np.repeat(amp, 2)[:, None]  # (2D, 2)
        self._tilts = [
            (planar_rotation(df.direction), np.array(df.center, dtype=float), df)
            for df in spec.defects
            if df.kind == "tilt"
        ]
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
            R = rotation_from_urdf_rpy(rpy)
            w = omega_world_from_urdf_rpy_rate(rpy, rpy_rate)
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
        if self._tilts:
            return self._with_tilts(xy)
        return self._windowed(xy)

    def _windowed(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height [m] and gradient [-] of the depressions and bumps at points ``(N, 2)`` [m]."""
        if self._def_amp.shape[0] == 0:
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
        dwin.reshape(-1, nd, 2)[...] *= win3[:, :, ::-1]  # [ds(u) s(w), s(u) ds(w)] per defect
        grad = np.dot(dwin, self._def_grad_map)
        return h, grad

    def _with_tilts(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Height [m] and gradient [-] of every defect, the tilted patches included.

        A tilt adds :math:`g\, u\, s_L(u)\, s_W(w)`; its gradient in ``(u, w)`` is
        :math:`g\,(s_L + u\, s_L')\, s_W` and :math:`g\, u\, s_L\, s_W'`, rotated into the
        surface frame by the defect's direction.
        """
        h, grad = self._windowed(xy)
        for rot, center, df in self._tilts:
            local = (xy - center) @ rot  # columns u (along), w (across) [m]
            half = np.array([0.5 * df.length, 0.5 * df.width])
            scale = np.pi / df.flank  # [rad/m]
            phi = np.clip((np.abs(local) - (half - df.flank)) * scale, 0.0, np.pi)
            win = 0.5 * (1.0 + np.cos(phi))
            dwin = -0.5 * scale * np.sin(phi) * np.sign(local)  # [1/m]
            u, s_u, s_w = local[:, 0], win[:, 0], win[:, 1]
            g = float(df.slope)  # type: ignore[arg-type]
            h = h + g * u * s_u * s_w
            grad_local = np.column_stack(
                [g * (s_u + u * dwin[:, 0]) * s_w, g * u * s_u * dwin[:, 1]]
            )
            grad = grad + grad_local @ rot.T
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
        k = self.stiffness_at_points(pts, t)
        return float(k[0]) if xy.ndim == 1 else k

    def stiffness_at_points(self, xy: np.ndarray, t: float) -> np.ndarray:
        """Contact stiffness K_e [N/m] at points ``(N, >=2)`` of the surface frame [m] at t [s].

        The fast path of :meth:`stiffness_at` (no reshaping); returns a new ``(N,)`` array.
        """
        k = np.full(xy.shape[0], self.base_stiffness(t))
        if self._regions:
            x, y = xy[:, 0], xy[:, 1]
            for x0, x1, y0, y1, k_region in self._regions:
                inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
                k[inside] = k_region
        return k
