"""Robot meshes for the viewer at reduced detail: simplified once, kept in the user's cache.

The panda's Collada (``.dae``) visuals hold about 127 000 triangles as text (11 MB); sent as
they are, they make every ``replay.html`` about 15 MB. :func:`simplified_collada` reads a
Collada file (``pycollada``), keeps every triangle set with its material, reduces each set to
:data:`KEEP_FRACTION` of its triangles by quadric edge collapse (``fast-simplification``, which
moves vertices along the surface to where the removed ones were, so the outline holds) and
never below :data:`MIN_TRIANGLES`. The result is cached under the user's cache folder (e.g.
``~/.cache/wbc/meshes``, ``$XDG_CACHE_HOME`` respected) by the SHA-256 of the file's content and
of the simplification settings, so each mesh is simplified once per machine; a cache that
cannot be read or written is skipped, never an error.

:class:`SimplifiedMeshObject` sends such a mesh to meshcat as one object (binary vertex and
index arrays, one material per triangle set), the shape the viewer's Collada loader gives the
original file: the node tree and the placements are the same at either detail.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import uuid
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "KEEP_FRACTION",
    "MIN_TRIANGLES",
    "MeshGroup",
    "SimplifiedMeshObject",
    "mesh_cache_dir",
    "simplified_collada",
]

KEEP_FRACTION = 0.15
"""Fraction of a triangle set's triangles kept [-]."""

MIN_TRIANGLES = 100
"""A triangle set is never reduced below this many triangles (small parts stay whole)."""

_FORMAT = 2  # bump when the cached content or the simplification changes


@dataclass(frozen=True)
class MeshGroup:
    """One triangle set of a mesh with its material (Collada's phong/lambert parameters).

    Attributes:
        vertices: ``(n, 3)`` positions in the mesh file's frame and unit (float32).
        faces: ``(m, 3)`` vertex indices (uint32), counter-clockwise seen from outside.
        normals: ``(n, 3)`` unit vertex normals (float32), or None (the viewer computes them).
        color: diffuse colour, RGB in [0, 1].
        specular: specular colour, RGB in [0, 1].
        emissive: emitted colour, RGB in [0, 1].
        shininess: phong exponent [-].
        opacity: 1 for opaque [-].
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    color: tuple[float, float, float]
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    opacity: float = 1.0


def mesh_cache_dir() -> Path:
    """Where simplified meshes are kept: ``<user cache dir>/wbc/meshes``."""
    import platformdirs

    return Path(platformdirs.user_cache_dir("wbc", appauthor=False)) / "meshes"


def _rgb(value: Any, default: tuple[float, float, float]) -> tuple[float, float, float]:
    if isinstance(value, tuple | list) and len(value) >= 3:
        return (float(value[0]), float(value[1]), float(value[2]))
    return default


def _opacity(effect: Any) -> float:
    """Opacity as the viewer's Collada loader computes it from ``<transparent>``."""
    transparent = effect.transparent
    if not isinstance(transparent, tuple | list) or effect.transparency is None:
        return 1.0
    t = float(effect.transparency)
    if effect.opaque_mode == "RGB_ZERO":
        return 1.0 - float(transparent[0]) * t
    return float(transparent[3]) * t  # A_ONE, the default


def _read_collada(path: Path) -> list[MeshGroup] | None:
    """Every triangle set of a Collada file, node transforms applied; None if textured."""
    import collada

    doc = collada.Collada(
        str(path), ignore=[collada.common.DaeUnsupportedError, collada.common.DaeBrokenRefError]
    )
    if doc.scene is None:
        return None
    with warnings.catch_warnings():
        # pycollada binds node transforms with numpy.matrix
        warnings.simplefilter("ignore", PendingDeprecationWarning)
        prims = [p for g in doc.scene.objects("geometry") for p in g.primitives()]
    groups = []
    for prim in prims:
        if isinstance(prim, collada.polylist.BoundPolylist | collada.polygons.BoundPolygons):
            prim = prim.triangleset()
        if not isinstance(prim, collada.triangleset.BoundTriangleSet) or len(prim) == 0:
            continue  # lines are not drawn by the viewer's loader either
        effect = getattr(prim.material, "effect", None)
        if effect is not None and not isinstance(effect.diffuse, tuple | list | type(None)):
            return None  # a texture: keep the file as it is
        vertices = np.asarray(prim.vertex, dtype=np.float64)
        faces = np.asarray(prim.vertex_index, dtype=np.int64).reshape(-1, 3)
        groups.append(
            MeshGroup(
                vertices=vertices,
                faces=faces,
                normals=_position_normals(prim, vertices, faces),
                color=_rgb(getattr(effect, "diffuse", None), (0.8, 0.8, 0.8)),
                specular=_rgb(getattr(effect, "specular", None), (0.0, 0.0, 0.0)),
                emissive=_rgb(getattr(effect, "emission", None), (0.0, 0.0, 0.0)),
                shininess=float(getattr(effect, "shininess", 0.0) or 0.0),
                opacity=1.0 if effect is None else _opacity(effect),
            )
        )
    return groups or None


def _position_normals(prim: Any, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray | None:
    """Per position, the mean of the file's normals at the corners that use it (unit)."""
    if prim.normal is None or prim.normal_index is None:
        return None
    normals = np.asarray(prim.normal, dtype=np.float64)
    index = np.asarray(prim.normal_index, dtype=np.int64).reshape(-1, 3)
    acc = np.zeros_like(vertices)
    np.add.at(acc, faces.ravel(), normals[index.ravel()])
    norm = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.divide(acc, norm, out=np.zeros_like(acc), where=norm > 0)


def _simplify(group: MeshGroup, keep_fraction: float, min_triangles: int) -> MeshGroup:
    import fast_simplification

    used = np.unique(group.faces)
    remap = np.full(len(group.vertices), -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    vertices, faces = group.vertices[used], remap[group.faces]
    n = len(faces)
    keep = max(min(n, min_triangles), round(keep_fraction * n))
    normals = None if group.normals is None else group.normals[used]
    if keep < n:
        simple, faces = fast_simplification.simplify(
            vertices, faces, target_reduction=1.0 - keep / n
        )
        if normals is not None:
            # each kept vertex takes the file's normal at the nearest original position, so
            # shading follows the original surface, not the coarser facets
            from scipy.spatial import cKDTree

            normals = normals[cKDTree(vertices).query(simple)[1]]
        vertices = simple
    return MeshGroup(
        np.ascontiguousarray(vertices, dtype=np.float32),
        np.ascontiguousarray(faces, dtype=np.uint32),
        None if normals is None else np.ascontiguousarray(normals, dtype=np.float32),
        group.color,
        group.specular,
        group.emissive,
        group.shininess,
        group.opacity,
    )


def _cache_key(content: bytes, keep_fraction: float, min_triangles: int) -> str:
    import fast_simplification

    version = getattr(fast_simplification, "__version__", "")
    h = hashlib.sha256(content)
    h.update(f"|format={_FORMAT}|keep={keep_fraction!r}|min={min_triangles}|fs={version}".encode())
    return h.hexdigest()


def _load_cached(path: Path) -> list[MeshGroup] | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            materials = json.loads(str(data["materials"]))
            return [
                MeshGroup(
                    data[f"v{i}"],
                    data[f"f{i}"],
                    data.get(f"n{i}"),
                    **{k: _tuple(v) for k, v in m.items()},
                )
                for i, m in enumerate(materials)
            ]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _tuple(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _store(path: Path, groups: list[MeshGroup]) -> None:
    arrays: dict[str, Any] = {}
    materials = []
    for i, g in enumerate(groups):
        arrays[f"v{i}"], arrays[f"f{i}"] = g.vertices, g.faces
        if g.normals is not None:
            arrays[f"n{i}"] = g.normals
        materials.append(
            {
                "color": g.color,
                "specular": g.specular,
                "emissive": g.emissive,
                "shininess": g.shininess,
                "opacity": g.opacity,
            }
        )
    arrays["materials"] = np.array(json.dumps(materials))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".", suffix=".npz", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except OSError:
        return  # no cache: the mesh is simplified again next time


def simplified_collada(
    path: str | Path, keep_fraction: float = KEEP_FRACTION, min_triangles: int = MIN_TRIANGLES
) -> list[MeshGroup] | None:
    """The triangle sets of a Collada file at reduced detail (cached, see the module docstring).

    Args:
        path: the ``.dae`` file.
        keep_fraction: fraction of each set's triangles kept [-].
        min_triangles: a set is not reduced below this many triangles.

    Returns:
        The simplified sets, or None when the file has no triangles or uses textures (it is
        then drawn as it is).
    """
    path = Path(path)
    stat = path.stat()
    return _simplified(str(path), stat.st_mtime_ns, stat.st_size, keep_fraction, min_triangles)


@lru_cache(maxsize=64)
def _simplified(
    path: str, mtime_ns: int, size: int, keep_fraction: float, min_triangles: int
) -> list[MeshGroup] | None:
    """:func:`simplified_collada` of one version of a file (``mtime_ns``, ``size``: its key)."""
    key = _cache_key(Path(path).read_bytes(), keep_fraction, min_triangles)
    cached = mesh_cache_dir() / f"{key}.npz"
    if cached.is_file():
        groups = _load_cached(cached)
        if groups is not None:
            return groups
    groups = _read_collada(Path(path))
    if groups is None:
        return None
    groups = [_simplify(g, keep_fraction, min_triangles) for g in groups]
    _store(cached, groups)
    return groups


def _hex(rgb: tuple[float, float, float]) -> int:
    r, g, b = (round(255 * min(max(c, 0.0), 1.0)) for c in rgb)
    return (r << 16) + (g << 8) + b


def _packed(array: np.ndarray, extcode: int, jstype: str, item_size: int) -> dict[str, Any]:
    import umsgpack

    return {
        "itemSize": item_size,
        "type": jstype,
        "array": umsgpack.Ext(extcode, np.ascontiguousarray(array).tobytes()),
        "normalized": False,
    }


class SimplifiedMeshObject:
    """A meshcat ``set_object`` command drawing :class:`MeshGroup` s as one mesh.

    One ``BufferGeometry`` (positions, normals and indices as binary arrays) with a group per
    triangle set and one ``MeshPhongMaterial`` each, as the viewer's Collada loader builds from
    the original file.

    Attributes:
        path: the meshcat node path (set before sending).
    """

    def __init__(self, groups: list[MeshGroup]):
        self.groups = groups
        self.path: Any = None

    def lower(self) -> dict[str, Any]:
        """The command as meshcat's viewer receives it (ids derived from the node path)."""
        node = self.path.lower()

        def uid(what: str) -> str:
            return str(uuid.uuid5(uuid.NAMESPACE_URL, f"wbc:{node}:{what}"))

        offsets = np.cumsum([0] + [len(g.vertices) for g in self.groups])
        vertices = np.concatenate([g.vertices for g in self.groups]).astype(np.float32)
        attributes = {"position": _packed(vertices.ravel(), 0x17, "Float32Array", 3)}
        if all(g.normals is not None for g in self.groups):
            normals = np.concatenate([g.normals for g in self.groups]).astype(np.float32)
            attributes["normal"] = _packed(normals.ravel(), 0x17, "Float32Array", 3)
        starts = offsets[:-1]
        faces = np.concatenate(
            [
                g.faces.astype(np.uint32) + np.uint32(o)
                for g, o in zip(self.groups, starts, strict=True)
            ]
        )
        groups, materials, start = [], [], 0
        for i, g in enumerate(self.groups):
            groups.append({"start": start, "count": int(g.faces.size), "materialIndex": i})
            start += int(g.faces.size)
            materials.append(
                {
                    "uuid": uid(f"material{i}"),
                    "type": "MeshPhongMaterial",
                    "color": _hex(g.color),
                    "specular": _hex(g.specular),
                    "emissive": _hex(g.emissive),
                    "shininess": g.shininess,
                    "side": 2,  # both sides: a collapse that opens a seam shows no hole
                    "transparent": g.opacity < 1.0,
                    "opacity": g.opacity,
                }
            )
        geometry_id = uid("geometry")
        geometry = {
            "uuid": geometry_id,
            "type": "BufferGeometry",
            "data": {
                "attributes": attributes,
                "index": _packed(faces.ravel(), 0x16, "Uint32Array", 1),
                "groups": groups,
            },
        }
        obj = {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [geometry],
            "materials": materials,
            "object": {
                "uuid": uid("object"),
                "type": "Mesh",
                "geometry": geometry_id,
                "material": [m["uuid"] for m in materials],
                "matrix": np.eye(4).ravel().tolist(),
            },
        }
        return {"type": "set_object", "object": obj, "path": node}
