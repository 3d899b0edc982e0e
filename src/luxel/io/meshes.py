"""Loading triangle meshes from OBJ (+MTL), PLY and glTF 2.0 files.

:func:`load_mesh` returns a list of :class:`MeshData`: plain arrays in the file's own
vertex order (vertices are never merged or reordered, faces keep their winding), with
polygons triangulated as fans ``(0, i, i + 1)``, which is exact for the convex polygons
these formats carry.

Formats
    ``.obj``
        Wavefront OBJ with its ``.mtl`` libraries: ``v``, ``vt``, ``vn``, ``f`` with
        positive or negative (relative) indices, ``usemtl``, ``mtllib``; CRLF line ends,
        tabs, trailing ``\\`` continuations. One MeshData per material, in order of first
        use (a file without materials gives one MeshData named after the first ``o``/``g``
        or the file). MTL: ``Kd`` -> base_color, ``map_Kd`` -> base_color_texture (sRGB
        decoded), ``Ke`` -> emission. A missing ``.mtl`` or an unknown material name is
        logged and gets the default material.
    ``.ply``
        ASCII, binary little- and big-endian; vertex properties ``x y z``, ``nx ny nz``,
        texture coordinates as ``u v``, ``s t``, ``texture_u texture_v`` or ``texture_s
        texture_t``; faces as a list property ``vertex_indices`` (or ``vertex_index``).
        Other elements are skipped. One MeshData named after the file.
    ``.gltf``, ``.glb``
        glTF 2.0: every triangle primitive (modes 4, 5, 6) of every mesh instanced by the
        default scene, with the node hierarchy's transforms applied (normals by the
        inverse transpose; winding reversed where the determinant is negative, as the
        glTF 2.0 specification, section 3.7.2.1, requires). Buffers and images embedded,
        in data URIs or in files beside the ``.gltf``. Material: ``baseColorFactor`` ->
        base_color, ``baseColorTexture`` -> base_color_texture, ``emissiveFactor`` (times
        ``KHR_materials_emissive_strength``) -> emission, ``normalTexture`` ->
        normal_texture (plain data, decoded to [-1, 1]; its ``scale`` -> normal_scale).
        A ``TANGENT`` attribute -> tangents (xyz by the node's matrix, ``w`` negated
        where it mirrors). One MeshData per primitive.

Why own parsers
    trimesh 5.2.5 resolves the Cornell box's negative OBJ indices to the wrong vertices
    (with and without ``maintain_order``), reorders mixed triangle/quad PLY faces, and
    quantises glTF colour factors to 8 bits; these readers keep the file exact.

Conventions
    Texture coordinates follow OpenGL: ``v = 0`` is the bottom of the image. OBJ and PLY
    already store them so; glTF stores ``v`` downwards and is converted (``v -> 1 - v``).
    glTF tangents need no change for that: their bitangent ``w cross(n, t)`` points up
    the image (the normal texture's +Y, glTF 2.0 section 3.9.3), which is +v here.
    Normals are normalised (zero normals stay zero). Colours are linear RGB.

Errors
    A missing or unparsable file, a NaN or infinite vertex, an index out of range or a
    mesh without triangles raise :class:`luxel.errors.LuxelError` naming the file and the
    mesh (or line, element, accessor, node).

Limits
    Every count a file declares (a PLY element's rows, a glTF accessor's elements, the
    triangles a glTF scene instances) is checked against the data the file actually
    holds and against :data:`luxel.util.limits.MAX_MESH_VERTICES` and
    :data:`~luxel.util.limits.MAX_MESH_TRIANGLES` before anything is allocated for it;
    an excess is one line naming the file, the element and the limit. A glTF node
    hierarchy must be a set of disjoint trees (glTF 2.0, section 3.5.3): a node that is
    its own descendant or has two parents is refused, instead of looping or instancing
    exponentially. The file, an MTL library and a glTF buffer or image must be regular
    files: a folder, a named pipe, a device or a symbolic-link loop is named as such.
    An MTL library named several times is read once, and a texture named by several
    materials is decoded once.
"""

from __future__ import annotations

import base64
import binascii
import errno
import json
import logging
import math
import os
import stat
import struct
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any
from urllib.parse import unquote, unquote_to_bytes, urlsplit

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError, shorten
from luxel.io.access import admit
from luxel.io.images import decode_image_stored, read_image_stored, stored_to_linear
from luxel.util.limits import MAX_MESH_TEXELS, MAX_MESH_TRIANGLES, MAX_MESH_VERTICES

__all__ = ["MeshData", "MeshMaterial", "MESH_EXTENSIONS", "load_mesh"]

logger = logging.getLogger(__name__)

#: Extensions :func:`load_mesh` understands.
MESH_EXTENSIONS = (".obj", ".ply", ".gltf", ".glb")

#: Base colour of a material a file names but does not define (MTL's default Kd is 0.8).
DEFAULT_BASE_COLOR = (0.8, 0.8, 0.8)


@dataclass(eq=False)
class MeshMaterial:
    """The material a mesh file assigns to a mesh.

    Attributes
    ----------
    name : str
    base_color : (3,) tuple of float
        Linear RGB albedo (OBJ ``Kd``, glTF ``baseColorFactor``).
    base_color_texels : (H, W, 3) uint8 or float32, or None
        The base colour texture at the precision the file stores it (row 0 = top):
        uint8 codes of ``base_color_encoding`` (``"srgb8"``) for an 8-bit image, else
        linear float32. For glTF the factor is already multiplied in (the specification
        multiplies them; a factor other than 1 makes linear float32 texels), so the
        texture *replaces* ``base_color``. ``base_color_texture`` gives it as linear
        float32.
    base_color_encoding : str
        ``"float32"``, ``"srgb8"`` or ``"linear8"`` (``luxel.io.images.ENCODINGS``).
    emission : (3,) tuple of float
        Emitted radiance (OBJ ``Ke``, glTF ``emissiveFactor`` x strength).
    normal_texture : (H, W, 3) float32 or None
        Tangent-space normal map (glTF ``normalTexture``), decoded from ``0.5 n + 0.5``
        to [-1, 1], row 0 = top, x along +u, y along +v (OpenGL convention).
    normal_scale : float
        glTF ``normalTexture.scale``: multiplies the map's x and y.
    """

    name: str
    base_color: tuple[float, float, float] = DEFAULT_BASE_COLOR
    base_color_texels: NDArray[Any] | None = None
    base_color_encoding: str = "float32"
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal_texture: NDArray[np.float32] | None = None
    normal_scale: float = 1.0

    @property
    def base_color_texture(self) -> NDArray[np.float32] | None:
        """The base colour texture as linear float32 RGB (a decoded copy for 8-bit
        codes), or None."""
        if self.base_color_texels is None:
            return None
        return stored_to_linear(self.base_color_texels, self.base_color_encoding)


@dataclass(eq=False)
class MeshData:
    """One triangle mesh as loaded from a file.

    Attributes
    ----------
    name : str
    positions : (V, 3) float64
    indices : (F, 3) int64
        Vertex indices of each triangle, counter-clockwise seen from the front.
    normals : (V, 3) float64 or None
        Unit per-vertex shading normals, where the file has them.
    uvs : (V, 2) float64 or None
        Texture coordinates, OpenGL convention (v = 0 at the image bottom).
    material : MeshMaterial or None
    tangents : (V, 4) float64 or None
        Unit tangents (xyz) and bitangent sign (w = +1 or -1), where the file has them
        (glTF ``TANGENT``); see :mod:`luxel.shapes.tangents` for meshes without.
    """

    name: str
    positions: NDArray[np.float64]
    indices: NDArray[np.int64]
    normals: NDArray[np.float64] | None = None
    uvs: NDArray[np.float64] | None = None
    material: MeshMaterial | None = None
    tangents: NDArray[np.float64] | None = None


def load_mesh(path: str | PathLike[str]) -> list[MeshData]:
    """Load all triangle meshes of a file.

    Parameters
    ----------
    path : path-like
        ``.obj``, ``.ply``, ``.gltf`` or ``.glb``.

    Returns
    -------
    list of MeshData, at least one; each validated (finite, indices in range, F >= 1).

    Raises
    ------
    LuxelError
        Missing, unparsable or invalid file.
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in MESH_EXTENSIONS:
        raise LuxelError(
            f"unknown mesh format '{ext}' (supported: {', '.join(MESH_EXTENSIONS)})",
            file=p,
        )
    problem = _not_a_file(p)
    if problem:
        raise LuxelError(f"mesh {problem}", file=p)
    admit(p)  # (a scene's reader admitted it already; a direct call within one, here)
    try:
        if ext == ".obj":
            meshes = _load_obj(p)
        elif ext == ".ply":
            meshes = [_load_ply(p)]
        else:
            meshes = _load_gltf(p)
    except LuxelError as e:
        raise LuxelError(e.problem, file=e.file or p, element=e.element) from None
    except Exception as e:  # a parser failing on garbage is a bad file, not a luxel bug
        text = " ".join(str(e).split())  # one line, however the exception words it
        text = text if len(text) <= 200 else text[:197] + "..."
        raise LuxelError(f"cannot parse mesh ({type(e).__name__}: {text})", file=p) from e
    if not meshes:
        raise LuxelError("file contains no triangles", file=p)
    vertices = sum(m.positions.shape[0] for m in meshes)
    triangles = sum(m.indices.shape[0] for m in meshes)
    if triangles > MAX_MESH_TRIANGLES or vertices > MAX_MESH_VERTICES:
        raise LuxelError(
            f"{vertices} vertices and {triangles} triangles are more than luxel reads "
            f"from one file ({MAX_MESH_VERTICES} vertices, {MAX_MESH_TRIANGLES} "
            "triangles: luxel.util.limits)",
            file=p,
        )
    for m in meshes:
        _validate(m, p)
    return meshes


# ---------------------------------------------------------------------------------------
# Validation and small helpers
# ---------------------------------------------------------------------------------------


def _not_a_file(p: Path) -> str | None:
    """Why ``p`` is not a regular file luxel can read, or None if it is one."""
    try:
        mode = os.stat(p).st_mode
    except ValueError:  # os.stat refuses names with NUL bytes
        return "file name contains a NUL byte"
    except OSError as err:
        if err.errno == errno.ENOENT or err.errno == errno.ENOTDIR:
            return "file not found"
        if err.errno == errno.ELOOP:
            return "file is a symbolic-link loop"
        return f"file cannot be read ({os.strerror(err.errno or 0)})"
    if stat.S_ISDIR(mode):
        return "file is a folder"
    if not stat.S_ISREG(mode):
        return "file is not a regular file (a device, a named pipe or a socket)"
    return None


def _shown(value: object) -> str:
    """``repr`` of a value read from a file, shortened (a 400-digit count)."""
    return shorten(repr(value))


def _validate(m: MeshData, file: Path) -> None:
    where = f"mesh '{m.name}'"
    if m.indices.shape[0] == 0:
        raise LuxelError("mesh has no triangles", file=file, element=where)
    bad = ~np.isfinite(m.positions).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise LuxelError(
            f"vertex {i} has a non-finite position {tuple(m.positions[i])}",
            file=file,
            element=where,
        )
    n = m.positions.shape[0]
    if m.indices.min() < 0 or m.indices.max() >= n:
        i = int(m.indices.max() if m.indices.max() >= n else m.indices.min())
        raise LuxelError(
            f"vertex index {i} out of range (mesh has {n} vertices)",
            file=file,
            element=where,
        )
    for label, arr in (
        ("normal", m.normals),
        ("texture coordinate", m.uvs),
        ("tangent", m.tangents),
    ):
        if arr is not None and not np.isfinite(arr).all():
            i = int(np.argmax(~np.isfinite(arr).all(axis=1)))
            raise LuxelError(
                f"vertex {i} has a non-finite {label}", file=file, element=where
            )


def _normalized(n: NDArray[np.float64]) -> NDArray[np.float64]:
    # Scaled by the largest component first, so that 1e300 does not overflow; an
    # infinite component gives NaN, which _validate names.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        scale = np.abs(n).max(axis=1, keepdims=True) if n.size else np.ones((0, 1))
        m = np.divide(n, scale, out=np.zeros_like(n), where=scale > 0)
        length = np.linalg.norm(m, axis=1, keepdims=True)
        out = np.divide(m, length, out=np.zeros_like(n), where=length > 0)
    out[~np.isfinite(scale[:, 0])] = np.nan
    return out


def _fan(counts: NDArray[np.int64], flat: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons given their vertex counts and concatenated indices."""
    if counts.size == 0:
        return np.zeros((0, 3), np.int64)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    ntri = np.maximum(counts - 2, 0)
    first = np.repeat(starts, ntri)
    # k-th triangle of a polygon uses corners 0, k + 1, k + 2.
    k = np.arange(ntri.sum()) - np.repeat(np.cumsum(ntri) - ntri, ntri)
    tri = np.stack([first, first + k + 1, first + k + 2], axis=1)
    return flat[tri]


# ---------------------------------------------------------------------------------------
# OBJ and MTL
# ---------------------------------------------------------------------------------------


def _logical_lines(path: Path):
    """(line number, tokens) of each non-empty line; comments and ``\\`` joins removed."""
    text = path.read_bytes().decode("utf-8", errors="replace")
    pending: list[str] = []
    start = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if not pending:
            start = number
        line = line.split("#", 1)[0].rstrip()
        if line.endswith("\\"):
            pending.append(line[:-1])
            continue
        tokens = " ".join([*pending, line]).split()
        pending = []
        if tokens:
            yield start, tokens


def _parse_mtl(
    path: Path, textures: dict[Path, NDArray[np.float32]]
) -> dict[str, MeshMaterial]:
    """The materials of an MTL library; ``textures`` caches decoded ``map_Kd`` images
    by path across the libraries of one OBJ file."""
    materials: dict[str, MeshMaterial] = {}
    current: MeshMaterial | None = None
    for number, tokens in _logical_lines(path):
        key, args = tokens[0], tokens[1:]
        try:
            if key == "newmtl":
                name = " ".join(args)
                current = materials[name] = MeshMaterial(name=name)
            elif current is None:
                continue
            elif key == "Kd":
                current.base_color = _rgb(args)
            elif key == "Ke":
                current.emission = _rgb(args)
            elif key == "map_Kd" and args:
                # Options ("-s 1 1 1 ...") come first; the file name is last.
                tex = path.parent / args[-1]
                if tex not in textures:
                    admit(tex, file=path, element=f"line {number}: map_Kd")
                    textures[tex] = read_image_stored(tex, srgb=True)
                current.base_color_texels, current.base_color_encoding = textures[tex]
        except ValueError as e:
            raise LuxelError(
                f"bad '{key}' statement ({e})", file=path, element=f"line {number}"
            ) from None
    return materials


def _rgb(args: list[str]) -> tuple[float, float, float]:
    values = [float(a) for a in args[:3]]
    if len(values) == 1:  # "Kd 0.5" is grey
        values *= 3
    if len(values) != 3:
        raise ValueError("expected 3 numbers")
    return (values[0], values[1], values[2])


def _load_obj(path: Path) -> list[MeshData]:
    v: list[list[float]] = []
    vt: list[list[float]] = []
    vn: list[list[float]] = []
    materials: dict[str, MeshMaterial] = {}
    libraries: set[Path] = set()  # read once each, however often they are named
    textures: dict[Path, NDArray[np.float32]] = {}
    # Per group key (material name or None): triangles as (vi, ti, ni) corner triples.
    groups: dict[str | None, list[tuple[int, int, int]]] = {}
    group_lines: dict[str | None, int] = {}
    current: str | None = None
    first_name: str | None = None

    def resolve(token: str, count: int, number: int) -> int:
        i = int(token)
        j = i - 1 if i > 0 else count + i  # negative: relative to the vertices so far
        if i == 0 or not 0 <= j < count:
            raise LuxelError(
                f"index {_shown(i)} out of range (1..{count} defined so far)",
                file=path,
                element=f"mesh '{current or first_name or path.stem}', line {number}",
            )
        return j

    for number, tokens in _logical_lines(path):
        key = tokens[0]
        try:
            if key == "v":
                v.append([float(x) for x in tokens[1:4]])
                if len(v[-1]) != 3:
                    raise ValueError("a vertex needs 3 coordinates")
            elif key == "vt":
                uv = [float(x) for x in tokens[1:3]]
                vt.append(uv + [0.0] * (2 - len(uv)))
            elif key == "vn":
                vn.append([float(x) for x in tokens[1:4]])
                if len(vn[-1]) != 3:
                    raise ValueError("a normal needs 3 coordinates")
            elif key == "f":
                corners = []
                for corner in tokens[1:]:
                    parts = corner.split("/")
                    vi = resolve(parts[0], len(v), number)
                    ti = (
                        resolve(parts[1], len(vt), number)
                        if len(parts) > 1 and parts[1]
                        else -1
                    )
                    ni = (
                        resolve(parts[2], len(vn), number)
                        if len(parts) > 2 and parts[2]
                        else -1
                    )
                    corners.append((vi, ti, ni))
                if len(corners) < 3:
                    raise ValueError("a face needs at least 3 vertices")
                tris = groups.setdefault(current, [])
                group_lines.setdefault(current, number)
                for k in range(1, len(corners) - 1):
                    tris += (corners[0], corners[k], corners[k + 1])
            elif key == "usemtl":
                current = " ".join(tokens[1:])
            elif key in ("o", "g") and first_name is None and len(tokens) > 1:
                first_name = " ".join(tokens[1:])
            elif key == "mtllib":
                for lib in _mtl_candidates(path, tokens[1:]):
                    if lib in libraries:
                        continue
                    libraries.add(lib)
                    problem = _not_a_file(lib)
                    if problem is None:
                        admit(lib, file=path, element=f"line {number}: mtllib")
                        materials.update(_parse_mtl(lib, textures))
                    else:
                        logger.warning("%s: material library %s: %s", path, lib, problem)
        except ValueError as e:
            raise LuxelError(
                f"bad '{key}' statement ({e})", file=path, element=f"line {number}"
            ) from None

    positions = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    uvs_all = np.asarray(vt, dtype=np.float64).reshape(-1, 2)
    normals_all = np.asarray(vn, dtype=np.float64).reshape(-1, 3)
    meshes = []
    for key, corners in groups.items():
        c = np.asarray(corners, dtype=np.int64).reshape(-1, 3)
        has_uv = bool((c[:, 1] >= 0).all())
        has_n = bool((c[:, 2] >= 0).all())
        if not has_uv:
            c[:, 1] = -1
        if not has_n:
            c[:, 2] = -1
        # One output vertex per distinct (v, vt, vn) corner. np.unique sorts by the
        # position index first, so the file's vertex order is kept.
        unique, inverse = np.unique(c, axis=0, return_inverse=True)
        name = key if key is not None else (first_name or path.stem)
        material = None
        if key is not None:
            material = materials.get(key)
            if material is None:
                logger.warning("%s: material '%s' is not defined", path, key)
                material = MeshMaterial(name=key)
        meshes.append(
            MeshData(
                name=name,
                positions=positions[unique[:, 0]],
                indices=inverse.reshape(-1, 3).astype(np.int64),
                normals=_normalized(normals_all[unique[:, 2]]) if has_n else None,
                uvs=uvs_all[unique[:, 1]] if has_uv else None,
                material=material,
            )
        )
    return meshes


def _mtl_candidates(obj: Path, args: list[str]) -> list[Path]:
    # A library name may contain spaces; try the whole rest of the line first.
    whole = obj.parent / " ".join(args)
    if _not_a_file(whole) is None or len(args) == 1:
        return [whole]
    return [obj.parent / a for a in args]


# ---------------------------------------------------------------------------------------
# PLY
# ---------------------------------------------------------------------------------------

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_UV_NAMES = (
    ("u", "v"),
    ("s", "t"),
    ("texture_u", "texture_v"),
    ("texture_s", "texture_t"),
)
_PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")

# A property is (name, scalar type code) or, for a list, (name, (count code, item code)).
_PlyProperty = tuple[str, str | tuple[str, str]]
# An element is (name, declared rows, properties).
_PlyElement = tuple[str, int, list[_PlyProperty]]


def _load_ply(path: Path) -> MeshData:
    data = path.read_bytes()
    if not data.startswith(b"ply"):
        raise LuxelError("not a PLY file (it does not start with 'ply')")
    end = data.find(b"end_header")
    if end < 0:
        raise LuxelError("not a PLY file (no 'end_header')")
    fmt, elements = _ply_header(data[:end].decode("ascii", "replace"))
    newline = data.find(b"\n", end)
    body = memoryview(data)[newline + 1 :] if newline >= 0 else memoryview(b"")
    if fmt == "ascii":
        parsed = _ply_ascii(body, elements)
    else:
        parsed = _ply_binary(body, elements, "<" if "little" in fmt else ">")

    vertex = parsed.get("vertex")
    if vertex is None or not all(k in vertex for k in "xyz"):
        raise LuxelError("PLY file has no vertex x, y, z")

    def column(name: str) -> NDArray:
        values = vertex[name]
        if isinstance(values, tuple):
            raise LuxelError(f"vertex property '{name}' is a list, not a number",
                             element="element 'vertex'")  # fmt: skip
        return values

    positions = np.stack([column(k) for k in "xyz"], axis=1).astype(np.float64)
    normals = None
    if all(k in vertex for k in ("nx", "ny", "nz")):
        normals = _normalized(
            np.stack([column(k) for k in ("nx", "ny", "nz")], axis=1).astype(np.float64)
        )
    uvs = None
    for a, b in _UV_NAMES:
        if a in vertex and b in vertex:
            uvs = np.stack([column(a), column(b)], axis=1).astype(np.float64)
            break
    face = parsed.get("face", {})
    key = "vertex_indices" if "vertex_indices" in face else "vertex_index"
    polys = face.get(key)
    if polys is None:
        indices = np.zeros((0, 3), np.int64)
    elif not isinstance(polys, tuple):
        raise LuxelError(f"face property '{key}' is a number, not a list",
                         element="element 'face'")  # fmt: skip
    else:
        counts, flat = polys
        if flat.dtype.kind == "f":  # a list of float indices: whole numbers only
            if not (np.isfinite(flat) & (flat == np.round(flat))).all():
                raise LuxelError(f"face property '{key}' holds indices that are not "
                                 "whole numbers", element="element 'face'")  # fmt: skip
            with np.errstate(invalid="ignore"):
                flat = np.clip(flat, -(2.0**62), 2.0**62).astype(np.int64)
        indices = _fan(counts, flat.astype(np.int64))
    return MeshData(path.stem, positions, indices, normals, uvs, None)


def _ply_header(text: str) -> tuple[str, list[_PlyElement]]:
    """The format and the elements a PLY header declares, every count checked against
    the limits."""
    fmt = None
    elements: list[_PlyElement] = []
    for number, line in enumerate(text.splitlines()[1:], start=2):
        t = line.split()
        if not t or t[0] in ("comment", "obj_info"):
            continue
        where = f"header line {number}"
        if t[0] == "format":
            if len(t) < 2:
                raise LuxelError("'format' names no format", element=where)
            fmt = t[1]
        elif t[0] == "element":
            if len(t) != 3:
                raise LuxelError("an element needs a name and a count", element=where)
            elements.append((t[1], _ply_count(t[1], t[2]), []))
        elif t[0] == "property":
            if not elements:
                raise LuxelError("a property before any element", element=where)
            name, _, props = elements[-1]
            if len(t) >= 2 and t[1] == "list":
                if len(t) != 5:
                    raise LuxelError("a list property needs a count type, an item type "
                                     "and a name", element=where)  # fmt: skip
                count_type, item_type = _ply_type(t[2], where), _ply_type(t[3], where)
                if count_type[0] == "f":
                    raise LuxelError(f"the length of list '{t[4]}' must have an integer "
                                     f"type, not {t[2]}", element=where)  # fmt: skip
                prop: _PlyProperty = (t[4], (count_type, item_type))
            elif len(t) == 3:
                prop = (t[2], _ply_type(t[1], where))
            else:
                raise LuxelError("a property needs a type and a name", element=where)
            if any(p == prop[0] for p, _ in props):
                raise LuxelError(f"element '{name}' has two properties named "
                                 f"{_shown(prop[0])}", element=where)  # fmt: skip
            props.append(prop)
    if fmt not in _PLY_FORMATS:
        raise LuxelError(f"unknown PLY format {_shown(fmt)} (luxel reads "
                         f"{', '.join(_PLY_FORMATS)})")  # fmt: skip
    return fmt, elements


def _ply_type(name: str, where: str) -> str:
    if name not in _PLY_TYPES:
        raise LuxelError(f"unknown property type {_shown(name)}", element=where)
    return _PLY_TYPES[name]


def _ply_count(name: str, text: str) -> int:
    """An element's declared row count, within the limit for its kind."""
    where = f"element {_shown(name)}"
    if not (text.isascii() and text.isdigit()):
        raise LuxelError(f"row count {_shown(text)} is not a non-negative integer",
                         element=where)  # fmt: skip
    limit, limit_name = (
        (MAX_MESH_TRIANGLES, "MAX_MESH_TRIANGLES")
        if name == "face"
        else (MAX_MESH_VERTICES, "MAX_MESH_VERTICES")
    )
    if len(text) > 30 or int(text) > limit:
        raise LuxelError(
            f"declares {_shown(int(text)) if len(text) <= 30 else _shown(text)} rows, "
            f"more than luxel reads ({limit}, luxel.util.limits.{limit_name})",
            element=where,
        )
    return int(text)


def _ply_ascii(body: memoryview, elements: list[_PlyElement]) -> dict[str, dict]:
    lines = bytes(body).decode("ascii", "replace").splitlines()
    out: dict[str, dict] = {}
    row = 0
    for name, count, props in elements:
        where = f"element '{name}'"
        if row + count > len(lines):
            raise LuxelError(
                f"declares {count} rows but the file ends after {len(lines) - row}",
                element=where,
            )
        block = lines[row : row + count]
        row += count
        if all(not isinstance(t, tuple) for _, t in props):
            # Scalar-only element (vertices): one numpy parse of the whole block.
            tokens = " ".join(block).split()
            if len(tokens) != count * len(props):
                raise LuxelError(
                    f"{count} rows hold {len(tokens)} values, not {len(props)} each",
                    element=where,
                )
            try:
                values = np.array(tokens, dtype=np.float64)
            except ValueError:
                bad = next(x for x in tokens if not _is_float(x))
                raise LuxelError(f"value {_shown(bad)} is not a number",
                                 element=where) from None  # fmt: skip
            values = values.reshape(count, len(props))
            out[name] = {p: values[:, i] for i, (p, _) in enumerate(props)}
        else:
            out[name] = _ply_ascii_rows(block, props, where)
    return out


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _ply_ascii_rows(block: list[str], props, where: str) -> dict:
    """Rows with lists (faces): the tokens of each row, checked against the header."""
    scalars: dict[str, list[float]] = {
        p: [] for p, t in props if not isinstance(t, tuple)
    }
    lists: dict[str, tuple[list[int], list]] = {
        p: ([], []) for p, t in props if isinstance(t, tuple)
    }
    for r, ln in enumerate(block):
        tokens = ln.split()
        k = 0
        try:
            for p, t in props:
                if isinstance(t, tuple):
                    n = int(tokens[k])
                    if n < 0 or k + 1 + n > len(tokens):
                        raise ValueError
                    parse = float if t[1][0] == "f" else int
                    lists[p][0].append(n)
                    lists[p][1].extend(parse(x) for x in tokens[k + 1 : k + 1 + n])
                    k += 1 + n
                else:
                    scalars[p].append(float(tokens[k]))
                    k += 1
        except (ValueError, IndexError):
            k = -1
        if k != len(tokens):
            shown = ln if len(ln) <= 40 else ln[:37] + "..."
            raise LuxelError(f"row {r} ({shown!r}) does not match the header's "
                             "properties", element=where)  # fmt: skip
    out: dict = {p: np.array(v, np.float64) for p, v in scalars.items()}
    for p, (c, f) in lists.items():
        try:
            items = np.array(f, np.float64 if any(isinstance(x, float) for x in f)
                             else np.int64)  # fmt: skip
        except OverflowError:
            raise LuxelError(f"list '{p}' holds a value beyond 64 bits",
                             element=where) from None  # fmt: skip
        out[p] = (np.array(c, np.int64), items)
    return out


def _ply_binary(body: memoryview, elements: list[_PlyElement], order: str) -> dict:
    out: dict[str, dict] = {}
    pos = 0
    for name, count, props in elements:
        where = f"element '{name}'"
        # Every row holds its scalars and its lists' lengths: the least it can take.
        least = sum(
            np.dtype(t[0] if isinstance(t, tuple) else t).itemsize for _, t in props
        )
        if count * least > len(body) - pos:
            raise LuxelError(
                f"declares {count} rows of at least {least} bytes, but only "
                f"{len(body) - pos} bytes remain",
                element=where,
            )
        if not props:
            out[name] = {}
            continue
        if all(not isinstance(t, tuple) for _, t in props):
            dtype = np.dtype([(p, order + t) for p, t in props])
            arr = np.frombuffer(body, dtype=dtype, count=count, offset=pos)
            pos += dtype.itemsize * count
            out[name] = {p: arr[p] for p, _ in props}
            continue
        # Elements with lists: a fast path when every row has the same list length
        # (triangle meshes), checked, else a row-by-row walk.
        fixed = _ply_fixed_rows(body, pos, count, props, order)
        columns: dict = {}
        if fixed is not None:
            arr, pos = fixed
            for p, t in props:
                if isinstance(t, tuple):
                    items = arr[p]
                    width = items.shape[1] if items.ndim > 1 else 1
                    columns[p] = (np.full(count, width, np.int64), items.reshape(-1))
                else:
                    columns[p] = arr[p]
        else:
            columns, pos = _ply_binary_rows(body, pos, count, props, order, where)
        out[name] = columns
    return out


def _ply_binary_rows(body: memoryview, pos: int, count: int, props, order: str,
                     where: str) -> tuple[dict, int]:  # fmt: skip
    """Rows whose lists differ in length, one at a time."""
    scalars: dict[str, list] = {p: [] for p, t in props if not isinstance(t, tuple)}
    lists: dict[str, tuple[list[int], list]] = {
        p: ([], []) for p, t in props if isinstance(t, tuple)
    }
    for r in range(count):
        for p, t in props:
            if isinstance(t, tuple):
                ct, it = np.dtype(order + t[0]), np.dtype(order + t[1])
                if pos + ct.itemsize > len(body):
                    raise LuxelError(f"the file ends inside row {r}", element=where)
                n = int(np.frombuffer(body, ct, 1, pos)[0])
                pos += ct.itemsize
                if n < 0 or pos + it.itemsize * n > len(body):
                    raise LuxelError(
                        f"row {r}: list '{p}' of {n} items runs past the end of the file",
                        element=where,
                    )
                lists[p][0].append(n)
                lists[p][1].append(np.frombuffer(body, it, n, pos))
                pos += it.itemsize * n
            else:
                dt = np.dtype(order + t)
                if pos + dt.itemsize > len(body):
                    raise LuxelError(f"the file ends inside row {r}", element=where)
                scalars[p].append(np.frombuffer(body, dt, 1, pos)[0])
                pos += dt.itemsize
    columns: dict = {p: np.array(v) for p, v in scalars.items()}
    for p, (c, f) in lists.items():
        items = np.concatenate(f) if f else np.zeros(0, np.int64)
        columns[p] = (np.array(c, np.int64), items)
    return columns, pos


def _ply_fixed_rows(body: memoryview, pos: int, count: int, props, order: str):
    """Read ``count`` rows as one structured array if all lists share the first length."""
    if count == 0:
        return None
    fields = []
    p = pos
    for name, t in props:
        if isinstance(t, tuple):
            ct, it = np.dtype(order + t[0]), np.dtype(order + t[1])
            if p + ct.itemsize > len(body):
                return None
            n = int(np.frombuffer(body, ct, 1, p)[0])
            if n < 0 or p + ct.itemsize + it.itemsize * n > len(body):
                return None
            fields += [(name + "#n", ct), (name, it, (n,))]
            p += ct.itemsize + it.itemsize * n
        else:
            fields.append((name, np.dtype(order + t)))
            p += np.dtype(t).itemsize
    dtype = np.dtype(fields)
    if pos + dtype.itemsize * count > len(body):
        return None
    arr = np.frombuffer(body, dtype=dtype, count=count, offset=pos)
    for name, t in props:
        if (
            isinstance(t, tuple)
            and not (arr[name + "#n"] == arr.dtype[name].shape[0]).all()
        ):
            return None
    return arr, pos + dtype.itemsize * count


# ---------------------------------------------------------------------------------------
# glTF 2.0
# ---------------------------------------------------------------------------------------

_GLTF_COMPONENTS = {
    5120: "i1",
    5121: "u1",
    5122: "i2",
    5123: "u2",
    5125: "u4",
    5126: "f4",
}
# Indices are unsigned byte, short or int (glTF 2.0, section 3.7.2.1).
_GLTF_INDEX_COMPONENTS = (5121, 5123, 5125)
_GLTF_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_GLB_MAGIC = 0x46546C67  # "glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942
# Byte offsets and lengths beyond 2^53 cannot be file positions (nor exact in JSON).
_MAX_BYTES = 1 << 53


def _load_gltf(path: Path) -> list[MeshData]:
    data = path.read_bytes()
    glb_bin: memoryview | None = None
    if path.suffix.lower() == ".glb":
        doc, glb_bin = _read_glb(data)
    else:
        doc = _parse_json(data, "the file")
    return _GltfReader(path, doc, glb_bin).meshes()


def _read_glb(data: bytes) -> tuple[object, memoryview | None]:
    """The JSON document and the BIN chunk of a GLB file (glTF 2.0, section 4.4)."""
    if len(data) < 12:
        raise LuxelError("not a glTF binary file (shorter than its 12-byte header)")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != _GLB_MAGIC:
        raise LuxelError("not a glTF 2.0 binary file (no 'glTF' magic)")
    if version != 2:
        raise LuxelError(f"not a glTF 2.0 binary file (version {version})")
    if length > len(data):
        raise LuxelError(f"the glTF binary header declares {length} bytes but the file "
                         f"has {len(data)} (truncated?)")  # fmt: skip
    body = memoryview(data)[:length]
    pos, doc, bin_chunk = 12, None, None
    while pos + 8 <= len(body):
        size, kind = struct.unpack_from("<II", body, pos)
        if pos + 8 + size > len(body):
            raise LuxelError(
                f"the chunk at byte {pos} declares {size} bytes, past the end of the "
                f"file ({length} bytes)"
            )
        chunk = body[pos + 8 : pos + 8 + size]
        if kind == _CHUNK_JSON and doc is None:
            doc = _parse_json(bytes(chunk), "the JSON chunk")
        elif kind == _CHUNK_BIN and bin_chunk is None:
            bin_chunk = chunk
        pos += 8 + size
    if doc is None:
        raise LuxelError("glTF binary file has no JSON chunk")
    return doc, bin_chunk


def _parse_json(data: bytes, what: str) -> object:
    try:
        return json.loads(data)
    except UnicodeDecodeError as err:
        raise LuxelError(f"{what} is not UTF-8 text (byte {err.start})") from None
    except json.JSONDecodeError as err:
        raise LuxelError(f"{what} is not valid JSON ({err.msg} at line {err.lineno}, "
                         f"column {err.colno})") from None  # fmt: skip
    except RecursionError:
        raise LuxelError(f"{what} nests JSON arrays or objects more deeply than luxel "
                         "reads") from None  # fmt: skip
    except ValueError as err:  # a number of more than 4300 digits
        raise LuxelError(f"{what} is not valid JSON ({err})") from None


# ---- typed look-ups in the document ----


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_finite(value: object) -> bool:
    if _is_int(value):
        return abs(value) < 1e308  # type: ignore[arg-type]
    return isinstance(value, float) and math.isfinite(value)


def _int(obj: dict, key: str, where: str, *, default: int | None = None,
         hi: int = _MAX_BYTES) -> int:  # fmt: skip
    """``obj[key]`` as an integer in [0, hi], else a LuxelError naming it."""
    value = obj.get(key, default)
    if value is None:
        raise LuxelError(f"'{key}' is missing", element=where)
    if not _is_int(value) or not 0 <= value <= hi:
        raise LuxelError(
            f"'{key}' must be an integer from 0 to {hi}, got {_shown(value)}",
            element=where,
        )
    return value


def _numbers(value: object, sizes: tuple[int, ...], key: str, where: str) -> list[float]:
    """``value`` as a list of finite numbers of one of the ``sizes``."""
    if (
        not isinstance(value, list)
        or len(value) not in sizes
        or not all(_is_finite(x) for x in value)
    ):
        n = " or ".join(map(str, sizes))
        raise LuxelError(f"'{key}' must be {n} finite numbers, got {_shown(value)}",
                         element=where)  # fmt: skip
    return [float(x) for x in value]


def _object(value: object, where: str) -> dict:
    if not isinstance(value, dict):
        raise LuxelError(f"must be a JSON object, got {_shown(value)}", element=where)
    return value


def _name(value: object) -> str | None:
    return value if isinstance(value, str) and value else None


class _GltfReader:
    def __init__(self, path: Path, doc: object, glb_bin: memoryview | None) -> None:
        if not isinstance(doc, dict):
            raise LuxelError(
                f"the glTF document must be a JSON object, got {_shown(doc)}"
            )
        self.path, self.doc, self.glb_bin = path, doc, glb_bin
        self._buffers: dict[int, bytes | memoryview] = {}
        self._accessors: dict[int, NDArray] = {}
        self._decoded: dict[tuple[int, bool], tuple[NDArray[Any], str]] = {}
        self._images: dict[tuple[int, tuple[float, ...], bool], tuple[NDArray[Any], str]]
        self._images = {}
        self._texels = 0  # held by the factor-scaled copies in self._images

    def _array(self, key: str) -> list:
        value = self.doc.get(key, [])
        if not isinstance(value, list):
            raise LuxelError(f"must be a JSON array, got {_shown(value)}", element=key)
        return value

    def _item(self, key: str, index: object, where: str) -> dict:
        """``doc[key][index]``, an object; ``where`` names the reference to it."""
        items = self._array(key)
        if not _is_int(index) or not 0 <= index < len(items):  # type: ignore[operator]
            raise LuxelError(
                f"refers to {key}[{_shown(index)}], which does not exist (the file has "
                f"{len(items)})",
                element=where,
            )
        return _object(items[index], f"{key}[{index}]")  # type: ignore[index]

    # ---- raw data ----

    def _uri(self, uri: object, element: str) -> bytes:
        """The bytes a buffer's or image's ``uri`` names: a data URI, or a file in the
        asset's folder. glTF writes references relative to the asset (spec 2.8), so
        one that is absolute (a scheme, a host, a rooted path) or climbs out of the
        folder is refused rather than read: an asset must not reach files beside it.
        """
        if not isinstance(uri, str):
            raise LuxelError(f"uri must be a string, got {_shown(uri)}", element=element)
        if uri.startswith("data:"):
            header, comma, payload = uri[5:].partition(",")
            if not comma:
                raise LuxelError("malformed data URI (no ',')", element=element)
            if not header.endswith(";base64"):
                return unquote_to_bytes(payload)
            try:
                return base64.b64decode(payload)
            except (binascii.Error, ValueError):
                raise LuxelError(
                    "data URI is not valid base64", element=element
                ) from None
        shown = uri if len(uri) <= 60 else uri[:57] + "..."
        try:
            parts = urlsplit(uri)
        except ValueError:
            raise LuxelError(f"uri {shown!r} is malformed", element=element) from None
        rel = unquote(parts.path)
        if parts.scheme or parts.netloc or rel.startswith(("/", "\\")):
            raise LuxelError(
                f"uri {shown!r} is absolute: glTF assets name their files relative to "
                "the asset, and luxel reads only those",
                file=self.path,
                element=element,
            )
        if "\x00" in rel:
            raise LuxelError(f"uri {shown!r} contains a NUL byte", element=element)
        folder = self.path.parent.resolve()
        try:
            file = (folder / rel).resolve()
        except (RuntimeError, OSError):  # Python 3.11's resolve() on a link loop
            raise LuxelError(f"uri {shown!r} is a symbolic-link loop",
                             element=element) from None  # fmt: skip
        if not file.is_relative_to(folder):
            raise LuxelError(
                f"uri {shown!r} leaves the asset's folder: luxel reads only files "
                "inside it",
                file=self.path,
                element=element,
            )
        problem = _not_a_file(file)
        if problem:
            raise LuxelError(f"referenced {problem}", file=file)
        admit(file, file=self.path, element=element)
        return file.read_bytes()

    def buffer(self, i: object, where: str) -> bytes | memoryview:
        b = self._item("buffers", i, where)
        assert isinstance(i, int)
        if i not in self._buffers:
            element = f"buffers[{i}]"
            if "uri" in b:
                data: bytes | memoryview = self._uri(b["uri"], element)
            elif self.glb_bin is not None:
                data = self.glb_bin
            else:
                raise LuxelError("has no data (no uri, and no binary chunk)",
                                 element=element)  # fmt: skip
            declared = _int(b, "byteLength", element, default=len(data))
            if declared > len(data):
                raise LuxelError(f"declares {declared} bytes but holds {len(data)}",
                                 element=element)  # fmt: skip
            self._buffers[i] = data
        return self._buffers[i]

    def view(self, i: object, where: str) -> memoryview:
        v = self._item("bufferViews", i, where)
        element = f"bufferViews[{i}]"
        data = self.buffer(v.get("buffer"), element)
        start = _int(v, "byteOffset", element, default=0)
        length = _int(v, "byteLength", element)
        if start + length > len(data):
            raise LuxelError(
                f"bytes {start} to {start + length} lie beyond the end of "
                f"buffers[{v.get('buffer')}] ({len(data)} bytes)",
                element=element,
            )
        return memoryview(data)[start : start + length]

    def count(self, i: object, where: str, *, index: bool = False) -> int:
        """An accessor's element count, checked against the limit, without its data."""
        a = self._item("accessors", i, where)
        limit = 3 * MAX_MESH_TRIANGLES if index else MAX_MESH_VERTICES
        return _int(a, "count", f"accessors[{i}]", hi=limit)

    def accessor(
        self,
        i: object,
        where: str,
        types: tuple[str, ...],
        *,
        index: bool = False,
        zeros: int | None = None,
    ) -> NDArray:
        """An accessor's elements as (count, width) float64 (int64 for integers).

        ``types`` are the accessor types ``where`` accepts; ``index`` asks for unsigned
        integers; ``zeros`` is the count at which an accessor without a bufferView
        (all zeros) is accepted (None: refused). Every offset, stride and count is
        checked against the bufferView before the array is made.
        """
        a = self._item("accessors", i, where)
        element = f"accessors[{i}]"
        if "sparse" in a:
            raise LuxelError("sparse accessors are not supported", element=element)
        comp = a.get("componentType")
        if not _is_int(comp) or comp not in _GLTF_COMPONENTS:
            raise LuxelError(f"componentType {_shown(comp)} is not a glTF component type",
                             element=element)  # fmt: skip
        if index and comp not in _GLTF_INDEX_COMPONENTS:
            raise LuxelError(f"indices must be unsigned integers (componentType 5121, "
                             f"5123 or 5125), not {comp}", element=element)  # fmt: skip
        kind = a.get("type")
        if not isinstance(kind, str) or kind not in types:
            raise LuxelError(f"type {_shown(kind)}, but {where} must be "
                             f"{' or '.join(types)}", element=element)  # fmt: skip
        count = self.count(i, where, index=index)
        if "bufferView" not in a and zeros != count:
            raise LuxelError(
                "has no bufferView (all zeros, or sparse data luxel does not read); "
                "luxel accepts that only for a vertex attribute other than POSITION, "
                "with POSITION's count",
                element=element,
            )
        assert isinstance(i, int)
        if i in self._accessors:
            return self._accessors[i]
        dtype = np.dtype("<" + _GLTF_COMPONENTS[comp])
        width = _GLTF_WIDTH[kind]
        size = dtype.itemsize * width
        if "bufferView" not in a:
            arr = np.zeros((count, width), dtype)
        else:
            raw = self.view(a["bufferView"], element)
            v = a["bufferView"]
            stride = self._item("bufferViews", v, element).get("byteStride")
            if stride is None:
                stride = size
            elif not _is_int(stride) or not size <= stride <= 252:
                raise LuxelError(f"byteStride {_shown(stride)} must be an integer from "
                                 f"{size} (the element's size) to 252",
                                 element=f"bufferViews[{v}]")  # fmt: skip
            offset = _int(a, "byteOffset", element, default=0)
            need = offset + (stride * (count - 1) + size if count else 0)
            if need > len(raw):
                raise LuxelError(
                    f"{count} elements of {size} bytes, {stride} apart from byte "
                    f"{offset}, need {need} bytes, but bufferViews[{v}] holds {len(raw)}",
                    element=element,
                )
            arr = np.ndarray((count, width), dtype, buffer=raw, offset=offset,
                             strides=(stride, dtype.itemsize))  # fmt: skip
        out = arr.astype(np.float64) if dtype.kind == "f" else arr.astype(np.int64)
        if a.get("normalized") is True and dtype.kind != "f":
            out = out / float(np.iinfo(dtype).max)
        self._accessors[i] = out
        return out

    def image(
        self, tex_index: object, factor: tuple[float, ...], srgb: bool, where: str
    ) -> tuple[NDArray[Any], str]:
        """A texture's texels and their encoding: as the image stores them (8-bit
        codes), or linear float32 once scaled by a ``factor`` other than 1."""
        texture = self._item("textures", tex_index, where)
        element = f"textures[{tex_index}]"
        source = texture.get("source")
        if source is None:
            raise LuxelError("has no image source", element=element)
        img = self._item("images", source, element)
        assert isinstance(tex_index, int) and isinstance(source, int)
        if (source, srgb) not in self._decoded:
            raw = (
                bytes(self.view(img["bufferView"], f"images[{source}]"))
                if "bufferView" in img
                else self._uri(img.get("uri"), f"images[{source}]")
            )
            # Base colour textures are sRGB (spec 3.9.2), normal textures plain data.
            # Kept as stored (8-bit codes) until a factor makes floats of them.
            self._decoded[(source, srgb)] = decode_image_stored(raw, srgb=srgb)
        key = (source, factor, srgb)
        if key not in self._images:
            texels, encoding = self._decoded[(source, srgb)]
            if factor != (1.0, 1.0, 1.0):
                self._texels += texels.shape[0] * texels.shape[1]
                if self._texels > MAX_MESH_TEXELS:
                    raise LuxelError(
                        f"the materials' textures, scaled by their factors, hold more "
                        f"than {MAX_MESH_TEXELS} texels (luxel.util.limits."
                        "MAX_MESH_TEXELS)",
                        element=element,
                    )
                linear = stored_to_linear(texels, encoding)
                texels = (linear * np.asarray(factor, np.float32)).astype(np.float32)
                encoding = "float32"
            self._images[key] = (texels, encoding)
        return self._images[key]

    # ---- materials ----

    def material(self, i: object, where: str) -> MeshMaterial | None:
        if i is None:
            return None
        m = self._item("materials", i, where)
        element = f"materials[{i}]"
        pbr = _object(
            m.get("pbrMetallicRoughness", {}), f"{element}.pbrMetallicRoughness"
        )
        factor = tuple(
            _numbers(
                pbr.get("baseColorFactor", [1, 1, 1, 1]),
                (4, 3),
                "baseColorFactor",
                element,
            )[:3]  # fmt: skip
        )
        extensions = _object(m.get("extensions", {}), f"{element}.extensions")
        ext = _object(extensions.get("KHR_materials_emissive_strength", {}),
                      f"{element}.KHR_materials_emissive_strength")  # fmt: skip
        (s,) = _numbers([ext.get("emissiveStrength", 1.0)], (1,), "emissiveStrength",
                        element)  # fmt: skip
        emission = [x * s for x in _numbers(m.get("emissiveFactor", [0, 0, 0]), (3,),
                                            "emissiveFactor", element)]  # fmt: skip
        if not all(math.isfinite(x) and x >= 0 for x in emission):
            raise LuxelError(
                f"emission {_shown(emission)} (emissiveFactor x strength) must be "
                "finite and not negative",
                element=element,
            )
        texture: tuple[NDArray[Any] | None, str] = (None, "float32")
        if "baseColorTexture" in pbr:
            info = _object(pbr["baseColorTexture"], f"{element}.baseColorTexture")
            texture = self.image(info.get("index"), factor, True,
                                 f"{element}.baseColorTexture")  # fmt: skip
        normal_texture, normal_scale = None, 1.0
        if "normalTexture" in m:
            info = _object(m["normalTexture"], f"{element}.normalTexture")
            stored = self.image(info.get("index"), (1.0, 1.0, 1.0), False,
                                f"{element}.normalTexture")  # fmt: skip
            plain = stored_to_linear(*stored)
            normal_texture = (2.0 * plain - 1.0).astype(np.float32)
            (normal_scale,) = _numbers([info.get("scale", 1.0)], (1,), "scale",
                                       f"{element}.normalTexture")  # fmt: skip
        return MeshMaterial(
            name=_name(m.get("name")) or f"material{i}",
            base_color=(factor[0], factor[1], factor[2]),
            base_color_texels=texture[0],
            base_color_encoding=texture[1],
            emission=(emission[0], emission[1], emission[2]),
            normal_texture=normal_texture,
            normal_scale=normal_scale,
        )

    # ---- scene traversal ----

    def _children(self, node: dict, element: str) -> list:
        children = node.get("children", [])
        if not isinstance(children, list):
            raise LuxelError(f"'children' must be an array, got {_shown(children)}",
                             element=element)  # fmt: skip
        return children

    def instances(self) -> list[tuple[object, NDArray[np.float64], str | None, str]]:
        """(mesh index, world matrix, node name, node) of every node with a mesh in the
        default scene, depth first. Each node is visited once: glTF's node hierarchy
        is a set of disjoint trees (spec 3.5.3), so a node reached twice (its own
        descendant, or the child of two nodes) is refused rather than followed, which
        would loop forever or instance exponentially many copies."""
        nodes = self._array("nodes")
        scenes = self._array("scenes")
        if scenes:
            index = self.doc.get("scene", 0)
            scene = self._item("scenes", index, "scene")
            roots = scene.get("nodes", [])
            where = f"scenes[{index}].nodes"
            if not isinstance(roots, list):
                raise LuxelError(f"must be an array, got {_shown(roots)}", element=where)
        else:  # no scene: every node that is nobody's child
            children = set()
            for i, node in enumerate(nodes):
                kids = self._children(_object(node, f"nodes[{i}]"), f"nodes[{i}]")
                children.update(c for c in kids if _is_int(c))
            roots = [i for i in range(len(nodes)) if i not in children]
            where = "nodes"
        out = []
        seen: set[int] = set()
        stack = [(r, np.eye(4), where) for r in reversed(roots)]
        while stack:
            index, parent, where = stack.pop()
            node = self._item("nodes", index, where)
            element = f"nodes[{index}]"
            if index in seen:
                raise LuxelError(
                    "is reached twice: a node may be neither its own descendant nor the "
                    "child of two nodes (glTF 2.0 requires the node hierarchy to be "
                    "disjoint trees)",
                    element=element,
                )
            seen.add(index)
            world = parent @ _node_matrix(node, element)
            if "mesh" in node:
                out.append((node["mesh"], world, _name(node.get("name")), element))
            for c in reversed(self._children(node, element)):
                stack.append((c, world, f"{element}.children"))
        return out

    def primitives(self, index: object, where: str):
        """(k, primitive, mode, attributes, element) of a mesh's triangle primitives."""
        mesh = self._item("meshes", index, where)
        element = f"meshes[{index}]"
        prims = mesh.get("primitives", [])
        if not isinstance(prims, list):
            raise LuxelError(f"'primitives' must be an array, got {_shown(prims)}",
                             element=element)  # fmt: skip
        for k, prim in enumerate(prims):
            pe = f"{element}.primitives[{k}]"
            prim = _object(prim, pe)
            mode = prim.get("mode", 4)
            if not _is_int(mode) or not 0 <= mode <= 6:
                raise LuxelError(
                    f"mode {_shown(mode)} is not a glTF primitive mode (0-6)", element=pe
                )
            if mode not in (4, 5, 6):
                logger.info("%s: %s is not triangles (mode %d)", self.path, pe, mode)
                continue
            attrs = _object(prim.get("attributes"), f"{pe}.attributes")
            if "POSITION" not in attrs:
                raise LuxelError("has no POSITION attribute", element=pe)
            yield k, prim, mode, attrs, pe

    def meshes(self) -> list[MeshData]:
        # Node transforms may overflow to infinity: _validate names the vertex.
        with np.errstate(all="ignore"):
            instances = self.instances()
            # What the scene instances, from the accessors' counts, before any data is
            # read: a small file may instance one mesh many times.
            triangles = vertices = 0
            for index, _, _, where in instances:
                for _, prim, mode, attrs, pe in self.primitives(index, where):
                    n = self.count(attrs["POSITION"], f"{pe}.POSITION")
                    if "indices" in prim:
                        ni = self.count(prim["indices"], f"{pe}.indices", index=True)
                    else:
                        ni = n
                    vertices += n
                    triangles += ni // 3 if mode == 4 else max(ni - 2, 0)
            if triangles > MAX_MESH_TRIANGLES or vertices > MAX_MESH_VERTICES:
                raise LuxelError(
                    f"the scene instances {triangles} triangles and {vertices} vertices, "
                    f"more than luxel reads ({MAX_MESH_TRIANGLES} triangles, "
                    f"{MAX_MESH_VERTICES} vertices: luxel.util.limits)",
                    element="scene",
                )
            out: list[MeshData] = []
            for index, world, node_name, where in instances:
                out += self.mesh(index, world, node_name, where)
            return out

    def _attribute(self, attrs: dict, key: str, kind: str, n: int, pe: str):
        """A vertex attribute other than POSITION (n elements), or None if absent."""
        if key not in attrs:
            return None
        arr = self.accessor(attrs[key], f"{pe}.{key}", (kind,), zeros=n)
        if arr.shape[0] != n:
            raise LuxelError(
                f"{key} has {arr.shape[0]} elements but POSITION has {n}", element=pe
            )
        return arr

    def mesh(
        self, index: object, world: NDArray, node_name: str | None, where: str
    ) -> list[MeshData]:
        mesh = self._item("meshes", index, where)
        base = node_name or _name(mesh.get("name")) or f"mesh{index}"
        n_prims = len(mesh.get("primitives", []))
        out = []
        for k, prim, mode, attrs, pe in self.primitives(index, where):
            name = base if n_prims == 1 else f"{base}.{k}"
            positions = self.accessor(attrs["POSITION"], f"{pe}.POSITION", ("VEC3",))
            n = positions.shape[0]
            if "indices" in prim:
                flat = self.accessor(prim["indices"], f"{pe}.indices", ("SCALAR",),
                                     index=True).reshape(-1)  # fmt: skip
            else:
                flat = np.arange(n, dtype=np.int64)
            indices = _gltf_triangles(flat, mode)
            normals = self._attribute(attrs, "NORMAL", "VEC3", n, pe)
            tangents = self._attribute(attrs, "TANGENT", "VEC4", n, pe)
            material = self.material(prim.get("material"), f"{pe}.material")
            tex_set = 0
            if "material" in prim:
                mat_doc = self._item("materials", prim["material"], f"{pe}.material")
                pbr = _object(mat_doc.get("pbrMetallicRoughness", {}), pe)
                bct = pbr.get("baseColorTexture")
                if bct is not None:
                    tex_set = _int(_object(bct, pe), "texCoord", pe, default=0, hi=99)
            uvs = self._attribute(attrs, f"TEXCOORD_{tex_set}", "VEC2", n, pe)
            if uvs is not None:
                uvs = uvs.copy()
                uvs[:, 1] = 1.0 - uvs[:, 1]  # glTF's v points down the image
            # Node transform: points by the matrix, normals by its inverse transpose
            # (as the cofactor matrix, which a singular matrix also has).
            m3, t = world[:3, :3], world[:3, 3]
            positions = positions @ m3.T + t
            det = np.linalg.det(m3)
            if normals is not None:
                sign = -1.0 if det < 0 else 1.0
                normals = _normalized(normals @ (sign * _cofactor(m3)).T)
            mirrored = det < 0
            if tangents is not None:
                # Tangents are directions along the surface: by the matrix itself. A
                # mirror flips cross(n, t) against the mirrored bitangent: negate w.
                w = np.where(tangents[:, 3] < 0.0, -1.0, 1.0) * (
                    -1.0 if mirrored else 1.0
                )
                tangents = np.concatenate([_normalized(tangents[:, :3] @ m3.T),
                                           w[:, None]], axis=1)  # fmt: skip
            if mirrored:
                indices = indices[:, ::-1].copy()
            out.append(
                MeshData(name, positions, indices, normals, uvs, material, tangents)
            )
        return out


def _cofactor(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """The cofactor matrix ``det(m) m^-T`` of a 3x3 matrix: its columns are the cross
    products of ``m``'s columns."""
    c0, c1, c2 = m[:, 0], m[:, 1], m[:, 2]
    return np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=1)


def _gltf_triangles(flat: NDArray[np.int64], mode: int) -> NDArray[np.int64]:
    if mode == 4:
        return flat[: len(flat) // 3 * 3].reshape(-1, 3).copy()
    if len(flat) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(flat) - 2)
    if mode == 5:  # strip: every other triangle swaps two corners to keep the winding
        odd = k % 2 == 1
        a, b = np.where(odd, k + 1, k), np.where(odd, k, k + 1)
        return np.stack([flat[a], flat[b], flat[k + 2]], axis=1)
    return np.stack([np.full_like(k, flat[0]), flat[k + 1], flat[k + 2]], axis=1)


def _node_matrix(node: dict, element: str) -> NDArray[np.float64]:
    if "matrix" in node:
        m = _numbers(node["matrix"], (16,), "matrix", element)
        return np.asarray(m, np.float64).reshape(4, 4).T  # column-major
    tx, ty, tz = _numbers(
        node.get("translation", [0, 0, 0]), (3,), "translation", element
    )
    x, y, z, w = _numbers(node.get("rotation", [0, 0, 0, 1]), (4,), "rotation", element)
    sx, sy, sz = _numbers(node.get("scale", [1, 1, 1]), (3,), "scale", element)
    norm = math.hypot(x, y, z, w) or 1.0
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = rot * np.array([sx, sy, sz])  # R @ diag(S): scale first, then rotate
    m[:3, 3] = (tx, ty, tz)
    return m
