"""Which mesh files of a URDF may be read, and whether they are meshes.

A replay page embeds the robot's mesh files (and the textures of its Collada files) byte for
byte, so a page someone shares carries whatever those files hold. A mesh is therefore read only
when both hold:

- it lies inside an allowed folder once every symbolic link is followed
  (:func:`os.path.realpath`): a ``package://PKG/...`` path inside the folder of package ``PKG``
  (a ``..`` that leaves it is refused), any other path inside the URDF's folder or the robot
  YAML's folder;
- it parses as a mesh of its suffix: ``.stl`` (binary or ASCII), ``.obj`` (Wavefront text with
  vertices and faces), ``.dae`` (Collada, read by pycollada, without a document type
  declaration); a Collada file's textures are under the same rule and must be PNG or JPEG.

:func:`check_meshes` lists what would be refused (``wbc validate`` reports it, so a robot it
calls valid draws all its meshes); :func:`resolve_visual_mesh` is what the viewer and the replay
writer use. This module imports neither meshcat nor Pinocchio.
"""

from __future__ import annotations

import math
import os
import struct
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from wbc.core.errors import WbcError, one_line
from wbc.core.safe_yaml import excerpt

__all__ = ["MESH_SUFFIXES", "MeshRefused", "check_meshes", "mesh_roots", "resolve_visual_mesh"]

MESH_SUFFIXES = (".stl", ".obj", ".dae")
"""The mesh formats drawn (lower case)."""

_COLLADA_NS = "{http://www.collada.org/2005/11/COLLADASchema}"

_OBJ_KEYWORDS = frozenset(
    [
        "v",
        "vt",
        "vn",
        "vp",
        "f",
        "l",
        "p",
        "g",
        "o",
        "s",
        "mg",
        "mtllib",
        "usemtl",
        "maplib",
        "usemap",
        "lod",
        "shadow_obj",
        "trace_obj",
        "ctech",
        "stech",
        "cstype",
        "deg",
        "bmat",
        "step",
        "curv",
        "curv2",
        "surf",
        "parm",
        "trim",
        "hole",
        "scrv",
        "sp",
        "end",
        "con",
        "bevel",
        "c_interp",
        "d_interp",
    ]
)
"""Statements of a Wavefront OBJ file."""


class MeshRefused(WbcError):
    """A visual mesh of a URDF that is not read (not found, outside its folder, not a mesh).

    Attributes:
        where: the robot file (or URDF) the mesh belongs to.
        link: the URDF link whose ``<visual>`` names it.
        filename: the ``filename`` attribute as written in the URDF.
        cause: why it is not read.
    """

    def __init__(self, where: str, link: str, filename: str, cause: str):
        self.where, self.link, self.filename, self.cause = where, link, filename, cause
        shown = excerpt(filename, 100)
        super().__init__(f"{where}: link {excerpt(link)}: mesh {shown} {one_line(cause, 200)}")


def _inside(path: str, root: str) -> bool:
    return path == root or path.startswith(root.rstrip(os.sep) + os.sep)


def _real(path: Path | str) -> str:
    return os.path.realpath(path)


def mesh_roots(urdf: Path, robot_file: Path | None) -> list[str]:
    """The folders a URDF's plain (not ``package://``) mesh paths may lie in (real paths).

    Args:
        urdf: the URDF file.
        robot_file: the robot YAML that names it (None: none).
    """
    roots = [_real(Path(urdf).parent)]
    if robot_file is not None:
        folder = _real(Path(robot_file).parent)
        if folder not in roots:
            roots.append(folder)
    return roots


def _package_path(rest: str, package_dirs: Sequence[str]) -> tuple[str, str] | str:
    """``(real path, package root)`` of ``PKG/sub/path`` in the first package folder holding it.

    Returns:
        The pair, or the cause why none is usable.
    """
    package, _, inner = rest.partition("/")
    if package in ("", ".", "..") or not inner:
        return "is not package://PACKAGE/PATH"
    outside = None
    for d in package_dirs:
        # the package folder may itself be a link (an installed package's share folder); what
        # is inside it may not leave it
        root = _real(Path(d) / package)
        candidate = _real(Path(d) / package / inner)
        if not os.path.isfile(candidate):
            continue
        if not _inside(candidate, root):
            outside = f"leaves the folder of package {excerpt(package)} (it resolves outside it)"
            continue
        return candidate, root
    if outside is not None:
        return f"refused: {outside}"
    return f"not found in the package folders {list(package_dirs)}"


def resolve_visual_mesh(
    filename: str,
    link: str,
    urdf: Path,
    package_dirs: Sequence[str],
    robot_file: Path | None = None,
) -> Path:
    """The file of a URDF ``<mesh filename=...>``, checked (see the module's rules).

    Args:
        filename: the attribute as written (``package://``, ``file://``, relative or absolute).
        link: the link it belongs to (for the message).
        urdf: the URDF file.
        package_dirs: the folders ``package://`` names are looked up in.
        robot_file: the robot YAML (its folder is allowed too; None: only the URDF's).

    Returns:
        The real path of the mesh.

    Raises:
        MeshRefused: it is not found, lies outside its folder, or is not a mesh of its suffix.
    """
    where = Path(robot_file).name if robot_file is not None else Path(urdf).name
    try:
        if filename.startswith("package://"):
            found = _package_path(filename[len("package://") :], package_dirs)
            if isinstance(found, str):
                raise MeshRefused(where, link, filename, found)
            path, root = found
            roots = [root]
        else:
            raw = filename[len("file://") :] if filename.startswith("file://") else filename
            if not raw:
                raise MeshRefused(where, link, filename, "has no file name")
            given = Path(raw)
            path = _real(given if given.is_absolute() else Path(urdf).parent / given)
            roots = mesh_roots(urdf, robot_file)
            if not os.path.isfile(path):
                raise MeshRefused(where, link, filename, "not found")
            if not any(_inside(path, r) for r in roots):
                cause = "refused: it resolves outside the URDF's and the robot file's folders"
                raise MeshRefused(where, link, filename, cause)
        suffix = Path(path).suffix.lower()
        if suffix not in MESH_SUFFIXES:
            cause = f"refused: unsupported mesh format {suffix or '(no suffix)'}; drawn: "
            raise MeshRefused(where, link, filename, cause + ", ".join(MESH_SUFFIXES))
        stat = os.stat(path)
        problem = _content_problem(path, stat.st_size, stat.st_mtime_ns, tuple(roots))
    except (OSError, ValueError) as exc:  # a NUL in the name, an unreadable file...
        raise MeshRefused(where, link, filename, f"cannot be read ({exc})") from exc
    if problem:
        raise MeshRefused(where, link, filename, f"refused: {problem}")
    return Path(path)


@lru_cache(maxsize=256)
def _content_problem(path: str, size: int, mtime_ns: int, roots: tuple[str, ...]) -> str:
    """Why the file at ``path`` is not a mesh of its suffix ('' if it is); cached per version."""
    del size, mtime_ns  # in the cache key only: a changed file is checked again
    suffix = Path(path).suffix.lower()
    if suffix == ".stl":
        return _stl_problem(Path(path).read_bytes())
    if suffix == ".obj":
        return _obj_problem(Path(path).read_bytes())
    return _collada_problem(Path(path), roots)


def _printable(data: bytes) -> bool:
    return all(32 <= b < 127 or b in (9, 10, 13) for b in data)


def _stl_problem(data: bytes) -> str:
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if count > 0 and len(data) == 84 + 50 * count and not _printable(data[84:]):
            return ""  # binary STL: the triangle count matches the size, the body is binary
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        return "not an STL file (neither a binary STL of matching size nor ASCII STL)"
    return _ascii_stl_problem(text.split())


def _floats_ok(tokens: list[str]) -> bool:
    try:
        return all(math.isfinite(float(t)) for t in tokens)
    except ValueError:
        return False


def _ascii_stl_problem(tokens: list[str]) -> str:
    bad = "not an STL file (ASCII STL is solid, facet normal, outer loop, vertex ..., endsolid)"
    if not tokens or tokens[0].lower() != "solid":
        return bad
    i, n, facets = 1, len(tokens), 0
    low = [t.lower() for t in tokens]
    while i < n and low[i] not in ("facet", "endsolid"):
        i += 1  # the solid's name
    while i < n and low[i] == "facet":
        # facet normal nx ny nz outer loop (vertex x y z) x3 endloop endfacet
        chunk = low[i : i + 21]
        if len(chunk) < 21 or chunk[1] != "normal" or chunk[5:7] != ["outer", "loop"]:
            return bad
        if [chunk[7], chunk[11], chunk[15]] != ["vertex"] * 3 or chunk[19:21] != [
            "endloop",
            "endfacet",
        ]:
            return bad
        numbers = tokens[i + 2 : i + 5] + [tokens[i + k + d] for k in (8, 12, 16) for d in range(3)]
        if not _floats_ok(numbers):
            return bad
        facets += 1
        i += 21
    if i >= n or low[i] != "endsolid" or facets == 0:
        return bad
    return ""


def _obj_problem(data: bytes) -> str:
    bad = "not a Wavefront OBJ file"
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return f"{bad} (not UTF-8 text)"
    vertices = faces = 0
    for number, line in enumerate(text.splitlines(), 1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        key = words[0]
        if key not in _OBJ_KEYWORDS:
            return f"{bad} (line {number} starts with {excerpt(key, 20)})"
        if key == "v":
            if len(words) < 4 or not _floats_ok(words[1:]):
                return f"{bad} (line {number}: a vertex needs 3 numbers)"
            vertices += 1
        elif key == "f":
            corners = [w.split("/")[0] for w in words[1:]]
            if len(corners) < 3 or not all(c.lstrip("-").isdigit() for c in corners):
                return f"{bad} (line {number}: a face needs 3 vertex indices)"
            faces += 1
    if vertices == 0 or faces == 0:
        return f"{bad} (no vertices or no faces)"
    return ""


def _image_problem(path: str) -> str:
    with open(path, "rb") as f:
        head = f.read(8)
    if head.startswith(b"\x89PNG\r\n\x1a\n") or head.startswith(b"\xff\xd8\xff"):
        return ""
    return "not a PNG or JPEG image"


def _collada_problem(path: Path, roots: tuple[str, ...]) -> str:
    with open(path, "rb") as f:
        head = f.read(4096)
    if b"<!DOCTYPE" in head.upper() or b"<!ENTITY" in head.upper():
        return "a Collada file with a document type declaration (entities) is not read"
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        return f"not a Collada file (not XML: {exc})"
    if not root.tag.endswith("COLLADA"):
        return f"not a Collada file (its root element is {excerpt(root.tag, 60)})"
    import collada

    try:
        doc = collada.Collada(
            str(path),
            ignore=[collada.common.DaeUnsupportedError, collada.common.DaeBrokenRefError],
        )
    except Exception as exc:  # pycollada raises many kinds on a broken file
        return f"not a Collada file ({excerpt(exc, 80, quote=False)})"
    if not list(doc.geometries):
        return "a Collada file without geometry"
    # the textures the viewer embeds (as pinocchio's DaeMeshGeometry finds them)
    images = root.find(f"{_COLLADA_NS}library_images")
    for element in images.iter() if images is not None else ():
        text = element.text
        if "init_from" not in element.tag or text is None or not text.strip():
            continue
        # the text as it is, as the viewer's loader takes it (surrounding space included)
        given, shown = Path(text), excerpt(text.strip(), 60)
        image = _real(given if given.is_absolute() else path.parent / given)
        if not any(_inside(image, r) for r in roots):
            return f"its texture {shown} lies outside the folder"
        if not os.path.isfile(image):
            return f"its texture {shown} is not found"
        problem = _image_problem(image)
        if problem:
            return f"its texture {shown} is {problem}"
    return ""


def _visual_meshes(urdf: Path) -> list[tuple[str, int, str]]:
    """``(link, index, filename)`` of every ``<visual>`` mesh of a URDF, in order."""
    out = []
    for link in ET.parse(urdf).getroot().findall("link"):
        for i, visual in enumerate(link.findall("visual")):
            geom = visual.find("geometry")
            mesh = geom.find("mesh") if geom is not None else None
            if mesh is not None:
                out.append((link.get("name", ""), i, mesh.get("filename", "")))
    return out


def check_meshes(robot: Any) -> list[str]:
    """Every problem of the visual meshes of a robot, one line each (empty: all are drawn).

    What is refused here is left out of a replay and of the live viewer with a warning
    (:func:`wbc.viz.robot_visuals.visual_parts`); ``wbc validate`` reports it.

    Args:
        robot: a :class:`wbc.model.robot.RobotModel` (its ``urdf_path``, ``package_dirs`` and
            ``source``, the robot YAML).

    Returns:
        The messages, each naming the robot file, the link and the mesh.
    """
    hidden = tuple(robot.spec.hidden_links)
    problems = []
    try:
        meshes = _visual_meshes(Path(robot.urdf_path))
    except (OSError, ET.ParseError) as exc:
        return [f"{Path(robot.urdf_path).name}: cannot read its visuals ({exc})"]
    for link, i, filename in meshes:
        if hidden and (link in hidden or f"{link}_{i}".startswith(hidden)):
            continue  # not drawn (as in visual_parts)
        try:
            resolve_visual_mesh(filename, link, robot.urdf_path, robot.package_dirs, robot.source)
        except MeshRefused as exc:
            problems.append(str(exc))
    return problems
