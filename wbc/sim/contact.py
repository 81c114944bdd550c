r"""Penalty contact between a tool and a (moving, deformable, defective) surface.

Frames and conventions
----------------------
* World: Z up. SI units everywhere: [m], [s], [N], [N m], [rad].
* Surface frame ``s``: origin on the nominal plane, Z along the **outward** surface normal; its
  pose, schedules, stiffness and defects are those of :mod:`wbc.sim.surface`.
* Tool frame: origin at the centre of the tool face (flat tool) or at the tip of the ball (ball
  tool); Z points **out of** the tool face, i.e. towards the surface when pressing. Its contact
  points and weights are those of :mod:`wbc.model.tool_shape`.
* Obstacles: boxes standing on the surface plane, :mod:`wbc.sim.obstacle`.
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
:class:`~wbc.model.tool_shape.ToolGeometry`).

On a sheet (the surface's ``local_stiffness`` :math:`k_l`, :mod:`wbc.sim.sheet`) the face points
press a sheet that gives way as a whole by :math:`s`, found each step from the points'
penetrations: :math:`\delta_i` above is then :math:`\delta_i - s`, :math:`k_i = k_l w_i`, and
the elastic energy holds the sheet's spring, :math:`\tfrac12 K_s s^2`.

Obstacles are boxes standing on the surface plane. A tool side point inside a box (below its top)
is pushed out along the outward normal of the nearest side face with
:math:`\max(0, k_o w_j e_j + d_o w_j \dot e_j)`, :math:`e_j` the depth behind that face. Obstacles
act only on the side points (lateral forces); the tool face does not see the top of an obstacle
and there is no friction at obstacles.

Limits of the model: the plane is unbounded; the friction plane is the nominal plane (defect
slopes are assumed small); the ball tool's contact point is its lowest point along the nominal
normal (valid when the defect is much wider than the ball); stiffness regions are sharp (a point
crossing a region boundary sees a step in stiffness).

Implementation: compiled C++ in the extension ``wbc._core``. The per-point law above is
``src/contact_law.cpp``; the scene (``src/contact_scene.cpp``: the surface pose and twist, the
base stiffness, the obstacles' centres and presence at ``t``) gathers its per-step inputs. The
compiled plant (:mod:`wbc.sim.plant`) evaluates the scene at every step;
:meth:`ContactModel.compute` evaluates it once and wraps its buffers in a :class:`ContactResult`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.model.compiled_blocks import block_layout
from wbc.model.tool_shape import ToolGeometry, ToolShapeSpec
from wbc.sim.obstacle import Obstacle, ObstacleSpec
from wbc.sim.surface import Surface, SurfaceSpec

__all__ = ["ContactModel", "ContactResult"]


# --------------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------------


class ContactResult:
    """Contact forces of one :meth:`ContactModel.compute`; its arrays are fresh and owned by it.

    Built by :class:`ContactModel` only. The per-point arrays and the friction/obstacle totals are
    computed on first access.

    Attributes:
        t: Time [s].
        wrench_world: ``[F; tau]`` (6,) on the tool about the tool origin, world axes [N], [N m].
        wrench_tool: Same wrench in tool axes [N], [N m] (pressing: ``F_z = -force_normal``).
        force_normal: Total normal contact force (sum over the face points) [N], >= 0.
        penetration: Signed penetration (N,) of the face points [m] (> 0 in contact, < 0 gap);
            on a sheet, below the deflected sheet.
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
        self._scene = None  # compiled, with its tables, at first use (scene)
        self._result_views: list[tuple[slice, tuple]] | None = None  # layout of the scene's block
        self._n_face = n = tool_g.n_face
        # Tool points (face rows first, then side rows) and their weights, for the kernel.
        self._points = np.ascontiguousarray(
            np.vstack([tool_g.face_points_in_tool, tool_g.side_points_in_tool]), dtype=float
        )
        self._weights = np.concatenate([tool_g.face_weights, tool_g.side_weights]).astype(float)
        self._n_points = self._points.shape[0]
        for arr in (self._points, self._weights):
            arr.setflags(write=False)
        self._P_side = self._points[n:]
        if tool_g.shape.face_follows_normal:
            if tool_g.radius is None:
                raise ValueError(
                    f"a {tool_g.kind} tool whose face follows the normal needs a radius"
                )
            self._ball_center = np.array(tool_g.ball_center_in_tool, dtype=float)
            self._ball_radius = float(tool_g.radius)
        else:
            self._ball_center = np.zeros(3)
            self._ball_radius = 0.0
        # Side-point reach from the tool origin, for the kernel's obstacle proximity test [m].
        side = tool_g.side_points_in_tool
        self._side_reach = float(np.max(np.linalg.norm(side, axis=1))) if len(side) else 0.0
        # Surface: law constants and tables; a static surface's pose and twist, cached.
        self._damping = surf.damping
        self._mu = surf.mu
        self._v_eps = surf.friction_velocity_eps
        self._k_base = surf.base_stiffness(0.0)
        self._k_sheet = 0.0
        if surf.local_stiffness is not None and surf.sheet_stiffness is not None:
            # the face on a sheet: its points press k_l
            self._k_base, self._k_sheet = surf.local_stiffness, surf.sheet_stiffness
        # Obstacles: the rows of the kernel's table whose presence or centre changes with time.
        self._timed = tuple(
            (j, obs)
            for j, obs in enumerate(self.obstacles)
            if not obs.always_active or obs.spec.position_schedule is not None
        )
        self._no_touch = (False,) * len(self.obstacles)

    @property
    def scene(self):
        """The compiled scene (``wbc._core.ContactScene``), built at first use.

        It holds the tool points, the surface with its motion and stiffness schedules, the
        packed defect and region tables and the obstacles with their timing: what the compiled
        contact law needs at every step besides the tool's state. Building a model (as
        ``wbc validate`` does) checks the declarations without packing.
        """
        if self._scene is None:
            from wbc._core import ContactScene
            from wbc.sim.contact_kernel import pack_obstacles

            surf = self.surface
            k_schedule = surf.stiffness_schedule
            timed = [(j, *obs.compiled_timing()) for j, obs in self._timed]
            self._scene = ContactScene(
                points=self._points,
                weights=self._weights,
                n_face=self._n_face,
                ball_center=self._ball_center,
                ball_radius=self._ball_radius,
                side_reach=self._side_reach,
                k_base=self._k_base,
                k_schedule=None if k_schedule is None else k_schedule.compiled(),
                k_sheet=self._k_sheet,
                damping=self._damping,
                mu=self._mu,
                v_eps=self._v_eps,
                defects=surf.defect_table,
                regions=surf.region_table,
                obstacles=pack_obstacles(self.obstacles),
                timed=timed,
                surface=surf.motion,
            )
        return self._scene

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
        # C-ordered float64 for the compiled scene (Pinocchio's rotations are Fortran-ordered)
        R = np.ascontiguousarray(R_tool_to_world, dtype=float)
        p = np.ascontiguousarray(p_tool_in_world, dtype=float)
        v = np.ascontiguousarray(v_tool_origin_world, dtype=float)
        w = np.ascontiguousarray(w_tool_world, dtype=float)
        return self.result(t, self.scene.evaluate(t, R, p, v, w))

    def result(self, t: float, block: np.ndarray) -> ContactResult:
        """The :class:`ContactResult` of the compiled scene's block at time t [s].

        ``block`` is what ``ContactScene.evaluate`` (or the compiled plant's ``contact_block``)
        returns: the law's outputs, the surface's and the tool's poses and the totals, one array
        (see ``contact_block`` in ``src/plant_bindings.cpp``); the result's arrays are views of it.
        """
        views = self._result_views
        if views is None:
            views = _result_views(self._n_points, self._n_face, len(self.obstacles))
            self._result_views = views
        X, F, pen, coef, wrench_tool, wrench_world, touched, R_sw, p_sw, R_tool, p_tool = (
            block[part].reshape(shape) for part, shape in views
        )
        energy, force_normal, n_touched = block[-3:].tolist()
        return ContactResult(
            t,
            wrench_world,
            wrench_tool,
            force_normal,
            pen,
            energy,
            tuple((touched > 0.5).tolist()) if n_touched else self._no_touch,
            F,
            X,
            coef,
            self._P_side,
            R_sw,
            p_sw,
            R_tool,
            p_tool,
        )


def _result_views(n_all: int, n_face: int, n_obstacles: int) -> list[tuple[slice, tuple]]:
    """The layout of the compiled contact block (see :meth:`ContactModel.result`)."""
    return block_layout([(n_all, 6), (n_all, 3), (n_face,), (n_face,), (6,), (6,), (n_obstacles,),
                         (3, 3), (3,), (3, 3), (3,)])  # fmt: skip
