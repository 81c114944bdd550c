"""The robot's visual parts, read from its URDF, drawn in meshcat.

Pinocchio's geometry loader parses every mesh into collision structures (about half a second
for the panda), which a viewer does not need. :func:`visual_parts` reads only the ``<visual>``
elements of the URDF (origin, mesh file or primitive, scale, colour) and attaches each to the
link's frame in the robot's (reduced) Pinocchio model; :func:`load_parts` sends the meshes and
primitives to a meshcat visualizer, Collada meshes at reduced detail by default
(:mod:`wbc.viz.simplified_mesh`). Links listed in the robot description's ``hidden_links``
(or whose visual names start with one of them) are left out. The placement of a part at a
configuration is ``oMf[link frame] @ offset``.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.core.errors import WbcError
from wbc.viz._meshcat import geometry as mg
from wbc.viz.mesh_files import MeshRefused, check_meshes, resolve_visual_mesh

__all__ = ["MESH_DETAILS", "VisualPart", "check_meshes", "load_parts", "visual_parts"]

MESH_DETAILS = ("simplified", "full")
"""How meshes are drawn: Collada meshes simplified (small pages) or the files as they are."""


@dataclass(frozen=True)
class VisualPart:
    """One ``<visual>`` of a link.

    Attributes:
        name: node name, ``<link>_<index>`` (Pinocchio's naming).
        frame_id: the link's frame in the robot model.
        offset: placement of the part in the link frame (4x4; primitives include the turn from
            meshcat's Y-axis cylinders to URDF's Z-axis ones).
        kind: ``mesh``, ``box``, ``cylinder`` or ``sphere``.
        mesh_path: the mesh file (meshes only).
        scale: mesh scale per axis [-], or None for 1.
        size: box sides [m], or ``(radius, length)`` for a cylinder, ``(radius,)`` for a sphere.
        rgba: URDF material colour, or None.
    """

    name: str
    frame_id: int
    offset: np.ndarray
    kind: str
    mesh_path: Path | None = None
    scale: tuple[float, float, float] | None = None
    size: tuple[float, ...] = ()
    rgba: tuple[float, float, float, float] | None = None


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split()) if text else default


def _number(shape: ET.Element, name: str) -> float:
    """A number attribute a URDF shape must have (a cylinder's ``radius``...)."""
    text = shape.get(name)
    if text is None:
        raise WbcError(f"a URDF <{shape.tag}> without its {name!r}")
    return float(text)


_CYLINDER_TURN = np.array(  # meshcat's cylinders are along Y, URDF's along Z
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


@lru_cache(maxsize=16)
def _parse(urdf: str, package_dirs: tuple[str, ...], robot_file: str | None) -> tuple[tuple, ...]:
    """``(link, index, offset, kind, mesh, scale, size, rgba)`` of every visual of a URDF.

    A refused mesh (:mod:`wbc.viz.mesh_files`) has kind ``refused`` and its
    :class:`~wbc.viz.mesh_files.MeshRefused` as ``mesh``.
    """
    path = Path(urdf)
    robot_yaml = Path(robot_file) if robot_file is not None else None
    root = ET.parse(path).getroot()
    materials = {}
    for m in root.findall("material"):
        color = m.find("color")
        if color is not None:
            materials[m.get("name")] = _floats(color.get("rgba"), (0.7, 0.7, 0.7, 1.0))
    out = []
    for link in root.findall("link"):
        for i, visual in enumerate(link.findall("visual")):
            origin = visual.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0))
            rpy = _floats(origin.get("rpy") if origin is not None else None, (0.0, 0.0, 0.0))
            offset = pin.SE3(pin.rpy.rpyToMatrix(np.array(rpy)), np.array(xyz)).homogeneous
            rgba = None
            mat = visual.find("material")
            if mat is not None:
                color = mat.find("color")
                if color is not None:
                    rgba = _floats(color.get("rgba"), (0.7, 0.7, 0.7, 1.0))
                else:
                    rgba = materials.get(mat.get("name"))
            geom = visual.find("geometry")
            shape = next(iter(geom)) if geom is not None and len(geom) else None
            if shape is None:
                continue
            mesh: Path | MeshRefused | None = None
            scale: tuple[float, ...] | None = None
            size: tuple[float, ...] = ()
            if shape.tag == "mesh":
                kind = "mesh"
                try:
                    mesh = resolve_visual_mesh(
                        shape.get("filename", ""), link.get("name", ""), path, package_dirs,
                        robot_yaml,
                    )  # fmt: skip
                except MeshRefused as exc:
                    kind, mesh = "refused", exc
                s = _floats(shape.get("scale"), (1.0, 1.0, 1.0))
                scale = None if np.allclose(s, 1.0) else s
            elif shape.tag == "box":
                kind, size = "box", _floats(shape.get("size"), (0.1, 0.1, 0.1))
            elif shape.tag == "cylinder":
                kind = "cylinder"
                size = (_number(shape, "radius"), _number(shape, "length"))
                offset = offset @ _CYLINDER_TURN
            elif shape.tag == "sphere":
                kind, size = "sphere", (_number(shape, "radius"),)
            else:
                continue
            out.append((link.get("name"), i, offset, kind, mesh, scale, size, rgba))
    return tuple(out)


def _warn(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr, flush=True)


def visual_parts(robot: Any, warn: Callable[[str], None] | None = _warn) -> list[VisualPart]:
    """The visual parts of a :class:`wbc.model.robot.RobotModel`, hidden links left out.

    A mesh that is not found, lies outside its folder or is not a mesh of its suffix
    (:func:`wbc.viz.mesh_files.resolve_visual_mesh`) is left out: the robot is drawn without
    that part and ``warn`` gets one line naming the link and the file. A run is never lost to
    its meshes; ``wbc validate`` reports them beforehand (:func:`~wbc.viz.mesh_files.check_meshes`).

    Args:
        robot: the robot model (``urdf_path``, ``package_dirs``, ``source``, ``spec``, ``model``).
        warn: called with each message (default: ``warning: ...`` on standard error; None:
            silent).
    """
    hidden = tuple(robot.spec.hidden_links)
    model = robot.model
    parts = []
    source = robot.source
    parsed = _parse(
        str(robot.urdf_path), tuple(robot.package_dirs), str(source) if source else None
    )
    for link, i, offset, kind, mesh, scale, size, rgba in parsed:
        name = f"{link}_{i}"
        if hidden and (link in hidden or name.startswith(hidden)):
            continue
        if not model.existFrame(link):
            continue
        if kind == "refused":
            if warn is not None:
                warn(f"{mesh}; the robot is drawn without it")
            continue
        fid = model.getFrameId(link)
        parts.append(VisualPart(name, fid, offset, kind, mesh, scale, size, rgba))
    return parts


def _color(rgba: tuple[float, ...] | None) -> tuple[int, float]:
    r, g, b, a = rgba if rgba is not None else (0.75, 0.75, 0.75, 1.0)
    return (int(r * 255) << 16) + (int(g * 255) << 8) + int(b * 255), float(a)


def load_parts(vis: Any, parts: list[VisualPart], prefix: str, detail: str = "simplified") -> None:
    """Send every part to ``vis`` at ``<prefix>/<part name>``.

    Args:
        vis: a ``meshcat.Visualizer``.
        parts: the parts (:func:`visual_parts`).
        prefix: the node under which they go.
        detail: one of :data:`MESH_DETAILS`; ``simplified`` draws a Collada mesh reduced and
            cached (:func:`wbc.viz.simplified_mesh.simplified_collada`), the file itself when
            it cannot be (textures).

    Raises:
        WbcError: an unknown ``detail`` or an unsupported mesh format.
    """
    from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

    from wbc.core.extras import require

    require("meshes", "drawing the robot's meshes")
    from wbc.viz.simplified_mesh import SimplifiedMeshObject, simplified_collada

    if detail not in MESH_DETAILS:
        raise WbcError(f"mesh detail must be one of {list(MESH_DETAILS)}, got {detail!r}")
    for part in parts:
        node = vis[f"{prefix}/{part.name}"]
        color, alpha = _color(part.rgba)
        material = mg.MeshPhongMaterial(color=color)
        if alpha < 1.0:
            material = mg.MeshPhongMaterial(color=color, transparent=True, opacity=alpha)
        if part.kind == "mesh":
            mesh_path = part.mesh_path
            assert mesh_path is not None  # a mesh part has its file
            suffix = mesh_path.suffix.lower()
            groups = None
            if suffix == ".dae" and detail == "simplified":
                groups = simplified_collada(mesh_path)
            if groups is not None:
                obj = SimplifiedMeshObject(groups)
                obj.path = node.path
                node.window.send(obj)
                continue
            if suffix == ".dae":
                obj = DaeMeshGeometry(str(mesh_path))  # keeps the file's own materials
                obj.path = node.path
                node.window.send(obj)
                continue
            if suffix == ".stl":
                geometry = mg.StlMeshGeometry.from_file(str(mesh_path))
            elif suffix == ".obj":
                geometry = mg.ObjMeshGeometry.from_file(str(mesh_path))
            else:
                raise WbcError(f"unsupported mesh format {mesh_path.name}")
            node.set_object(geometry, material)
        elif part.kind == "box":
            node.set_object(mg.Box(list(part.size)), material)
        elif part.kind == "cylinder":
            node.set_object(mg.Cylinder(part.size[1], part.size[0]), material)
        else:
            node.set_object(mg.Sphere(part.size[0]), material)
