r"""The contact surface: a plane with pose and stiffness schedules, stiffness regions and defects.

Frames and conventions
----------------------
* World: Z up. SI units everywhere: [m], [s], [N/m], [rad].
* Surface frame ``s``: origin on the nominal plane, Z along the **outward** surface normal. Its
  pose in world is ``position`` / ``rpy`` in the URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)``
  (:func:`wbc.model.rpy.rotation_from_urdf_rpy`, not the Solanes angles of
  :mod:`wbc.model.rpy`) plus optional translation and tilt schedules (Solanes 7.3), see
  :class:`SurfaceSpec`.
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

from wbc.core.declaration import Declaration
from wbc.model.rpy import rotation_from_urdf_rpy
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
        given = {"depression": self.depth, "bump": self.height, "tilt": self.slope}[self.kind]
        if given is None:  # refused by the validation
            raise ValueError(f"a {self.kind} without its depth, height or slope")
        if self.kind == "tilt":
            return given * (0.5 * self.length - self.flank)
        return -given if self.kind == "depression" else given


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
        self._motion = None  # compiled at first use (motion)
        self._zero3 = np.zeros(3)
        self.has_stiffness_schedule = self._stiffness_schedule is not None

        # Packed tables of the compiled law (wbc.sim.contact_kernel), built on first use.
        self._defect_table: np.ndarray | None = None
        self._region_table: np.ndarray | None = None

    @property
    def defect_table(self) -> np.ndarray:
        """The defects as the kernel's table (:func:`wbc.sim.contact_kernel.pack_defects`)."""
        if self._defect_table is None:
            from wbc.sim.contact_kernel import pack_defects

            self._defect_table = pack_defects(self.spec.defects)
        return self._defect_table

    @property
    def region_table(self) -> np.ndarray:
        """The regions as the kernel's table (:func:`wbc.sim.contact_kernel.pack_regions`)."""
        if self._region_table is None:
            from wbc.sim.contact_kernel import pack_regions

            self._region_table = pack_regions(self.spec.regions)
        return self._region_table

    @property
    def motion(self):
        """The compiled motion of the surface frame (``wbc._core.SurfaceMotion``).

        Built at first use: the one implementation of :meth:`state`, which the compiled plant
        evaluates at every step (``src/surface_motion.cpp``).
        """
        if self._motion is None:
            from wbc._core import SurfaceMotion

            self._motion = SurfaceMotion(
                rpy=np.ascontiguousarray(self._rpy),
                position=np.ascontiguousarray(self._position),
                R_static=np.ascontiguousarray(self._R_static),
                tilt=None if self._tilt is None else self._tilt.compiled(),
                translation=None if self._translation is None else self._translation.compiled(),
            )
        return self._motion

    @property
    def stiffness_schedule(self) -> Schedule | None:
        """The schedule of the stiffness outside the regions [N/m], or None (constant)."""
        return self._stiffness_schedule

    # --- pose --------------------------------------------------------------------------------

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pose and twist of the surface frame at time t [s].

        Returns:
            ``(R_surface_to_world, p_surface_in_world [m], v_surface_origin_world [m/s],
            w_surface_world [rad/s])``; the arrays of a static surface are shared, do not modify.
        """
        if self.is_static:
            return self._R_static, self._position, self._zero3, self._zero3
        return self.motion.state(float(t))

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

        Each defect is :math:`A\, s(u)\, s(w)` (a tilt :math:`g\, u\, s(u)\, s(w)`) with the
        raised-cosine window :math:`s = \tfrac12 (1 + \cos \phi)`,
        :math:`\phi = \operatorname{clip}(\pi (|x| - (L/2 - f)) / f, 0, \pi)`; defects add up.
        Evaluated by the contact's compiled law (:mod:`wbc.sim.contact_kernel`).

        Args:
            xy_surface: Points ``(N, 2)`` [m] in the surface frame (extra columns are ignored).

        Returns:
            ``h`` of shape ``(N,)`` [m] and ``grad_h`` of shape ``(N, 2)`` = ``(dh/dx, dh/dy)``.
        """
        xy = np.ascontiguousarray(np.asarray(xy_surface, dtype=float)[:, :2])
        n = xy.shape[0]
        h, grad = np.zeros(n), np.zeros((n, 2))
        if self.has_defects:
            from wbc.sim.contact_kernel import defects_height_and_gradient

            defects_height_and_gradient(xy, self.defect_table, h, grad)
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
        k = np.full(xy.shape[0], float(self.base_stiffness(t)))
        if self.has_regions:
            from wbc.sim.contact_kernel import regions_stiffness

            pts = np.ascontiguousarray(np.asarray(xy, dtype=float)[:, :2])
            regions_stiffness(pts, float(self.base_stiffness(t)), self.region_table, k)
        return k
