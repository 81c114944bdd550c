"""RobotModel: a Pinocchio model with tool and sensor frames, limits, and the per-tick snapshot.

Robot descriptions live in ``robots/*.yaml``; their schema is :class:`RobotSpec` (documented in
the README). A name such as ``panda`` resolves to the bundled file, a path to that file.
"""

from __future__ import annotations

import copy
import importlib.metadata
import os
import re
import sys
import tempfile
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import pinocchio as pin
from pydantic import Field, ValidationError, field_validator, model_validator

from wbc.bundled import bundled_names
from wbc.core.errors import FrameNotFound, ScenarioError, WbcError, placed
from wbc.core.safe_yaml import excerpt, is_file
from wbc.core.spec import (
    Spec,
    load_yaml,
    number_error,
    number_problem,
    resolve_named_file,
    validate,
    validation_error,
)
from wbc.model import rpy
from wbc.model.compiled_blocks import block_layout
from wbc.model.servos import ServoSpec
from wbc.model.state import Snapshot
from wbc.model.tool_shape import ToolShapeSpec

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]

LOCAL = pin.ReferenceFrame.LOCAL
WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class UrdfSource(Spec):
    """Where the URDF is: a file next to the robot YAML, or a file shipped by a Python package."""

    file: str | None = Field(None, description="URDF path, relative to the robot YAML")
    package: str | None = Field(
        None, description="distribution shipping it, e.g. example-robot-data"
    )
    path: str | None = Field(None, description="path inside the package's share folder")

    @model_validator(mode="after")
    def _one_source(self) -> UrdfSource:
        if (self.file is None) == (self.package is None):
            raise ValueError("give either 'file' or both 'package' and 'path'")
        if self.package is not None and self.path is None:
            raise ValueError("'package' needs 'path'")
        return self


class FrameSpec(Spec):
    """A frame attached to a parent frame by a fixed placement."""

    name: str
    parent: str = Field(description="parent frame name (a URDF link or a frame declared before)")
    translation: list[float] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3, description="[m]")
    rpy: list[float] = Field(
        [0.0, 0.0, 0.0], min_length=3, max_length=3, description="[rad], URDF convention"
    )


class ToolSpec(FrameSpec):
    """The tool frame (origin at the contact face centre, Z out of the face) and its shape."""

    shape: dict[str, Any] = Field(
        default_factory=lambda: {"kind": "ball", "radius": 0.005},
        description="contact shape, see wbc.model.tool_shape.ToolShapeSpec",
    )

    @field_validator("shape")
    @classmethod
    def _shape_numbers(cls, shape: dict[str, Any]) -> dict[str, Any]:
        found = number_problem(ToolShapeSpec, shape)  # the rest when the robot is built
        if found is not None:
            raise number_error(*found)
        return shape


class LimitsSpec(Spec):
    """Joint limits; position, velocity and torque default to the URDF's."""

    position_lower: list[float] | None = Field(None, description="[rad]")
    position_upper: list[float] | None = Field(None, description="[rad]")
    velocity: list[Positive] | None = Field(None, description="[rad/s]")
    acceleration: list[NonNegative] = Field(description="[rad/s^2]; 0: no limit")
    torque: list[Positive] | None = Field(None, description="[N m]")


JointControllerSpec = ServoSpec
"""The arm's own joint controller (it tracks the commanded acceleration): a servo model by
``type`` (``pd`` by default, with ``kp`` [1/s^2] and ``kd`` [1/s]); see :mod:`wbc.model.servos`."""


class FrictionSpec(Spec):
    """Joint friction: viscous + smoothed Coulomb, ``tau_f = b v + c tanh(v / v_s)``."""

    viscous: list[NonNegative] | NonNegative = Field(0.0, description="[N m s/rad]")
    coulomb: list[NonNegative] | NonNegative = Field(0.0, description="[N m]")
    smoothing_velocity: float = Field(0.01, gt=0, description="v_s [rad/s]")


class RobotSpec(Spec):
    """A robot description (``robots/*.yaml``)."""

    name: str
    urdf: UrdfSource
    locked_joints: list[str] = Field(default_factory=list)
    hidden_links: list[str] = Field(default_factory=list, description="links not drawn")
    sensor: FrameSpec | None = None
    tool: ToolSpec
    home: list[float] = Field(description="home configuration [rad]")
    limits: LimitsSpec
    joint_controller: JointControllerSpec = Field(
        default_factory=JointControllerSpec, description="the servo model (acceleration actuation)"
    )
    friction: FrictionSpec = FrictionSpec()
    gravity: list[float] = Field(
        [0.0, 0.0, -9.81], min_length=3, max_length=3, description="[m/s^2]"
    )


def package_share_dir(distribution: str) -> Path:
    """The ``cmeel.prefix/share`` folder of an installed distribution (URDF package root)."""
    try:
        dist = importlib.metadata.distribution(distribution)
    except (importlib.metadata.PackageNotFoundError, ValueError):  # ValueError: no name
        raise WbcError(f"Python package {excerpt(distribution)} is not installed") from None
    for f in dist.files or []:
        parts = Path(str(f)).parts
        if "share" in parts:
            i = parts.index("share")
            return Path(str(dist.locate_file(Path(*parts[: i + 1]))))
    raise WbcError(f"package {distribution!r} ships no share folder")


def _vector(values: list[float] | float | None, n: int, default: np.ndarray, what: str, file: str):
    if values is None:
        return np.array(default, dtype=float)
    if isinstance(values, int | float):
        return np.full(n, float(values))
    if len(values) != n:
        raise ScenarioError(file, what, f"expected {n} values (one per joint), got {len(values)}")
    return np.array(values, dtype=float)


def _enclosing_packages(urdf: Path) -> list[str]:
    """Package folders of a URDF given as a file, found as ROS lays packages out.

    For each ``package://NAME/`` the URDF names, the parent of the nearest enclosing folder
    called ``NAME`` (a package's folder bears its name), so that its meshes are found inside
    that package and nowhere else.
    """
    try:
        names = set(re.findall(r"package://([^/\"'<>\s]+)/", urdf.read_text(errors="replace")))
    except OSError:
        return []
    found = []
    for name in sorted(names):
        folder = next((a for a in urdf.parents if a.name == name), None)
        if folder is not None and str(folder.parent) not in found:
            found.append(str(folder.parent))
    return found


class RobotModel:
    """A Pinocchio model of an arm with its tool and sensor frames, limits and gains.

    Args:
        spec: the validated robot description.
        source: the YAML file it came from (for messages and relative URDF paths).
    """

    def __init__(self, spec: RobotSpec, source: Path | None = None):
        self.spec = spec
        self.source = source
        self.name = spec.name
        where = str(source) if source else spec.name
        try:  # what the simulator builds from it: checked with the rest of the robot
            ToolShapeSpec.model_validate(spec.tool.shape)
        except ValidationError as exc:
            raise validation_error(exc, where, "tool.shape", ToolShapeSpec) from exc
        self.urdf_path, self.package_dirs = self._locate_urdf(spec.urdf, source, where)
        full = _read_urdf(self.urdf_path, where, "urdf.file" if spec.urdf.file else "urdf.path")
        self._full_model = full
        lock_ids = []
        for j in spec.locked_joints:
            if not full.existJointName(j):
                known = [n for n in full.names if n != "universe"]
                raise ScenarioError(where, "locked_joints", str(FrameNotFound(j, known)))
            lock_ids.append(full.getJointId(j))
        self._lock_ids = lock_ids
        self._q_lock = pin.neutral(full)
        if len(set(lock_ids)) != len(lock_ids):
            raise ScenarioError(where, "locked_joints", "a joint is locked twice")
        model = pin.buildReducedModel(full, lock_ids, self._q_lock) if lock_ids else full
        model.gravity.linear = np.array(spec.gravity)
        self.sensor_frame_id: int | None = None
        if spec.sensor is not None:
            self.sensor_frame_id = self._add_frame(model, spec.sensor, where, "sensor")
        self.tool_frame_id = self._add_frame(model, spec.tool, where, "tool")
        self.model = model
        self.data = model.createData()
        nq, nv = model.nq, model.nv
        if nq != nv:
            raise ScenarioError(where, "urdf", "only joints with nq == nv are supported")
        if nv == 0:
            raise ScenarioError(where, "urdf", "the model has no joint to move")
        self.nq, self.nv = nq, nv
        self.q_home = _vector(spec.home, nq, np.zeros(nq), "home", where)
        lim = spec.limits
        self.q_min = _vector(lim.position_lower, nq, model.lowerPositionLimit, "limits", where)
        self.q_max = _vector(lim.position_upper, nq, model.upperPositionLimit, "limits", where)
        self.v_max = _vector(lim.velocity, nv, model.velocityLimit, "limits.velocity", where)
        self.a_max = _vector(lim.acceleration, nv, np.zeros(nv), "limits.acceleration", where)
        self.tau_max = _vector(lim.torque, nv, model.effortLimit, "limits.torque", where)
        fr = spec.friction
        self.friction_viscous = _vector(fr.viscous, nv, np.zeros(nv), "friction.viscous", where)
        self.friction_coulomb = _vector(fr.coulomb, nv, np.zeros(nv), "friction.coulomb", where)
        self.friction_smoothing = fr.smoothing_velocity
        if np.any(self.q_min > self.q_max):
            raise ScenarioError(where, "limits", "a lower position limit is above the upper one")
        self.joint_names = list(model.names[1:])
        self.check_configuration(self.q_home, where, "home")
        self._snapshot_core: Any = None  # the compiled snapshot of this model, built at first use

    def __getstate__(self) -> dict:
        """The model's state for pickling, without its compiled snapshot (rebuilt on use)."""
        state = self.__dict__.copy()
        state["_snapshot_core"] = None
        return state

    # -- construction helpers -------------------------------------------------------------
    @staticmethod
    def _locate_urdf(src: UrdfSource, source: Path | None, where: str) -> tuple[Path, list[str]]:
        if src.file is not None:
            base = source.parent if source else Path.cwd()
            try:
                path = (base / src.file).resolve()
            except (OSError, ValueError) as exc:  # a NUL character, a loop of links...
                cause = f"not a usable path {excerpt(src.file)}: {excerpt(exc, 60, quote=False)}"
                raise ScenarioError(where, "urdf.file", cause) from exc
            dirs = [str(path.parent), *_enclosing_packages(path)]
        else:
            if src.package is None or src.path is None:  # refused by UrdfSource's validation
                raise ScenarioError(
                    where, "urdf", "give either 'file' or both 'package' and 'path'"
                )
            try:
                share = package_share_dir(src.package)
            except WbcError as exc:
                raise placed(where, "urdf.package", exc) from exc
            path = share / src.path
            dirs = [str(share)]
        if not is_file(path):
            shown = excerpt(path.name, 60, quote=False)
            raise ScenarioError(where, "urdf", f"URDF not found: {shown}")
        return path, dirs

    @staticmethod
    def _add_frame(model: pin.Model, fs: FrameSpec, where: str, key: str) -> int:
        if not model.existFrame(fs.parent):
            raise ScenarioError(
                where, f"{key}.parent", str(FrameNotFound(fs.parent, frame_names(model)))
            )
        parent_id = model.getFrameId(fs.parent)
        parent = model.frames[parent_id]
        offset = pin.SE3(pin.rpy.rpyToMatrix(np.array(fs.rpy)), np.array(fs.translation))
        placement = parent.placement * offset
        frame = pin.Frame(fs.name, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        return model.addFrame(frame)

    def check_configuration(self, q: Any, file: str | Path, place: str) -> np.ndarray:
        """``q`` [rad] as an array, checked against the joints' number and position limits.

        Args:
            q: a configuration (nq,) [rad].
            file: the declaration it comes from, for the message.
            place: its place there, e.g. ``initial.q``.

        Raises:
            ScenarioError: a wrong number of values, or a joint outside its limits (the
                message names the joint, its value and its limits in rad).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            cause = f"expected {self.nq} values (one per joint of {self.name}), got {q.size}"
            raise ScenarioError(str(file), place, cause)
        outside = np.flatnonzero((q < self.q_min) | (q > self.q_max))
        if outside.size:
            i = int(outside[0])
            cause = (
                f"joint {self.joint_names[i]} at {q[i]:.6g} rad is outside its position limits "
                f"[{self.q_min[i]:.6g}, {self.q_max[i]:.6g}] rad"
            )
            if outside.size > 1:
                others = ", ".join(self.joint_names[int(j)] for j in outside[1:])
                cause += f" (and {others})"
            raise ScenarioError(str(file), f"{place}[{i}]", cause)
        return q

    def frame_id(self, name: str) -> int:
        """Frame index of ``name``; raises FrameNotFound listing the known frames."""
        if not self.model.existFrame(name):
            raise FrameNotFound(name, frame_names(self.model))
        return self.model.getFrameId(name)

    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (meshes), reduced like the kinematic model; hidden links removed."""
        geom = pin.buildGeomFromUrdf(
            self._full_model, str(self.urdf_path), pin.GeometryType.VISUAL, None, self.package_dirs
        )
        if self._lock_ids:
            _, geom = pin.buildReducedModel(self._full_model, geom, self._lock_ids, self._q_lock)
        # names first: removing an object invalidates references into Pinocchio's vector
        hidden = []
        for obj in geom.geometryObjects:
            name = str(obj.name)
            frame = int(obj.parentFrame)
            link = self.model.frames[frame].name if frame < len(self.model.frames) else ""
            if (
                any(name.startswith(h) for h in self.spec.hidden_links)
                or link in self.spec.hidden_links
            ):
                hidden.append(name)
        for name in hidden:
            geom.removeGeometryObject(name)
        return geom

    # -- per-tick quantities -------------------------------------------------------------
    def snapshot(
        self,
        q: np.ndarray,
        v: np.ndarray,
        t: float = 0.0,
        wrench_in_tool: np.ndarray | None = None,
        jacobian_error: np.ndarray | None = None,
    ) -> Snapshot:
        """Compute everything a control tick needs, once (Solanes eq. 1-4).

        Args:
            q: configuration (nq,) [rad].
            v: velocity (nv,) [rad/s].
            t: time [s].
            wrench_in_tool: measured wrench on the tool in the tool frame [N, N m].
            jacobian_error: optional (6, nv) elementwise relative error applied to ``J_n``
                (model error for robustness studies, Solanes 7.4): ``J_n (1 + E)``.

        Returns:
            The frozen snapshot.
        """
        if self._snapshot_core is None:  # compiled at first use (src/snapshot.cpp)
            from wbc._core import SnapshotCore

            self._snapshot_core = SnapshotCore(self.model, self.tool_frame_id)
            self._snapshot_views = _snapshot_views(self.nv)
        q = np.array(q, dtype=float)
        v = np.array(v, dtype=float)
        if jacobian_error is not None:
            jacobian_error = np.ascontiguousarray(jacobian_error, dtype=float)
        block = self._snapshot_core.compute(q, v, jacobian_error)
        if block is None:
            raise rpy.RpySingularity(self._snapshot_core.last_pitch)
        T, pose, pose_rate, acc, drift, J_local, J_world, J_analytic, M, h = (
            block[part].reshape(shape) for part, shape in self._snapshot_views
        )
        return Snapshot.from_arrays(
            float(t),
            q,
            v,
            np.zeros(6) if wrench_in_tool is None else np.array(wrench_in_tool, float),
            T,
            pose,
            pose_rate,
            J_local,
            J_world,
            J_analytic,
            drift,
            acc,
            M,
            h,
        )

    def tool_in_sensor(self) -> tuple[np.ndarray, np.ndarray]:
        """``(R_tool_to_sensor, p_tool_in_sensor [m])``; identity without a sensor frame."""
        if self.sensor_frame_id is None:
            return np.eye(3), np.zeros(3)
        frames = self.model.frames
        sensor, tool = frames[self.sensor_frame_id], frames[self.tool_frame_id]
        if sensor.parentJoint != tool.parentJoint:
            raise WbcError("the sensor and the tool must be on the same link")
        rel = sensor.placement.inverse() * tool.placement
        return rel.rotation.copy(), rel.translation.copy()

    def with_inertia_scale(self, scale: float) -> RobotModel:
        """A copy whose link masses and inertias are multiplied by ``scale`` (model error)."""
        other = copy.copy(self)
        other.model = pin.Model(self.model)
        for i in range(1, other.model.njoints):
            inertia = other.model.inertias[i]
            other.model.inertias[i] = pin.Inertia(
                inertia.mass * scale, inertia.lever.copy(), inertia.inertia * scale
            )
        other.data = other.model.createData()
        other._snapshot_core = None  # of the scaled model
        return other

    def tool_pose(self, q: np.ndarray) -> np.ndarray:
        """``[x, y, z, roll, pitch, yaw]`` of the tool at ``q`` [m, rad] (Solanes eq. 1)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[self.tool_frame_id]
        return np.concatenate([oMf.translation, rpy.rpy_from_rotation(oMf.rotation)])

    def describe(self) -> str:
        """A short human-readable summary."""
        return (
            f"{self.name}: {self.nv} joints ({', '.join(self.joint_names)}), tool frame "
            f"'{self.spec.tool.name}', sensor frame "
            f"'{self.spec.sensor.name if self.spec.sensor else '-'}'"
        )


def _read_urdf(path: Path, where: str, key: str) -> pin.Model:
    """Pinocchio's model of the URDF ``path``; a file it cannot read is a ScenarioError.

    The URDF parser writes its diagnostics to the process's stderr: they are caught, and the
    first one becomes the cause of the error (those of a file read are written on as before).
    """
    sys.stderr.flush()
    error: Exception | None = None
    with tempfile.TemporaryFile() as log:
        saved = os.dup(2)
        try:
            os.dup2(log.fileno(), 2)
            try:
                model = pin.buildModelFromUrdf(str(path))
            except Exception as exc:  # Pinocchio's ValueError, RuntimeError...
                error = exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        log.seek(0)
        output = log.read(100_000)
    if error is None:
        if output:
            os.write(2, output)
        return model
    text = output.decode("utf-8", "replace")
    found = [ln.strip()[6:].strip() for ln in text.splitlines() if ln.strip().startswith("Error:")]
    cause = found[0] if found else str(error)
    raise ScenarioError(
        where,
        key,
        f"{excerpt(path.name, 40, quote=False)} is not a URDF that Pinocchio reads: "
        f"{excerpt(cause, 100, quote=False)}",
    ) from None


def frame_names(model: pin.Model) -> list[str]:
    """All frame names of a model."""
    return [f.name for f in model.frames]


def _snapshot_views(nv: int) -> list[tuple[slice, tuple[int, ...]]]:
    """The layout of the compiled snapshot's block (``src/snapshot_bindings.cpp``).

    Transform (4, 4), pose, pose rate, classical acceleration, analytic drift (6,), the local,
    world and analytic Jacobians (6, nv), M (nv, nv), h (nv,).
    """
    return block_layout([(4, 4), (6,), (6,), (6,), (6,), (6, nv), (6, nv), (6, nv), (nv, nv),
                         (nv,)])  # fmt: skip


def load_robot(name_or_path: str, relative_to: Path | None = None) -> RobotModel:
    """Load a robot by bundled name (``panda``) or YAML path."""
    path = resolve_named_file(name_or_path, "robots", relative_to)
    spec = validate(RobotSpec, load_yaml(path), path)
    return RobotModel(spec, path)


def available_robots() -> list[str]:
    """Names of the bundled robots."""
    return bundled_names("robots")


__all__ = ["RobotModel", "RobotSpec", "available_robots", "load_robot", "package_share_dir"]
