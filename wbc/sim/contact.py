r"""Penalty contact between a tool and a (moving, deformable, defective) surface, in pure numpy.

Frames and conventions
----------------------
* World: Z up. SI units everywhere: [m], [s], [N], [N m], [rad].
* Surface frame ``s``: origin on the nominal plane, Z along the **outward** surface normal; its
  pose, schedules, stiffness and defects are those of :mod:`wbc.sim.surface`.
* Tool frame: origin at the centre of the tool face (flat tool) or at the tip of the ball (ball
  tool); Z points **out of** the tool face, i.e. towards the surface when pressing. Its contact
  points and weights are those of :mod:`wbc.sim.tool_shape`.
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
:class:`~wbc.sim.tool_shape.ToolGeometry`).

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
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from wbc.sim.obstacle import Obstacle, ObstacleSpec
from wbc.sim.sheet import sheet_deflection
from wbc.sim.surface import Surface, SurfaceSpec
from wbc.sim.tool_shape import ToolGeometry, ToolShapeSpec

__all__ = ["ContactModel", "ContactResult"]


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
        self._is_ball = tool_g.shape.face_follows_normal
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
        self._sheet = surf.local_stiffness is not None
        k_face = surf.local_stiffness if self._sheet else surf.base_stiffness(0.0)
        self._kw_const = k_face * self._w_face
        self._dw_const = surf.damping * self._w_face
        self._has_damping = surf.damping > 0.0
        self._no_touch = (False,) * len(self.obstacles)
        self._obs_kw = [obs.stiffness * self._w_side for obs in self.obstacles]
        self._obs_dw = [obs.damping * self._w_side for obs in self.obstacles]
        m = self._P_side.shape[0]  # per side point: box coordinates, depths, inside flags
        self._side_work = (
            np.empty((m, 2)),
            np.empty((m, 2)),
            np.empty(m),
            np.empty(m, dtype=bool),
            np.empty(m, dtype=bool),
        )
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
        B = self._B  # B[:, 3:] = ((0, wz, -wy), (-wz, 0, wx), (wy, -wx, 0)); its diagonal stays 0
        B[0, 4] = wz
        B[0, 5] = -wy
        B[1, 3] = -wz
        B[1, 5] = wx
        B[2, 3] = wy
        B[2, 4] = -wx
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
            else surf.stiffness_at_points(Xf, t) * self._w_face
        )
        if self._sheet:  # penetration of the layer, below the deflected sheet
            s_sheet = sheet_deflection(
                pen, self._w_face, surf.local_stiffness, surf.sheet_stiffness
            )
            pen = pen - s_sheet
        pen_pos = np.maximum(pen, _ZERO)
        k_pen = kw * pen_pos
        energy = 0.5 * float(dot(k_pen, pen_pos))
        if self._sheet:
            energy += 0.5 * surf.sheet_stiffness * s_sheet * s_sheet
        if self._has_damping:
            pen_rate = np.negative(Xf[:, 5])
            if grad is not None:
                pen_rate += grad[:, 0] * Xf[:, 3] + grad[:, 1] * Xf[:, 4]
            fn = self._dw_const * pen_rate
            fn += k_pen
            np.maximum(fn, _ZERO, out=fn)
            np.copyto(fn, _ZERO, where=pen <= 0.0)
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
            if not (obs.always_active or obs.active(t)) or oz - reach >= obs.height:
                continue
            cx, cy = obs.center_xy(t)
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
        local, depth2, depth, inside, below = self._side_work  # overwritten for each obstacle
        for j in near:
            obs = self.obstacles[j]
            if obs.has_yaw:
                np.dot(xy, obs.rot_surface_to_local, out=local)  # (M, 2): along the box axes
                local -= obs.center_local(t)
            else:
                np.subtract(xy, obs.center_local(t), out=local)
            np.abs(local, out=depth2)
            np.subtract(obs.half_size_arr, depth2, out=depth2)  # behind the +-u and +-w faces
            np.minimum(depth2[:, 0], depth2[:, 1], out=depth)  # behind the nearest side face
            if z_top < obs.height:  # every side point is below the top
                np.maximum(depth, _ZERO, out=depth)
            else:
                np.greater(depth, 0.0, out=inside)
                np.less(X_side[:, 2], obs.height, out=below)
                inside &= below
                np.copyto(depth, _ZERO, where=~inside)  # np.where(inside, depth, 0)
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
