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
    mesh (or line).
"""

from __future__ import annotations

import base64
import json
import logging
import math
import struct
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.io.images import decode_image, read_image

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
    base_color_texture : (H, W, 3) float32 or None
        Linear RGB texels, row 0 = top. For glTF the factor is already multiplied in (the
        specification multiplies them), so the texture *replaces* ``base_color``.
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
    base_color_texture: NDArray[np.float32] | None = None
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal_texture: NDArray[np.float32] | None = None
    normal_scale: float = 1.0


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
    if not p.is_file():
        raise LuxelError("mesh file not found", file=p)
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
        raise LuxelError(f"cannot parse mesh ({type(e).__name__}: {e})", file=p) from e
    if not meshes:
        raise LuxelError("file contains no triangles", file=p)
    for m in meshes:
        _validate(m, p)
    return meshes


# ---------------------------------------------------------------------------------------
# Validation and small helpers
# ---------------------------------------------------------------------------------------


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
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def _fan(counts: NDArray[np.int64], flat: NDArray[np.int64]) -> NDArray[np.int64]:
    """Fan-triangulate polygons given their vertex counts and concatenated indices."""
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


def _parse_mtl(path: Path) -> dict[str, MeshMaterial]:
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
                current.base_color_texture = read_image(tex, srgb=True)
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
                f"index {i} out of range (1..{count} defined so far)",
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
                    if lib.is_file():
                        materials.update(_parse_mtl(lib))
                    else:
                        logger.warning("%s: material library %s not found", path, lib)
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
    if whole.is_file() or len(args) == 1:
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


def _load_ply(path: Path) -> MeshData:
    data = path.read_bytes()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise LuxelError("not a PLY file (missing 'ply' / 'end_header')")
    body = data.index(b"\n", end) + 1
    fmt = None
    # elements: [name, count, [(prop, type) or (prop, (count_type, item_type))]]
    elements: list[tuple[str, int, list[tuple[str, object]]]] = []
    for line in data[:end].decode("ascii", "replace").splitlines()[1:]:
        t = line.split()
        if not t or t[0] in ("comment", "obj_info"):
            continue
        if t[0] == "format":
            fmt = t[1]
        elif t[0] == "element":
            elements.append((t[1], int(t[2]), []))
        elif t[0] == "property" and elements:
            if t[1] == "list":
                elements[-1][2].append((t[4], (_PLY_TYPES[t[2]], _PLY_TYPES[t[3]])))
            else:
                elements[-1][2].append((t[2], _PLY_TYPES[t[1]]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise LuxelError(f"unknown PLY format '{fmt}'")

    if fmt == "ascii":
        parsed = _ply_ascii(data[body:], elements)
    else:
        parsed = _ply_binary(data[body:], elements, "<" if "little" in fmt else ">")

    vertex = parsed.get("vertex")
    if vertex is None or not all(k in vertex for k in "xyz"):
        raise LuxelError("PLY file has no vertex x, y, z")
    positions = np.stack([vertex[k] for k in "xyz"], axis=1).astype(np.float64)
    normals = None
    if all(k in vertex for k in ("nx", "ny", "nz")):
        normals = _normalized(np.stack([vertex[k] for k in ("nx", "ny", "nz")], axis=1))
    uvs = None
    for a, b in _UV_NAMES:
        if a in vertex and b in vertex:
            uvs = np.stack([vertex[a], vertex[b]], axis=1).astype(np.float64)
            break
    face = parsed.get("face", {})
    polys = face.get("vertex_indices", face.get("vertex_index"))
    if polys is None:
        indices = np.zeros((0, 3), np.int64)
    else:
        counts, flat = polys
        indices = _fan(counts, flat)
    return MeshData(path.stem, positions, indices, normals, uvs, None)


def _ply_ascii(body: bytes, elements) -> dict[str, dict]:
    lines = body.decode("ascii", "replace").splitlines()
    out: dict[str, dict] = {}
    row = 0
    for name, count, props in elements:
        block = lines[row : row + count]
        if len(block) < count:
            raise LuxelError(f"PLY file ends inside element '{name}'")
        row += count
        if all(not isinstance(t, tuple) for _, t in props):
            # Scalar-only element (vertices): one numpy parse of the whole block.
            values = np.array(" ".join(block).split(), dtype=np.float64)
            values = (
                values.reshape(count, len(props))
                if count
                else values.reshape(0, len(props))
            )
            out[name] = {p: values[:, i] for i, (p, _) in enumerate(props)}
        else:
            # Rows with lists (faces): walk the tokens of each row.
            scalars: dict[str, list[float]] = {
                p: [] for p, t in props if not isinstance(t, tuple)
            }
            lists: dict[str, tuple[list[int], list[int]]] = {
                p: ([], []) for p, t in props if isinstance(t, tuple)
            }
            for ln in block:
                tokens = ln.split()
                k = 0
                for p, t in props:
                    if isinstance(t, tuple):
                        n = int(tokens[k])
                        lists[p][0].append(n)
                        lists[p][1].extend(int(x) for x in tokens[k + 1 : k + 1 + n])
                        k += 1 + n
                    else:
                        scalars[p].append(float(tokens[k]))
                        k += 1
                if k != len(tokens):
                    raise LuxelError(f"PLY element '{name}' has a malformed row '{ln}'")
            out[name] = {p: np.array(v) for p, v in scalars.items()}
            for p, (c, f) in lists.items():
                out[name][p] = (np.array(c, np.int64), np.array(f, np.int64))
    return out


def _ply_binary(body: bytes, elements, order: str) -> dict[str, dict]:
    out: dict[str, dict] = {}
    pos = 0
    for name, count, props in elements:
        if all(not isinstance(t, tuple) for _, t in props):
            dtype = np.dtype([(p, order + t) for p, t in props])
            arr = np.frombuffer(body, dtype=dtype, count=count, offset=pos)
            pos += dtype.itemsize * count
            out[name] = {p: arr[p] for p, _ in props}
            continue
        # Elements with lists: a fast path when every row has the same list length
        # (triangle meshes), checked, else a row-by-row walk.
        columns: dict[str, list] = {p: [] for p, _ in props}
        fixed = _ply_fixed_rows(body, pos, count, props, order)
        if fixed is not None:
            arr, pos = fixed
            for p, t in props:
                if isinstance(t, tuple):
                    items = arr[p]
                    counts = np.full(
                        count, items.shape[1] if items.ndim > 1 else 1, np.int64
                    )
                    columns[p] = [(counts, items.reshape(-1).astype(np.int64))]
                else:
                    columns[p] = [arr[p]]
        else:
            lists: dict[str, tuple[list[int], list[int]]] = {
                p: ([], []) for p, t in props if isinstance(t, tuple)
            }
            for _ in range(count):
                for p, t in props:
                    if isinstance(t, tuple):
                        ct, it = np.dtype(order + t[0]), np.dtype(order + t[1])
                        n = int(np.frombuffer(body, ct, 1, pos)[0])
                        pos += ct.itemsize
                        lists[p][0].append(n)
                        lists[p][1].extend(np.frombuffer(body, it, n, pos).tolist())
                        pos += it.itemsize * n
                    else:
                        pos += np.dtype(t).itemsize
            for p, (c, f) in lists.items():
                columns[p] = [(np.array(c, np.int64), np.array(f, np.int64))]
        out[name] = {p: v[0] for p, v in columns.items() if v}
    return out


def _ply_fixed_rows(body: bytes, pos: int, count: int, props, order: str):
    """Read ``count`` rows as one structured array if all lists share the first length."""
    if count == 0:
        return None
    fields = []
    p = pos
    for name, t in props:
        if isinstance(t, tuple):
            ct, it = np.dtype(order + t[0]), np.dtype(order + t[1])
            n = int(np.frombuffer(body, ct, 1, p)[0])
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
_GLTF_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_GLB_MAGIC = 0x46546C67  # "glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942


def _load_gltf(path: Path) -> list[MeshData]:
    data = path.read_bytes()
    glb_bin: bytes | None = None
    if path.suffix.lower() == ".glb":
        magic, version, length = struct.unpack_from("<III", data, 0)
        if magic != _GLB_MAGIC or version != 2:
            raise LuxelError("not a glTF 2.0 binary file")
        pos, doc = 12, None
        while pos + 8 <= min(length, len(data)):
            size, kind = struct.unpack_from("<II", data, pos)
            chunk = data[pos + 8 : pos + 8 + size]
            if kind == _CHUNK_JSON:
                doc = json.loads(chunk)
            elif kind == _CHUNK_BIN and glb_bin is None:
                glb_bin = chunk
            pos += 8 + size
        if doc is None:
            raise LuxelError("glTF binary file has no JSON chunk")
    else:
        doc = json.loads(data)
    return _GltfReader(path, doc, glb_bin).meshes()


class _GltfReader:
    def __init__(self, path: Path, doc: dict, glb_bin: bytes | None) -> None:
        self.path, self.doc, self.glb_bin = path, doc, glb_bin
        self._buffers: dict[int, bytes] = {}
        self._images: dict[tuple[int, tuple[float, ...], bool], NDArray[np.float32]] = {}

    # ---- raw data ----

    def _uri(self, uri: str, element: str) -> bytes:
        """The bytes a buffer's or image's ``uri`` names: a data URI, or a file in the
        asset's folder. glTF writes references relative to the asset (spec 2.8), so
        one that is absolute (a scheme, a host, a rooted path) or climbs out of the
        folder is refused rather than read: an asset must not reach files beside it.
        """
        from urllib.parse import unquote, urlsplit

        if uri.startswith("data:"):
            return base64.b64decode(uri.split(",", 1)[1])
        shown = uri if len(uri) <= 60 else uri[:57] + "..."
        parts = urlsplit(uri)
        rel = unquote(parts.path)
        if parts.scheme or parts.netloc or rel.startswith(("/", "\\")):
            raise LuxelError(
                f"uri {shown!r} is absolute: glTF assets name their files relative to "
                "the asset, and luxel reads only those",
                file=self.path,
                element=element,
            )
        folder = self.path.parent.resolve()
        file = (folder / rel).resolve()
        if not file.is_relative_to(folder):
            raise LuxelError(
                f"uri {shown!r} leaves the asset's folder: luxel reads only files "
                "inside it",
                file=self.path,
                element=element,
            )
        if not file.is_file():
            raise LuxelError("referenced file not found", file=file)
        return file.read_bytes()

    def buffer(self, i: int) -> bytes:
        if i not in self._buffers:
            b = self.doc["buffers"][i]
            if "uri" in b:
                self._buffers[i] = self._uri(b["uri"], f"buffers[{i}]")
            elif self.glb_bin is not None:
                self._buffers[i] = self.glb_bin
            else:
                raise LuxelError(f"buffer {i} has no data")
        return self._buffers[i]

    def view(self, i: int) -> bytes:
        v = self.doc["bufferViews"][i]
        start = v.get("byteOffset", 0)
        return self.buffer(v["buffer"])[start : start + v["byteLength"]]

    def accessor(self, i: int) -> NDArray:
        a = self.doc["accessors"][i]
        if "sparse" in a:
            raise LuxelError(f"sparse accessor {i} is not supported")
        dtype = np.dtype("<" + _GLTF_COMPONENTS[a["componentType"]])
        width, count = _GLTF_WIDTH[a["type"]], a["count"]
        if "bufferView" not in a:
            return np.zeros((count, width), dtype)
        view = self.doc["bufferViews"][a["bufferView"]]
        raw = self.view(a["bufferView"])
        stride = view.get("byteStride") or dtype.itemsize * width
        offset = a.get("byteOffset", 0)
        if count and offset + stride * (count - 1) + dtype.itemsize * width > len(raw):
            raise LuxelError(f"accessor {i} reads past the end of its buffer view")
        arr = np.ndarray(
            (count, width),
            dtype,
            buffer=raw,
            offset=offset,
            strides=(stride, dtype.itemsize),
        )
        out = arr.astype(np.float64) if dtype.kind == "f" else arr.astype(np.int64)
        if a.get("normalized") and dtype.kind != "f":
            out = out / float(np.iinfo(dtype).max)
        return out

    def image(
        self, tex_index: int, factor: tuple[float, ...], srgb: bool = True
    ) -> NDArray[np.float32]:
        key = (tex_index, factor, srgb)
        if key not in self._images:
            source = self.doc["textures"][tex_index].get("source")
            if source is None:
                raise LuxelError(f"texture {tex_index} has no image source")
            img = self.doc["images"][source]
            raw = (
                self.view(img["bufferView"])
                if "bufferView" in img
                else self._uri(img["uri"], f"images[{source}]")
            )
            # Base colour textures are sRGB (spec 3.9.2), normal textures plain data.
            texels = decode_image(raw, srgb=srgb)
            self._images[key] = (texels * np.asarray(factor, np.float32)).astype(
                np.float32
            )
        return self._images[key]

    # ---- materials ----

    def material(self, i: int | None) -> MeshMaterial | None:
        if i is None:
            return None
        m = self.doc["materials"][i]
        pbr = m.get("pbrMetallicRoughness", {})
        factor = tuple(float(x) for x in pbr.get("baseColorFactor", [1, 1, 1, 1])[:3])
        strength = m.get("extensions", {}).get("KHR_materials_emissive_strength", {})
        s = float(strength.get("emissiveStrength", 1.0))
        emission = tuple(float(x) * s for x in m.get("emissiveFactor", [0, 0, 0]))
        texture = None
        if "baseColorTexture" in pbr:
            texture = self.image(pbr["baseColorTexture"]["index"], factor)
        normal_texture, normal_scale = None, 1.0
        if "normalTexture" in m:
            plain = self.image(m["normalTexture"]["index"], (1.0, 1.0, 1.0), srgb=False)
            normal_texture = (2.0 * plain - 1.0).astype(np.float32)
            normal_scale = float(m["normalTexture"].get("scale", 1.0))
        return MeshMaterial(
            name=m.get("name", f"material{i}"),
            base_color=(factor[0], factor[1], factor[2]),
            base_color_texture=texture,
            emission=(emission[0], emission[1], emission[2]),
            normal_texture=normal_texture,
            normal_scale=normal_scale,
        )

    # ---- scene traversal ----

    def meshes(self) -> list[MeshData]:
        doc = self.doc
        nodes = doc.get("nodes", [])
        scenes = doc.get("scenes", [])
        if scenes:
            roots = scenes[doc.get("scene", 0)].get("nodes", [])
        else:  # no scene: every node that is nobody's child
            children = {c for n in nodes for c in n.get("children", [])}
            roots = [i for i in range(len(nodes)) if i not in children]
        out: list[MeshData] = []
        stack = [(r, np.eye(4)) for r in reversed(roots)]
        while stack:
            index, parent = stack.pop()
            node = nodes[index]
            world = parent @ _node_matrix(node)
            if "mesh" in node:
                out += self.mesh(node["mesh"], world, node.get("name"))
            for c in reversed(node.get("children", [])):
                stack.append((c, world))
        return out

    def mesh(self, index: int, world: NDArray, node_name: str | None) -> list[MeshData]:
        mesh = self.doc["meshes"][index]
        base = node_name or mesh.get("name") or f"mesh{index}"
        prims = mesh.get("primitives", [])
        out = []
        for k, prim in enumerate(prims):
            mode = prim.get("mode", 4)
            if mode not in (4, 5, 6):
                logger.info(
                    "%s: primitive %d of '%s' is not triangles", self.path, k, base
                )
                continue
            name = base if len(prims) == 1 else f"{base}.{k}"
            attrs = prim["attributes"]
            positions = self.accessor(attrs["POSITION"])
            n = positions.shape[0]
            if "indices" in prim:
                flat = self.accessor(prim["indices"]).reshape(-1)
            else:
                flat = np.arange(n, dtype=np.int64)
            indices = _gltf_triangles(flat, mode)
            normals = self.accessor(attrs["NORMAL"]) if "NORMAL" in attrs else None
            tangents = self.accessor(attrs["TANGENT"]) if "TANGENT" in attrs else None
            if tangents is not None and tangents.shape[1] != 4:
                raise LuxelError(f"TANGENT of '{name}' must be VEC4")
            material = self.material(prim.get("material"))
            tex_set = 0
            mat_doc = (
                self.doc["materials"][prim["material"]] if "material" in prim else {}
            )
            bct = mat_doc.get("pbrMetallicRoughness", {}).get("baseColorTexture")
            if bct is not None:
                tex_set = bct.get("texCoord", 0)
            uvs = None
            if f"TEXCOORD_{tex_set}" in attrs:
                uvs = self.accessor(attrs[f"TEXCOORD_{tex_set}"]).copy()
                uvs[:, 1] = 1.0 - uvs[:, 1]  # glTF's v points down the image
            # Node transform: points by the matrix, normals by its inverse transpose.
            m3, t = world[:3, :3], world[:3, 3]
            positions = positions @ m3.T + t
            if normals is not None:
                normals = _normalized(normals @ np.linalg.inv(m3))
            mirrored = np.linalg.det(m3) < 0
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


def _gltf_triangles(flat: NDArray[np.int64], mode: int) -> NDArray[np.int64]:
    if mode == 4:
        return flat[: len(flat) // 3 * 3].reshape(-1, 3)
    k = np.arange(max(len(flat) - 2, 0))
    if mode == 5:  # strip: every other triangle swaps two corners to keep the winding
        odd = k % 2 == 1
        a, b = np.where(odd, k + 1, k), np.where(odd, k, k + 1)
        return np.stack([flat[a], flat[b], flat[k + 2]], axis=1)
    return np.stack([np.full_like(k, flat[0]), flat[k + 1], flat[k + 2]], axis=1)


def _node_matrix(node: dict) -> NDArray[np.float64]:
    if "matrix" in node:
        return np.asarray(node["matrix"], np.float64).reshape(4, 4).T  # column-major
    tx, ty, tz = node.get("translation", [0.0, 0.0, 0.0])
    x, y, z, w = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    sx, sy, sz = node.get("scale", [1.0, 1.0, 1.0])
    norm = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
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
