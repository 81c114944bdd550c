r"""The MuJoCo model of a scenario's plant: the robot from its URDF, the surface, the obstacles.

Robot
-----
MuJoCo's own URDF parser reads the robot's URDF, after three changes made to its text: the
``<visual>`` and ``<collision>`` geometry is removed (the compiled plant has no collision of the
arm either, and MuJoCo reads no ``.dae`` mesh), the robot YAML's ``locked_joints`` become fixed
joints (at 0, where Pinocchio locks them) and the position limits are switched off (the compiled
plant has none; the controller keeps the joints inside them). MuJoCo fuses the bodies joined by
fixed joints. The tool, the sensor frame and the contact points are placed on the body of the
tool's parent joint, at the placement Pinocchio computes from the robot YAML. The joint friction
is MuJoCo's: the viscous coefficient ``b`` is the joint's ``damping`` (which MuJoCo's Euler step
takes implicitly) and the Coulomb level ``c`` its ``frictionloss``, a dry-friction constraint
with stiction (the compiled plant smooths it with ``tanh(v / v_s)`` instead).

Contact
-------
Every face point of the tool (:class:`~wbc.model.tool_shape.ToolGeometry`) is a sphere of radius
:data:`POINT_RADIUS` whose lowest point is the face point (the ball tool: one sphere, the ball),
paired by an explicit ``<pair>`` with the surface's plane; every side point is such a sphere
centred on the point, paired with every obstacle's box. No other pair of geoms collides.

MuJoCo's contact is a soft constraint. With direct stiffness and damping (a negative
``solref = (-s, -c)``) and a constant impedance :math:`d` (``solimp`` with ``dmin = dmax = d``)
the force of a contact row with penetration :math:`\delta` is

.. math::  f = \frac{a_{ref} - a_1}{R}, \qquad a_{ref} = \frac{c}{d}\dot\delta + \frac{s}{d}\delta,
           \qquad R = \frac{1 - d}{d} A_0 ,

:math:`a_1` the row's acceleration and :math:`A_0` MuJoCo's approximation of its inverse inertia,
the inverse weight of the tool's body at ``qpos0`` (``body_invweight0``: a constant of the model,
not of the configuration; the exact diagonal, ``mjENBL_DIAGEXACT``, stays off). The choice

.. math::  s = k_i (1 - d) A_0, \qquad c = d_i (1 - d) A_0

gives :math:`f = k_i \delta + d_i \dot\delta + m_a \ddot\delta` with
:math:`m_a = d / ((1 - d) A_0)`: the penalty law of :mod:`wbc.sim.contact` (``k_i = K_e w_i``,
``d_i = D_e w_i``; at the obstacles the ``stiffness`` and ``damping`` with the side weights),
never pulling (MuJoCo's normal force is not negative), plus an added mass :math:`m_a` per point
along its normal. With :data:`IMPEDANCE` ``d = 1e-3`` and the panda's hand (:math:`A_0 = 0.23`
1/kg), :math:`m_a` is 4.3 g per point, 70 g for the 16 face points against the tool's effective
mass of about 4.3 kg (1.6 %). At rest :math:`a_1 = 0`, so a static press gives
:math:`F = K_e \delta` exactly (``tests/test_mujoco_plant.py`` checks it).

Friction at the face is MuJoCo's elliptic cone: the Coulomb bound :math:`\mu f_n` of the same
``mu``; below it the friction rows take the contact's damping, a viscous law of slope ``D_e``
(the compiled plant's is :math:`\mu f_n / v_\varepsilon`), so that MuJoCo's surface needs
``damping > 0`` when ``mu > 0``. A stiffer slope is not better: MuJoCo's soft elliptic cone
projects the friction it wants, :math:`D_t |v_t|`, onto the cone and raises the normal force by
about :math:`\mu D_t |v_t|` while sliding (with MuJoCo's stiction time constant ``2 dt`` the
panda's static press jumped from 25 to 107 N at the first slip). With ``D_e = 20`` N s/m,
``mu = 0.02`` and the circle's 50 mm/s the friction saturates (1 N wanted against 0.3 N) and the
normal force gains about 0.02 N. The obstacles have no friction (``condim`` 1), as in the
compiled plant.

An obstacle's box has its footprint, yaw and place, but MuJoCo pushes a point inside a box out
through the *nearest* face, the top included, where the compiled plant pushes the side points
through the side faces only: the box is therefore made taller, from ``-(h + m)`` to ``h + m``
about the surface plane (``h`` the obstacle's height, ``m`` half its smaller side), so that for
every point below the obstacle's top the nearest face is a side face. A side point above the top
(by less than ``m``) would be pushed in MuJoCo and not in the compiled plant; the tool's side
points stay below the top in the scenarios.

What MuJoCo is not given, it refuses with one line naming the field (:func:`check_supported`):
a moving or tilting surface, a stiffness schedule, stiffness regions, a sheet
(``local_stiffness``), defects, friction without damping, obstacles that appear, disappear or
move.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.core.errors import ScenarioError
from wbc.model.robot import RobotModel
from wbc.model.rpy import planar_rotation, rotation_from_urdf_rpy
from wbc.sim.contact import ContactModel

__all__ = ["IMPEDANCE", "POINT_RADIUS", "MujocoScene", "build_scene", "check_supported"]

IMPEDANCE = 1.0e-3
"""The contact rows' constant impedance ``d`` [-] (``solimp`` dmin = dmax): small, so that the
added mass ``d / ((1 - d) A_0)`` of a point is small against the tool's (see the module)."""

POINT_RADIUS = 1.0e-6
"""Radius of the spheres at the tool's contact points [m]: a side point meets an obstacle this
much early (2 mN at 2000 N/m)."""

ENGINE = "plant.engine: mujoco"


def import_mujoco() -> Any:
    """The ``mujoco`` module, or one line saying what to install.

    Raises:
        ScenarioError: the package is not installed (place ``plant.engine``).
    """
    try:
        import mujoco
    except ImportError:
        raise ScenarioError(
            "", "plant.engine", "mujoco needs the mujoco package: pip install 'wbc[mujoco]'"
        ) from None
    return mujoco


def _refuse(place: str, what: str) -> ScenarioError:
    return ScenarioError(
        "", place, f"{ENGINE} has no {what}: remove it or use plant.engine: pinocchio"
    )


def check_supported(contact: ContactModel | None) -> None:
    """Refuse, naming the field, what the MuJoCo model does not reproduce.

    Raises:
        ScenarioError: a surface motion, stiffness schedule or region, sheet, defect, or an
            obstacle that appears, disappears or moves.
    """
    if contact is None:
        return
    s = contact.surface.spec
    fields = (
        ("translation_schedule", s.translation_schedule is not None, "moving surface"),
        ("tilt_schedule", s.tilt_schedule is not None, "tilting surface"),
        ("stiffness_schedule", s.stiffness_schedule is not None, "stiffness schedule"),
        ("regions", bool(s.regions), "stiffness regions"),
        ("local_stiffness", s.local_stiffness is not None, "sheet (local stiffness)"),
        ("defects", bool(s.defects), "surface defects"),
    )
    for name, given, what in fields:
        if given:
            raise _refuse(f"plant.surface.{name}", what)
    if s.mu > 0 and s.damping == 0:
        raise ScenarioError(
            "",
            "plant.surface.damping",
            f"{ENGINE} takes the friction's slope below mu f_n from the damping D_e: give "
            "damping > 0 [N s/m] with mu > 0, or mu: 0",
        )
    for i, obstacle in enumerate(contact.obstacles):
        o = obstacle.spec
        for name, given in (
            ("appear_at", o.appear_at is not None),
            ("disappear_at", o.disappear_at is not None),
            ("position_schedule", o.position_schedule is not None),
        ):
            if given:
                raise _refuse(f"plant.obstacles[{i}].{name}", "timed or moving obstacles")


@dataclass(frozen=True)
class MujocoScene:
    """The compiled MuJoCo model and where the plant finds its parts in it.

    Attributes:
        model: the ``mujoco.MjModel``.
        tool_site: the tool frame's site id.
        face_geoms: the face points' sphere geom ids, in the tool geometry's order.
        side_geoms: the side points' sphere geom ids.
        tool_geoms: both, the geoms of the tool.
        surface_geom: the surface plane's geom id (-1 without a surface).
        obstacle_geoms: each obstacle's box geom id, in the scenario's order.
        face_in_tool: the face points in the tool frame (N, 3) [m] (the penetrations).
        R_surface_to_world: the surface's rotation (3, 3); p_surface_in_world: its origin [m].
        added_mass_per_point: the contact rows' added mass ``d / ((1 - d) A_0)`` [kg].
    """

    model: Any
    tool_site: int
    face_geoms: np.ndarray
    side_geoms: np.ndarray
    tool_geoms: np.ndarray
    surface_geom: int
    obstacle_geoms: np.ndarray
    face_in_tool: np.ndarray
    R_surface_to_world: np.ndarray
    p_surface_in_world: np.ndarray
    added_mass_per_point: float


def robot_xml(robot: RobotModel) -> str:
    """The robot's URDF as MuJoCo is given it: no geometry, locked joints fixed, no limits."""
    root = ET.fromstring(robot.urdf_path.read_text(encoding="utf-8"))
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for child in link.findall(tag):
                link.remove(child)
    locked = set(robot.spec.locked_joints)
    for joint in root.iter("joint"):
        if joint.get("name") in locked:
            joint.set("type", "fixed")
            for tag in ("limit", "mimic", "dynamics", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
    return ET.tostring(root, encoding="unicode")


def _quat(R: np.ndarray) -> list[float]:
    """``[w, x, y, z]`` of a rotation matrix (MuJoCo's order)."""
    q = pin.Quaternion(np.asarray(R, float))
    return [q.w, q.x, q.y, q.z]


def _place(placement: pin.SE3, p_in_frame: np.ndarray) -> np.ndarray:
    """A point of a frame, in the frame's parent [m]."""
    return placement.rotation @ p_in_frame + placement.translation


def build_scene(robot: RobotModel, dt: float, contact: ContactModel | None, friction: bool):
    """The MuJoCo model of the robot, its tool's contact points, the surface and obstacles.

    Args:
        robot: the plant's robot model.
        dt: the plant step [s] (MuJoCo's timestep).
        contact: the scenario's contact model (checked by :func:`check_supported`), or None.
        friction: give MuJoCo the robot's joint friction.

    Returns:
        The :class:`MujocoScene`.

    Raises:
        ScenarioError: MuJoCo's joints are not the plant's, in the plant's order.
    """
    mujoco = import_mujoco()
    spec = mujoco.MjSpec.from_string(robot_xml(robot))
    opt = spec.option
    opt.timestep = dt
    opt.integrator = mujoco.mjtIntegrator.mjINT_EULER  # semi-implicit, as the compiled plant
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC  # the normal row apart from the friction rows
    opt.gravity = np.asarray(robot.model.gravity.linear, float)
    names = [j.name for j in spec.joints]
    if names != robot.joint_names:
        raise ScenarioError(
            str(robot.source or robot.name),
            "urdf",
            f"{ENGINE}: MuJoCo's joints {names} are not the plant's {robot.joint_names}",
        )
    nv = robot.nv
    b = np.broadcast_to(np.asarray(robot.friction_viscous, float), (nv,))
    c = np.broadcast_to(np.asarray(robot.friction_coulomb, float), (nv,))
    for k, joint in enumerate(spec.joints):
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.armature = 0.0
        joint.damping = [float(b[k]) if friction else 0.0, 0.0, 0.0]  # linear term only
        joint.frictionloss = float(c[k]) if friction else 0.0

    frame = robot.model.frames[robot.tool_frame_id]
    tool_joint = robot.model.names[frame.parentJoint]
    body = spec.joint(tool_joint).parent
    placement = frame.placement  # the tool in the joint's frame = the body's frame (URDF)
    body.add_site(name="wbc_tool", pos=placement.translation, quat=_quat(placement.rotation))
    no_collision = {"contype": 0, "conaffinity": 0}
    face_names: list[str] = []
    side_names: list[str] = []
    face_in_tool = np.zeros((0, 3))
    obstacle_names: list[str] = []
    R_s, p_s = np.eye(3), np.zeros(3)
    sphere = mujoco.mjtGeom.mjGEOM_SPHERE
    if contact is not None:
        tool = contact.tool
        face_in_tool = np.array(tool.face_points_in_tool, float)
        if tool.shape.face_follows_normal:  # the ball: its own sphere
            if tool.radius is None:
                raise ValueError(f"a {tool.kind} tool (its face along the normal) needs a radius")
            centres, radius = [np.asarray(tool.ball_center_in_tool, float)], float(tool.radius)
        else:  # a sphere behind each face point, touching it (the tool's Z points out of the face)
            centres = [p - np.array([0.0, 0.0, POINT_RADIUS]) for p in face_in_tool]
            radius = POINT_RADIUS
        for i, centre in enumerate(centres):
            name = f"wbc_face{i}"
            body.add_geom(name=name, type=sphere, size=[radius, 0, 0],
                          pos=_place(placement, centre), mass=0.0, **no_collision)  # fmt: skip
            face_names.append(name)
        if contact.obstacles:
            for j, p in enumerate(tool.side_points_in_tool):
                name = f"wbc_side{j}"
                body.add_geom(name=name, type=sphere, size=[POINT_RADIUS, 0, 0],
                              pos=_place(placement, p), mass=0.0, **no_collision)  # fmt: skip
                side_names.append(name)
        surf = contact.surface.spec
        R_s = rotation_from_urdf_rpy(surf.rpy)
        p_s = np.array(surf.position, float)
        spec.worldbody.add_geom(name="wbc_surface", type=mujoco.mjtGeom.mjGEOM_PLANE,
                                size=[0.0, 0.0, 1.0], pos=p_s, quat=_quat(R_s),
                                **no_collision)  # fmt: skip
        for k, obstacle in enumerate(contact.obstacles):
            o = obstacle.spec
            half = np.array([0.5 * o.size[0], 0.5 * o.size[1], 0.0])
            half[2] = o.height + min(half[0], half[1])  # see the module: no top face in reach
            R_box = R_s.copy()
            R_box[:, :2] = R_s[:, :2] @ planar_rotation(o.yaw)
            name = f"wbc_obstacle{k}"
            spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
                                    pos=p_s + R_s @ [o.center[0], o.center[1], 0.0],
                                    quat=_quat(R_box), **no_collision)  # fmt: skip
            obstacle_names.append(name)

    d = IMPEDANCE
    solimp = [d, d, 0.001, 0.5, 2.0]
    pairs = []  # (geom1 = the world's, geom2 = the tool's, stiffness [N/m], damping [N s/m])
    if contact is not None:
        surface, tool = contact.surface, contact.tool
        weights = tool.face_weights
        for name, w in zip(face_names, weights, strict=True):
            spec.add_pair(geomname1="wbc_surface", geomname2=name, condim=3,
                          friction=[surface.mu, surface.mu, 0.0, 0.0, 0.0], solimp=solimp,
                          solref=[-1.0, 0.0])  # fmt: skip
            pairs.append((surface.spec.stiffness * w, surface.damping * w))
        for obstacle, box in zip(contact.obstacles, obstacle_names, strict=True):
            for name, w in zip(side_names, tool.side_weights, strict=True):
                spec.add_pair(geomname1=box, geomname2=name, condim=1, solimp=solimp,
                              solref=[-1.0, 0.0])  # fmt: skip
                pairs.append((obstacle.stiffness * w, obstacle.damping * w))
    model = spec.compile()
    model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
    tool_body = model.joint(tool_joint).bodyid[0]
    a0 = float(model.body_invweight0[tool_body, 0])  # [1/kg]; the world's is 0
    for i, (k, damping) in enumerate(pairs):  # the mapping of the module's docstring
        model.pair_solref[i] = [-k * (1.0 - d) * a0, -damping * (1.0 - d) * a0]
    ids = lambda names: np.array([model.geom(n).id for n in names], dtype=int)  # noqa: E731
    return MujocoScene(
        model=model,
        tool_site=model.site("wbc_tool").id,
        face_geoms=ids(face_names),
        side_geoms=ids(side_names),
        tool_geoms=ids(face_names + side_names),
        surface_geom=model.geom("wbc_surface").id if contact is not None else -1,
        obstacle_geoms=ids(obstacle_names),
        face_in_tool=face_in_tool,
        R_surface_to_world=R_s,
        p_surface_in_world=p_s,
        added_mass_per_point=d / ((1.0 - d) * a0),
    )
