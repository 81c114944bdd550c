r"""The meshcat scene of a scenario: robot, tool, surface, obstacles, paths, force arrows, camera.

A :class:`Scene` describes itself from the scenario and the robot, for any robot: the robot's
meshes (Pinocchio's meshcat visualizer loads them), the tool drawn from the robot's tool shape,
the surface as a slab with its defects and its pose at time ``t``, the obstacles, the reference
path, the tool's actual trail, and two force arrows at the tool. It is drawn into any
``meshcat.Visualizer``: one served live (:mod:`wbc.viz.live`) or one that records into a
self-contained page (:mod:`wbc.viz.recorder`, :mod:`wbc.viz.replay`).

Conventions (world Z up, SI units):

* The **measured force arrow** (red) is the force the tool exerts on the environment,
  :math:`-R_{tool} f_{tool}` with :math:`f_{tool}` the measured force on the tool in the tool
  frame (``wrench_fx..fz``), drawn from the tool origin; pressing on a surface it points into the
  surface, pushing an obstacle it points into the obstacle.
* The **desired force arrow** (green, thinner) is :math:`F_{n,ref}` along the inward surface
  normal :math:`-n`, from the tool origin.
* Arrow length is ``force_scale`` [m/N] times the force; the surface slab is drawn translucent so
  the arrows stay visible below its top face.

Node layout (under ``/meshcat/wbc``): ``robot/visuals/<geometry>``, ``tool``, ``surface`` (the
surface frame; children ``slab``, ``defect_<i>``, ``obstacle_<i>``), ``reference``, ``trail``,
``force/measured``, ``force/desired``, ``floor``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.control.references import PoseReference
from wbc.core.errors import WbcError
from wbc.model.rpy import planar_rotation
from wbc.model.tool_shape import ToolShapeSpec
from wbc.sim.obstacle import Obstacle
from wbc.sim.surface import Surface
from wbc.viz._meshcat import geometry as mg
from wbc.viz.robot_visuals import MESH_DETAILS, load_parts, visual_parts

__all__ = [
    "FORCE_SCALE",
    "FrameState",
    "Scene",
    "arrow_transform",
    "frame_from_columns",
]

FORCE_SCALE = 0.006
"""Default arrow length per force [m/N] (15 N is 90 mm)."""

ROOT = "wbc"
SLAB_THICKNESS = 0.012  # [m]
SLAB_MARGIN = 0.10  # [m] around the reference path and the obstacles
SLAB_MIN_SIZE = 0.30  # [m]
FLOOR_SIZE = 1.6  # [m]
CAMERA_OFFSET = (0.62, -0.58, 0.36)  # [m] camera position from the work centre, world axes
COLORS = {
    "tool": 0x303030,
    "slab": 0xC8B48C,
    "depression": 0x2050C0,
    "bump": 0xE08020,
    "tilt": 0x20A0A0,
    "obstacle": 0xB03030,
    "reference": 0x101010,
    "trail": 0x1060E0,
    "measured": 0xE02020,
    "desired": 0x20A040,
    "floor": 0xDDDDDD,
}


@dataclass(frozen=True)
class FrameState:
    """What one drawn frame shows.

    Attributes:
        t: time [s].
        q: the plant's configuration [rad].
        force_on_tool: measured force on the tool in the tool frame [N] (3,), or None.
        force_ref: desired normal force magnitude [N].
    """

    t: float
    q: np.ndarray
    force_on_tool: np.ndarray | None = None
    force_ref: float = 0.0


def arrow_transform(origin: np.ndarray, vector: np.ndarray) -> tuple[np.ndarray, float]:
    """Placement of a unit arrow (along its +Y) from ``origin`` along ``vector``.

    Args:
        origin: tail of the arrow in world [m] (3,).
        vector: the arrow in world [m] (3,); its norm is the length.

    Returns:
        ``(T, length)``: the 4x4 rigid transform (Y axis along ``vector``) and the length [m].
    """
    length = float(np.linalg.norm(vector))
    T = np.eye(4)
    T[:3, 3] = origin
    if length < 1e-12:
        return T, 0.0
    y = np.asarray(vector, dtype=float) / length
    helper = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    return T, length


def _translation(p: Any) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _rot_z(angle: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = planar_rotation(angle)
    return T


def _material(color: int, opacity: float = 1.0) -> mg.MeshPhongMaterial:
    if opacity < 1.0:
        return mg.MeshPhongMaterial(color=color, transparent=True, opacity=opacity)
    return mg.MeshPhongMaterial(color=color)


def _line(points: np.ndarray, color: int) -> mg.Line:
    pts = np.asarray(points, dtype=np.float32).T  # (3, N)
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=color))


class _Sink:
    """Writes a frame into a live visualizer or into a frame of a meshcat animation."""

    def __init__(self, target: Any, animated: bool, cache: dict | None = None):
        self.target = target
        self.animated = animated
        self.cache = cache  # live only: what the viewer already shows, to skip repeated sends

    def _unchanged(self, key: tuple, value: Any) -> bool:
        if self.cache is None:
            return False
        if self.cache.get(key) == value:
            return True
        self.cache[key] = value
        return False

    def place(self, path: str, T: np.ndarray, scale: tuple[float, float, float] | None = None):
        if self._unchanged(("T", path), (np.asarray(T).tobytes(), scale)):
            return
        node = self.target[path]
        if self.animated:
            node.set_transform(T)
            if scale is not None:
                node.set_property("scale", "vector3", list(scale))
        else:
            node.set_transform(T if scale is None else T @ np.diag([*scale, 1.0]))

    def visible(self, path: str, on: bool):
        if self._unchanged(("visible", path), bool(on)):
            return
        node = self.target[path]
        if self.animated:
            node.set_property("visible", "boolean", bool(on))
        else:
            node.set_property("visible", bool(on))


class Scene:
    """The scene of one scenario on one robot.

    Args:
        robot: the plant's :class:`wbc.model.robot.RobotModel` (its meshes are drawn).
        spec: the validated scenario spec (``plant.surface``, ``plant.obstacles``, duration).
        reference: the path reference (``evaluate(t) -> (pose, rate, acc)``), or None.
        force_scale: arrow length per force [m/N].
        mesh_detail: ``simplified`` (default) or ``full`` (the robot's mesh files as they are,
            :func:`wbc.viz.robot_visuals.load_parts`).
    """

    def __init__(self, robot: Any, spec: Any, reference: Any = None,
                 force_scale: float = FORCE_SCALE, mesh_detail: str = "simplified"):  # fmt: skip
        if not force_scale > 0:
            raise WbcError(f"force_scale must be > 0 [m/N], got {force_scale}")
        self.robot = robot
        self.spec = spec
        self.force_scale = float(force_scale)
        if mesh_detail not in MESH_DETAILS:
            raise WbcError(f"mesh_detail must be one of {list(MESH_DETAILS)}, got {mesh_detail!r}")
        self.mesh_detail = mesh_detail
        plant = spec.plant
        self.surface = Surface(plant.surface) if plant.surface is not None else None
        self.obstacles = [Obstacle(o) for o in plant.obstacles]
        self.tool_shape = ToolShapeSpec.model_validate(robot.spec.tool.shape)
        self.parts = visual_parts(robot)
        self._data = robot.model.createData()
        self._part_paths = [f"{ROOT}/robot/visuals/{p.name}" for p in self.parts]
        self.reference_points = self._sample_reference(reference, float(spec.duration))
        self.home_tool_position = self.tool_transform(robot.q_home)[:3, 3].copy()
        self._dynamic_obstacles = any(
            o.spec.position_schedule is not None
            or o.spec.appear_at is not None
            or o.spec.disappear_at is not None
            for o in self.obstacles
        )

    @classmethod
    def from_session(cls, session: Any, force_scale: float = FORCE_SCALE) -> Scene:
        """The scene of a :class:`wbc.runs.session.Session` (its robot, scenario, reference)."""
        return cls(
            session.plant_robot,
            session.scenario.spec,
            session.references.get("path"),
            force_scale=force_scale,
        )

    # -- description --------------------------------------------------------------------------
    @staticmethod
    def _sample_reference(reference: Any, duration: float) -> np.ndarray | None:
        if not isinstance(reference, PoseReference):
            return None
        n = int(min(2000, max(2, round(duration * 25.0) + 1)))  # 25 points per second
        pts = np.array(
            [np.asarray(reference.evaluate(t)[0])[:3] for t in np.linspace(0, duration, n)]
        )
        return pts

    @property
    def surface_is_moving(self) -> bool:
        """Whether the surface pose changes over time (translation or tilt schedule)."""
        return self.surface is not None and not self.surface.is_static

    def slab_extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre ``(x, y)`` and size ``(sx, sy)`` of the drawn slab in the surface frame [m].

        The slab covers the reference path, the home tool position and the obstacles with a
        margin of ``SLAB_MARGIN``.
        """
        if self.surface is None:
            raise WbcError("the scenario has no surface")
        R, p = self.surface.pose(0.0)
        pts = [self.home_tool_position[None, :]]
        if self.reference_points is not None:
            pts.append(self.reference_points)
        local = (np.vstack(pts) - p) @ R  # world -> surface frame
        xy = [local[:, :2]]
        for obs in self.obstacles:
            xy.append(obs.corners_in_surface(0.0))
        for d in self.surface.spec.defects:
            xy.append(np.array(d.center)[None, :])
        allxy = np.vstack(xy)
        lo, hi = allxy.min(axis=0) - SLAB_MARGIN, allxy.max(axis=0) + SLAB_MARGIN
        size = np.maximum(hi - lo, SLAB_MIN_SIZE)
        return 0.5 * (lo + hi), size

    def camera_target(self) -> np.ndarray:
        """The point the camera looks at [m]: the middle of the work (path, tool, surface)."""
        pts = [self.home_tool_position[None, :]]
        if self.reference_points is not None:
            pts.append(self.reference_points)
        stacked = np.vstack(pts)
        return 0.5 * (stacked.min(axis=0) + stacked.max(axis=0))

    # -- kinematics ----------------------------------------------------------------------------
    def tool_transform(self, q: np.ndarray) -> np.ndarray:
        """World placement (4x4) of the tool frame at ``q`` [rad]."""
        model, data = self.robot.model, self._data
        pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
        return data.oMf[self.robot.tool_frame_id].homogeneous

    def robot_placements(self, q: np.ndarray) -> list[np.ndarray]:
        """World placements (4x4, mesh scale not applied) of every visual part at ``q``.

        Also leaves the frame placements of ``q`` (the tool's) in the scene's model data.
        """
        model, data = self.robot.model, self._data
        pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
        return [data.oMf[p.frame_id].homogeneous @ p.offset for p in self.parts]

    # -- drawing -------------------------------------------------------------------------------
    def build(self, vis: Any) -> None:
        """Create every object of the scene in ``vis`` (a ``meshcat.Visualizer``).

        Replaces whatever was under ``/meshcat/wbc``; sets the camera, hides the grid and axes.
        """
        vis[ROOT].delete()
        vis["/Grid"].set_property("visible", False)  # renders broken under software WebGL
        vis["/Axes"].set_property("visible", False)
        floor = mg.Box([FLOOR_SIZE, FLOOR_SIZE, 0.002])
        vis[f"{ROOT}/floor"].set_object(floor, _material(COLORS["floor"]))
        vis[f"{ROOT}/floor"].set_transform(_translation([0.0, 0.0, -0.0011]))
        load_parts(vis, self.parts, f"{ROOT}/robot/visuals", self.mesh_detail)
        self._build_tool(vis)
        self._build_surface(vis)
        if self.reference_points is not None:
            vis[f"{ROOT}/reference"].set_object(_line(self.reference_points, COLORS["reference"]))
        self._build_arrow(vis, "force/measured", COLORS["measured"], 0.004, 1.0)
        self._build_arrow(vis, "force/desired", COLORS["desired"], 0.0022, 1.0)
        self.set_camera(vis)

    def _build_tool(self, vis: Any) -> None:
        shape = self.tool_shape
        node = vis[f"{ROOT}/tool/body"]
        if shape.kind == "flat":
            node.set_object(
                mg.Box([shape.size_x, shape.size_y, shape.thickness]), _material(COLORS["tool"])
            )
            node.set_transform(_translation([0.0, 0.0, -0.5 * shape.thickness]))
        else:
            radius = shape.radius
            assert radius is not None  # a ball tool has its radius
            node.set_object(mg.Sphere(radius), _material(COLORS["tool"]))
            node.set_transform(_translation([0.0, 0.0, -radius]))

    def _build_surface(self, vis: Any) -> None:
        if self.surface is None:
            return
        center, size = self.slab_extent()
        slab = vis[f"{ROOT}/surface/slab"]
        slab.set_object(mg.Box([size[0], size[1], SLAB_THICKNESS]), _material(COLORS["slab"], 0.45))
        slab.set_transform(_translation([center[0], center[1], -0.5 * SLAB_THICKNESS]))
        for i, d in enumerate(self.surface.spec.defects):
            node = vis[f"{ROOT}/surface/defect_{i}"]
            node.set_object(mg.Box([d.length, d.width, 0.0008]), _material(COLORS[d.kind]))
            node.set_transform(_translation([*d.center, 0.0004]) @ _rot_z(d.direction))
        for i, obs in enumerate(self.obstacles):
            node = vis[f"{ROOT}/surface/obstacle_{i}"]
            sx, sy = obs.spec.size
            node.set_object(mg.Box([sx, sy, obs.height]), _material(COLORS["obstacle"], 0.85))
        self._draw_surface(_Sink(vis, animated=False), 0.0)

    def _build_arrow(self, vis: Any, name: str, color: int, radius: float, opacity: float) -> None:
        base = vis[f"{ROOT}/{name}"]
        shaft_len, head_len = 0.78, 0.22  # of the unit length
        base["shaft"].set_object(mg.Cylinder(shaft_len, radius), _material(color, opacity))
        base["shaft"].set_transform(_translation([0.0, 0.5 * shaft_len, 0.0]))
        head = mg.Cylinder(head_len, radiusTop=0.0, radiusBottom=2.6 * radius)
        base["head"].set_object(head, _material(color, opacity))
        base["head"].set_transform(_translation([0.0, shaft_len + 0.5 * head_len, 0.0]))
        base.set_property("visible", False)

    def set_camera(self, vis: Any) -> None:
        """Frame the work: the camera looks at :meth:`camera_target` from the front-right, above.

        meshcat's orbit controls always look at the viewer's origin, so the whole scene
        (``/meshcat/wbc``) is shifted by ``-camera_target()`` and the camera placed at a fixed
        offset from the origin; world coordinates inside the scene are unchanged.
        """
        target = self.camera_target()
        vis[ROOT].set_transform(_translation(-target))
        vis["/Cameras/default"].set_transform(np.eye(4))
        # scaled by the work's distance from the world origin (the base): 1 for the panda
        offset = np.array(CAMERA_OFFSET) * float(np.clip(np.linalg.norm(target) / 0.52, 0.5, 2.0))
        # the camera's own frame is Y-up: world (x, y, z) is (x, z, -y) there
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )

    def draw_trail(self, vis: Any, points: np.ndarray) -> None:
        """Draw the tool's actual trail through ``points`` (N, 3) [m] (replaces the previous)."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[0] < 2:
            return
        vis[f"{ROOT}/trail"].set_object(_line(pts, COLORS["trail"]))

    def _draw_surface(self, sink: _Sink, t: float) -> None:
        if self.surface is None:
            return
        R, p = self.surface.pose(t)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        sink.place(f"{ROOT}/surface", T)
        for i, obs in enumerate(self.obstacles):
            c = obs.center(t)
            M = _translation([c[0], c[1], 0.5 * obs.height]) @ _rot_z(obs.spec.yaw)
            sink.place(f"{ROOT}/surface/obstacle_{i}", M)
            sink.visible(f"{ROOT}/surface/obstacle_{i}", obs.active(t))

    def surface_normal(self, t: float) -> np.ndarray | None:
        """Outward normal of the surface in world at time ``t`` [s], or None without one."""
        if self.surface is None:
            return None
        R, _ = self.surface.pose(t)
        return R[:, 2].copy()

    def draw(
        self, target: Any, state: FrameState, animated: bool = False, cache: dict | None = None
    ) -> dict[str, Any]:
        """Place everything that moves for one frame.

        Args:
            target: a ``meshcat.Visualizer`` (live) or an animation frame
                (``Animation.at_frame(vis, i)``) when ``animated``.
            state: what to show.
            animated: write animation tracks (position, quaternion, scale, visible) instead of
                live transforms.
            cache: a dict kept between live frames: a value the viewer already shows is not
                sent again (the dict must be emptied whenever the scene is rebuilt).

        Returns:
            What was drawn: ``tool`` (4x4 tool placement), ``measured`` and ``desired`` arrow
            vectors [m] in world (None when hidden).
        """
        sink = _Sink(target, animated, cache)
        placements = self.robot_placements(state.q)
        for path, M, part in zip(self._part_paths, placements, self.parts, strict=True):
            sink.place(path, M, part.scale)
        T_tool = self._data.oMf[self.robot.tool_frame_id].homogeneous
        sink.place(f"{ROOT}/tool", T_tool)
        if self.surface_is_moving or self._dynamic_obstacles:
            self._draw_surface(sink, state.t)
        origin = T_tool[:3, 3]
        measured = None
        if state.force_on_tool is not None:
            f_world = T_tool[:3, :3] @ np.asarray(state.force_on_tool, dtype=float)[:3]
            measured = -self.force_scale * f_world
        desired = None
        normal = self.surface_normal(state.t)
        if normal is not None and abs(state.force_ref) > 0.0:
            desired = -self.force_scale * float(state.force_ref) * normal
        out = {"tool": T_tool, "measured": None, "desired": None}
        for name, vec in (("measured", measured), ("desired", desired)):
            path = f"{ROOT}/force/{name}"
            T, length = arrow_transform(origin, vec if vec is not None else np.zeros(3))
            shown = length > 1e-4
            sink.visible(path, shown)
            sink.place(path, T, (1.0, max(length, 1e-6), 1.0))
            out[name] = vec if shown else None
        return out


def frame_from_columns(columns: Mapping[str, np.ndarray], i: int, nq: int) -> FrameState:
    """The :class:`FrameState` of row ``i`` of a run's time series.

    Args:
        columns: the run's columns (``t``, ``q1..qN``, ``wrench_fx..fz``, ``force_n_ref``).
        i: the row.
        nq: number of joints.
    """
    q = np.array([columns[f"q{k + 1}"][i] for k in range(nq)], dtype=float)
    force = None
    if all(f"wrench_f{a}" in columns for a in "xyz"):
        force = np.array([columns[f"wrench_f{a}"][i] for a in "xyz"], dtype=float)
    ref = float(columns["force_n_ref"][i]) if "force_n_ref" in columns else 0.0
    if not math.isfinite(ref):
        ref = 0.0
    return FrameState(float(columns["t"][i]), q, force, ref)
