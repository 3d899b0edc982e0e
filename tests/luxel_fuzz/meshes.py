"""Hostile mesh files: OBJ (+MTL), PLY (ASCII and binary) and glTF / GLB.

Each ``*_files(draw, stem)`` function draws the files of one mesh named ``stem`` plus
the files it refers to (MTL libraries, textures, buffers), as a dict for a
:class:`~luxel_fuzz.sandbox.Case`; the scene strategies reuse them for the meshes a
scene names. :func:`mesh_cases` wraps them as cases for ``load_mesh``.

Input classes
    OBJ: vertices with 0-5 coordinates and hostile numbers, faces of 0-2000 corners with
    indices that are 0, negative, beyond the vertices or 400 digits long, every
    ``v/t/n`` form, ``usemtl`` / ``mtllib`` / ``o`` / ``g`` and unknown statements, line
    continuations, statements in any order; MTL libraries with hostile colours and
    ``map_Kd`` textures that are missing, folders, loops, devices or broken PNGs.
    PLY: ascii and both binary orders (and unknown formats), element counts that lie
    (``element vertex 99999999999`` over a body of three rows, negative, 400 digits,
    not numbers), unknown or non-integer property and list types, list lengths that lie
    (255, 2^32 - 1, negative), indices out of range, extra elements, missing
    ``end_header``, bodies that end early or run on.
    glTF / GLB: accessors whose count, byteOffset, componentType, type or bufferView
    lie (10^9 elements with no buffer, offsets past the end), bufferViews beyond their
    buffer and strides shorter than an element, buffers whose URI is missing, a folder,
    a loop, a device, outside the asset, or a bad data URI; node graphs with cycles (a
    node that is its own child), shared children (an exponential instancing tree),
    missing nodes, hostile matrices and TRS values; primitive modes 0-7, missing and
    out-of-range attributes, materials and textures that lie, JSON nested 100,000 deep,
    a document that is not an object; GLB headers and chunk lengths that lie, missing
    or duplicated chunks.
"""

from __future__ import annotations

import base64
import json
import struct

import numpy as np
from hypothesis import strategies as st

from luxel_fuzz.common import (
    HOSTILE_INTS,
    int_text,
    json_int,
    json_number,
    knobs,
    mutate,
    number_text,
    reference,
    tiny_png,
)
from luxel_fuzz.sandbox import Case

__all__ = ["obj_files", "ply_files", "gltf_files", "mesh_files", "mesh_cases"]


# ---- OBJ and MTL ---------------------------------------------------------------------


def _mtl(draw, stem: str) -> dict:
    k = draw(knobs())
    files: dict = {}
    lines = []
    for m in range(draw(st.integers(0, 3))):
        lines.append(f"newmtl {draw(st.sampled_from(['red', 'm' + str(m), '', 'a b']))}")
        for key in draw(
            st.lists(st.sampled_from(["Kd", "Ke", "Ks", "Ns", "map_Kd"]), max_size=4)
        ):
            if key == "map_Kd":
                png = draw(st.sampled_from([tiny_png(), tiny_png()[:40], b"not a png"]))
                ref, more = reference(draw, f"{stem}_tex.png", png)
                files.update(more)
                opts = draw(st.sampled_from(["", "-s 1 1 1 ", "-bm "]))
                lines.append(f"map_Kd {opts}{ref}")
            else:
                n = draw(st.integers(0, 4))
                lines.append(
                    key + "".join(" " + draw(number_text(k, 0, 1)) for _ in range(n))
                )
    data = "\n".join(lines).encode()
    if k.bytes:
        data = mutate(draw, data)
    return {f"{stem}.mtl": data, **files}


def obj_files(draw, stem: str = "m") -> dict:
    """An OBJ file ``stem.obj`` and its MTL library and textures."""
    k = draw(knobs())
    files: dict = {}
    nv, nt, nn = (draw(st.integers(0, 8)) for _ in range(3))
    lines = []
    for _ in range(nv):
        n = draw(st.sampled_from([3, 3, 3, 4, 0, 2, 5]) if k.numbers else st.just(3))
        lines.append("v " + " ".join(draw(number_text(k)) for _ in range(n)))
    for _ in range(nt):
        lines.append("vt " + " ".join(draw(number_text(k, 0, 1)) for _ in range(2)))
    for _ in range(nn):
        lines.append("vn " + " ".join(draw(number_text(k, -1, 1)) for _ in range(3)))

    def index(count: int) -> str:
        c = max(count, 1)
        valid = st.one_of(st.integers(1, c), st.integers(-c, -1)).map(str)
        return draw(st.one_of(valid, valid, int_text(k, -c, c)) if k.numbers else valid)

    for _ in range(draw(st.integers(0, 6))):
        forms = ["v", "v/t", "v/t/n", "v//n"] + (
            ["v/", "v/t/n/x", "/"] if k.structure else []
        )
        form = draw(st.sampled_from(forms))
        corners = []
        sizes = [3, 3, 4, 5] + ([0, 1, 2, 200, 2000] if k.structure else [])
        size = draw(st.sampled_from(sizes))
        for _ in range(min(size, 6)):
            parts = {"v": index(nv), "t": index(nt), "n": index(nn), "x": "9"}
            corners.append("".join(parts.get(ch, ch) for ch in form))
        corners = (corners * (size // max(len(corners), 1) + 1))[
            :size
        ]  # long faces repeat
        lines.append("f " + " ".join(corners))
    for _ in range(draw(st.integers(0, 3))):
        kind = draw(
            st.sampled_from(["usemtl", "o", "g", "s", "mtllib", "l", "junk", "#", "cont"])
        )
        if kind == "mtllib":
            ref, more = reference(draw, f"{stem}.mtl", None)
            if ref == f"{stem}.mtl":
                more = _mtl(draw, stem)
            files.update(more)
            lines.append(f"mtllib {ref}")
        elif kind == "cont":
            lines.append("v 1 \\\n 2 \\")
        else:
            lines.append(f"{kind} {draw(st.sampled_from(['red', 'x', '', 'a b', 'm0']))}")
    if k.structure:
        lines = draw(st.permutations(lines))
    sep = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    data = sep.join(lines).encode()
    if k.bytes:
        data = mutate(draw, data)
    return {f"{stem}.obj": data, **files}


# ---- PLY -----------------------------------------------------------------------------

_PLY_PACK = {
    "char": "b",
    "uchar": "B",
    "short": "h",
    "ushort": "H",
    "int": "i",
    "uint": "I",
    "float": "f",
    "double": "d",
    "int8": "b",
    "uint8": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "float32": "f",
    "float64": "d",
}
_PLY_RANGE = {
    "b": (-128, 127),
    "B": (0, 255),
    "h": (-(2**15), 2**15 - 1),
    "H": (0, 2**16 - 1),
    "i": (-(2**31), 2**31 - 1),
    "I": (0, 2**32 - 1),
}


def _ply_value(draw, k, code: str, lo: float, hi: float):
    if code in "fd":
        if k.numbers:
            return draw(
                st.one_of(st.floats(lo, hi), st.floats(width=32 if code == "f" else 64))
            )
        return draw(st.floats(lo, hi))
    a, b = _PLY_RANGE[code]
    return draw(
        st.integers(max(a, int(lo)), min(b, int(hi)))
        if not k.numbers
        else st.integers(a, b)
    )


def ply_files(draw, stem: str = "m") -> dict:
    """A PLY file ``stem.ply``: a header with elements and properties, and a body that
    may disagree with it."""
    k = draw(knobs())
    fmt = draw(
        st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian"])
        if not k.numbers
        else st.sampled_from(
            [
                "ascii",
                "binary_little_endian",
                "binary_big_endian",
                "binary",
                "",
                "ascii 2.0",
            ]
        )
    )
    scalar_types = ["float", "double", "float32", "uchar", "int", "short"]
    bad_types = ["float128", "list", "", "string"]
    count_types = ["uchar", "uint8", "int", "uint", "ushort", "char"]
    item_types = ["int", "uint", "int32", "uint32", "ushort", "uchar"]
    nv, nf = draw(st.integers(0, 6)), draw(st.integers(0, 5))

    def declared(n: int) -> str:
        if k.numbers and draw(st.booleans()):
            return draw(
                st.sampled_from(
                    [
                        *map(str, HOSTILE_INTS),
                        str(n + 1),
                        str(max(n - 1, 0)),
                        "99999999999",
                        "x",
                        "1e3",
                        "",
                    ]
                )
            )
        return str(n)

    vprops = [(draw(st.sampled_from(scalar_types[:3])), c) for c in "xyz"]
    if draw(st.booleans()):
        vprops += [("float", c) for c in ("nx", "ny", "nz")]
    if draw(st.booleans()):
        vprops += [
            ("float", c)
            for c in draw(
                st.sampled_from([("u", "v"), ("s", "t"), ("texture_u", "texture_v")])
            )
        ]
    if k.structure and draw(st.booleans()):
        vprops.insert(
            draw(st.integers(0, len(vprops))),
            (draw(st.sampled_from(bad_types + scalar_types)), "junk"),
        )
    ct = draw(st.sampled_from(count_types + (["float", "double"] if k.numbers else [])))
    it = draw(st.sampled_from(item_types + (["float"] if k.numbers else [])))
    lname = draw(
        st.sampled_from(["vertex_indices", "vertex_indices", "vertex_index", "other"])
    )
    elements = [("vertex", nv, vprops, None), ("face", nf, [], (ct, it, lname))]
    if k.structure and draw(st.booleans()):
        elements.insert(
            draw(st.integers(0, 2)),
            (
                "edge",
                draw(st.integers(0, 3)),
                [("int", "vertex1"), ("int", "vertex2")],
                None,
            ),
        )

    header = ["ply", f"format {fmt} 1.0", "comment fuzz"]
    for name, n, props, lst in elements:
        header.append(f"element {name} {declared(n)}")
        header += [f"property {t} {p}" for t, p in props]
        if lst:
            header.append(f"property list {lst[0]} {lst[1]} {lst[2]}")
    if not (k.structure and draw(st.integers(0, 5)) == 0):
        header.append("end_header")
    head = ("\n".join(header) + "\n").encode()

    order = ">" if fmt == "binary_big_endian" else "<"
    binary = fmt.startswith("binary")
    body = b""
    for _, n, props, lst in elements:
        for _ in range(n):
            row_text, row_bin = [], b""
            for t, _p in props:
                code = _PLY_PACK.get(t, "f")
                if binary:
                    row_bin += struct.pack(
                        order + code, _ply_value(draw, k, code, -10, 10)
                    )
                else:
                    row_text.append(draw(number_text(k)))
            if lst:
                corners = draw(st.integers(3, 5))
                shown = corners
                if k.numbers and draw(st.booleans()):
                    shown = draw(
                        st.sampled_from([0, 1, 2, 255, 2**32 - 1, -1, 2**31, corners + 1])
                    )
                idx = [
                    draw(
                        st.integers(0, max(nv - 1, 0))
                        if not k.numbers
                        else st.integers(-2, nv + 2)
                    )
                    for _ in range(corners)
                ]
                if binary:
                    cc, ic = _PLY_PACK.get(lst[0], "B"), _PLY_PACK.get(lst[1], "i")
                    if cc in _PLY_RANGE:
                        a, b = _PLY_RANGE[cc]
                        shown = min(max(shown, a), b)
                    row_bin += struct.pack(order + cc, shown)
                    for i in idx:
                        if ic in _PLY_RANGE:
                            a, b = _PLY_RANGE[ic]
                            i = min(max(i, a), b)
                        row_bin += struct.pack(order + ic, i)
                else:
                    row_text += [str(shown), *map(str, idx)]
            body += row_bin if binary else (" ".join(row_text) + "\n").encode()
    data = head + body
    if k.bytes:
        data = mutate(draw, data)
    return {f"{stem}.ply": data}


# ---- glTF and GLB ----------------------------------------------------------------------

_COMPONENT = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}
_TYPES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def _lie(draw, k, true_value, wrong):
    """``true_value``, or (for hostile knobs, one time in four) one of ``wrong``."""
    if k.numbers and draw(st.integers(0, 3)) == 0:
        return draw(wrong)
    return true_value


def _node_graph(draw, k, n_meshes: int) -> tuple[list, list]:
    """Nodes and the default scene's roots: a tree, a tree with a cycle or shared
    children, an exponential instancing tree, or arbitrary links."""
    shape = "tree"
    if k.structure:
        shape = draw(
            st.sampled_from(["tree", "self", "cycle", "shared", "fan", "random"])
        )
    n = draw(st.integers(1, 6))
    nodes: list[dict] = [{} for _ in range(n)]
    for i in range(1, n):
        nodes[draw(st.integers(0, i - 1))].setdefault("children", []).append(i)
    if shape == "self":
        j = draw(st.integers(0, n - 1))
        nodes[j].setdefault("children", []).append(j)
    elif shape == "cycle" and n > 1:
        nodes[n - 1].setdefault("children", []).append(0)
    elif shape == "shared" and n > 2:
        nodes[1].setdefault("children", []).append(n - 1)
    elif shape == "fan":
        # Node i lists node i + 1 m times: m^depth instances of the last one's mesh.
        depth, m = draw(st.integers(2, 8)), draw(st.integers(2, 40))
        nodes = [{"children": [i + 1] * m} for i in range(depth)] + [{}]
        n = len(nodes)
    elif shape == "random":
        for node in nodes:
            node["children"] = draw(st.lists(st.integers(-1, n), max_size=3))
    for node in nodes:
        if n_meshes and draw(st.booleans()):
            node["mesh"] = _lie(
                draw, k, draw(st.integers(0, n_meshes - 1)), json_int(k, -1, n_meshes)
            )
        transform = draw(st.sampled_from(["none", "matrix", "trs", "t"]))
        if transform == "matrix":
            size = _lie(draw, k, 16, st.sampled_from([0, 9, 15, 17]))
            node["matrix"] = [draw(json_number(k, -2, 2)) for _ in range(size)]
        elif transform == "trs":
            node["translation"] = [
                draw(json_number(k))
                for _ in range(_lie(draw, k, 3, st.sampled_from([0, 2, 4])))
            ]
            node["rotation"] = [
                draw(json_number(k, -1, 1))
                for _ in range(_lie(draw, k, 4, st.sampled_from([0, 3, 5])))
            ]
            node["scale"] = [
                draw(json_number(k, -3, 3))
                for _ in range(_lie(draw, k, 3, st.sampled_from([0, 1, 4])))
            ]
        elif transform == "t":
            node["scale"] = draw(
                st.sampled_from(
                    [[0, 0, 0], [1e200, 1e200, 1e200], [1e-200, 1, 1], [-1, 1, 1]]
                )
            )
    roots = [0] if shape != "random" else draw(st.lists(st.integers(-1, n), max_size=3))
    if shape in ("self", "cycle") and draw(st.booleans()):
        roots = list(range(n))
    return nodes, roots


def gltf_files(draw, stem: str = "m", binary: bool | None = None) -> dict:
    """A glTF 2.0 asset ``stem.gltf`` (with its buffer as a data URI or a file) or
    ``stem.glb``."""
    k = draw(knobs())
    if binary is None:
        binary = draw(st.booleans())
    files: dict = {}
    nv = draw(st.integers(3, 8))
    pos_values = st.floats(-10, 10, width=32)
    if k.numbers:
        pos_values = st.one_of(pos_values, st.floats(width=32))
    positions = np.array(
        draw(st.lists(pos_values, min_size=3 * nv, max_size=3 * nv)), np.float32
    )
    index_type = draw(st.sampled_from([5121, 5123, 5125]))
    n_idx = draw(st.integers(0, 12))
    hi = nv - 1 if not k.numbers else nv + 2
    indices = np.array(
        draw(st.lists(st.integers(0, hi), min_size=n_idx, max_size=n_idx)),
        np.dtype(_COMPONENT[index_type]),
    )
    arrays = {
        "POSITION": (positions, 5126, "VEC3", nv),
        "indices": (indices, index_type, "SCALAR", n_idx),
    }
    if draw(st.booleans()):
        arrays["NORMAL"] = (np.tile(np.float32([0, 0, 1]), nv), 5126, "VEC3", nv)
    if draw(st.booleans()):
        arrays["TEXCOORD_0"] = (
            np.linspace(0, 1, 2 * nv, dtype=np.float32),
            5126,
            "VEC2",
            nv,
        )
    if draw(st.booleans()):
        arrays["TANGENT"] = (np.tile(np.float32([1, 0, 0, 1]), nv), 5126, "VEC4", nv)

    # One buffer: each array in its own 4-aligned bufferView.
    buf = b""
    views, accessors, attributes = [], [], {}
    for name, (arr, comp, typ, count) in arrays.items():
        raw = arr.tobytes()
        view = {"buffer": _lie(draw, k, 0, json_int(k, -1, 2)), "byteLength": len(raw)}
        if buf:
            view["byteOffset"] = len(buf)
        view["byteOffset"] = _lie(
            draw, k, view.get("byteOffset", 0), json_int(k, 0, 4 * len(buf) + 64)
        )
        view["byteLength"] = _lie(draw, k, len(raw), json_int(k, 0, 4 * len(raw) + 64))
        if draw(st.integers(0, 3)) == 0:
            view["byteStride"] = _lie(draw, k, 12, json_int(k, 0, 256))
        buf += raw + b"\0" * (-len(raw) % 4)
        acc = {
            "bufferView": len(views),
            "componentType": comp,
            "count": count,
            "type": typ,
        }
        acc["bufferView"] = _lie(draw, k, acc["bufferView"], json_int(k, -1, 8))
        acc["count"] = _lie(
            draw,
            k,
            count,
            st.sampled_from(
                [10**9, 2**32, 2**31, -1, 0, count + 1, 1.5, 10**400, "3", None]
            ),
        )
        acc["componentType"] = _lie(
            draw, k, comp, st.sampled_from([5120, 5122, 5124, 5126, 0, "5126"])
        )
        acc["type"] = _lie(
            draw,
            k,
            typ,
            st.sampled_from(["SCALAR", "VEC2", "VEC4", "MAT4", "MAT2", "", 3]),
        )
        if draw(st.integers(0, 5)) == 0:
            acc["byteOffset"] = draw(json_int(k, 0, 64))
        if k.structure and draw(st.integers(0, 3)) == 0:
            del acc["bufferView"]  # all zeros, count elements
            if draw(st.booleans()):
                acc["count"] = draw(st.sampled_from([10**9, 10**6, 2**28]))
        if k.structure and draw(st.integers(0, 5)) == 0:
            acc["sparse"] = {"count": 1}
        if draw(st.integers(0, 5)) == 0:
            acc["normalized"] = True
        views.append(view)
        if name == "indices":
            index_accessor = len(accessors)
        else:
            attributes[name] = len(accessors)
        accessors.append(acc)

    buffer: dict = {"byteLength": _lie(draw, k, len(buf), json_int(k, 0, 2 * len(buf)))}
    if not binary or draw(st.integers(0, 5)) == 0:
        how = draw(
            st.sampled_from(
                ["data", "file"] + (["none", "bad-data"] if k.structure else [])
            )
        )
        if how == "data":
            buffer["uri"] = (
                "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
            )
        elif how == "bad-data":
            buffer["uri"] = draw(
                st.sampled_from(
                    ["data:", "data:,", "data:;base64,@@@", "data:x;base64,QUJD="]
                )
            )
        elif how == "file":
            ref, more = reference(draw, f"{stem}.bin", buf)
            files.update(more)
            buffer["uri"] = ref

    # Materials and textures: an embedded PNG (data URI or bufferView) or a file.
    images, textures, materials = [], [], []
    if draw(st.booleans()):
        png = draw(st.sampled_from([tiny_png(), tiny_png()[:50], b"\x89PNG\r\n\x1a\nxx"]))
        how = draw(st.sampled_from(["data", "file", "view"]))
        if how == "data":
            images.append(
                {"uri": "data:image/png;base64," + base64.b64encode(png).decode()}
            )
        elif how == "file":
            ref, more = reference(draw, f"{stem}_tex.png", png)
            files.update(more)
            images.append({"uri": ref})
        else:
            views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(png)})
            buf += png + b"\0" * (-len(png) % 4)
            if "uri" in buffer and buffer["uri"].startswith("data:application"):
                buffer["uri"] = (
                    "data:application/octet-stream;base64,"
                    + base64.b64encode(buf).decode()
                )
            buffer["byteLength"] = len(buf)
            images.append({"bufferView": len(views) - 1, "mimeType": "image/png"})
        textures.append({"source": _lie(draw, k, 0, json_int(k, -1, 3))})
        mat: dict = {"pbrMetallicRoughness": {}}
        pbr = mat["pbrMetallicRoughness"]
        pbr["baseColorFactor"] = [
            draw(json_number(k, 0, 1))
            for _ in range(_lie(draw, k, 4, st.sampled_from([0, 2, 3, 5])))
        ]
        if draw(st.booleans()):
            pbr["baseColorTexture"] = {
                "index": _lie(draw, k, 0, json_int(k, -1, 3)),
                "texCoord": _lie(draw, k, 0, json_int(k, 0, 3)),
            }
        if draw(st.booleans()):
            mat["normalTexture"] = {
                "index": _lie(draw, k, 0, json_int(k, -1, 3)),
                "scale": draw(json_number(k)),
            }
        if draw(st.booleans()):
            mat["emissiveFactor"] = [
                draw(json_number(k, 0, 5))
                for _ in range(_lie(draw, k, 3, st.sampled_from([0, 1, 4])))
            ]
            mat["extensions"] = {
                "KHR_materials_emissive_strength": {
                    "emissiveStrength": draw(json_number(k, 0, 100))
                }
            }
        materials.append(mat)

    prims = []
    for _ in range(draw(st.integers(1, 3))):
        prim: dict = {"attributes": dict(attributes)}
        if draw(st.integers(0, 3)) > 0:
            prim["indices"] = _lie(draw, k, index_accessor, json_int(k, -1, 8))
        if draw(st.booleans()):
            prim["mode"] = draw(
                st.sampled_from([4, 5, 6]) if not k.numbers else json_int(k, 0, 7)
            )
        if materials and draw(st.booleans()):
            prim["material"] = _lie(draw, k, 0, json_int(k, -1, 3))
        if k.numbers and draw(st.integers(0, 4)) == 0:
            prim["attributes"]["POSITION"] = draw(json_int(k, -1, 8))
        if k.numbers and draw(st.integers(0, 6)) == 0:
            del prim["attributes"]["POSITION"]
        prims.append(prim)
    n_meshes = draw(st.integers(1, 2))
    meshes = [{"primitives": prims, "name": "part"} for _ in range(n_meshes)]
    nodes, roots = _node_graph(draw, k, n_meshes)
    doc: dict = {
        "asset": {"version": "2.0"},
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
        "meshes": meshes,
        "nodes": nodes,
    }
    if not k.structure or draw(st.booleans()):
        doc["scenes"] = [{"nodes": roots}]
        doc["scene"] = _lie(draw, k, 0, json_int(k, -1, 2))
    if materials:
        doc.update(materials=materials, textures=textures, images=images)
    if k.structure and draw(st.integers(0, 3)) == 0:
        key = draw(st.sampled_from(sorted(doc)))
        doc[key] = draw(st.sampled_from([{}, "x", 3, None, [None], [[]]]))
    text = json.dumps(doc)
    if k.structure and draw(st.integers(0, 5)) == 0:
        depth = draw(st.sampled_from([1000, 100_000]))
        text = text[:-1] + ', "extras": ' + "[" * depth + "]" * depth + "}"
    if k.structure and draw(st.integers(0, 7)) == 0:
        text = draw(st.sampled_from(["[]", "3", "null", '"glTF"', "{"]))
    doc_bytes = text.encode()

    if not binary:
        data = doc_bytes
    else:
        js = doc_bytes + b" " * (-len(doc_bytes) % 4)
        chunks = [(js, 0x4E4F534A), (buf, 0x004E4942)]
        if k.structure and draw(st.booleans()):
            chunks.insert(draw(st.integers(0, 2)), (b"junk", 0x12345678))
        if k.structure and draw(st.integers(0, 2)) == 0:
            del chunks[draw(st.integers(0, len(chunks) - 1))]
        body = b""
        for payload, kind in chunks:
            size = _lie(
                draw,
                k,
                len(payload),
                st.sampled_from([0, 1, 2**32 - 1, len(payload) + 8, 10**6]),
            )
            body += struct.pack("<II", size, kind) + payload
        magic = _lie(draw, k, 0x46546C67, st.sampled_from([0, 0x46546C66]))
        version = _lie(draw, k, 2, st.sampled_from([1, 3, 2**32 - 1]))
        length = _lie(draw, k, 12 + len(body), st.sampled_from([0, 12, 2**32 - 1, 11]))
        data = struct.pack("<III", magic, version, length) + body
    if k.bytes:
        data = mutate(draw, data)
    return {f"{stem}.{'glb' if binary else 'gltf'}": data, **files}


# ---- cases -------------------------------------------------------------------------

_MAKERS = {"obj": obj_files, "ply": ply_files, "gltf": gltf_files}


def mesh_files(draw, stem: str, fmt: str | None = None) -> tuple[str, dict]:
    """The name of a mesh file in a random (or the given) format, and its files."""
    fmt = fmt or draw(st.sampled_from(sorted(_MAKERS)))
    files = _MAKERS[fmt](draw, stem)
    main = next(
        n
        for n in files
        if n.startswith(stem + ".")
        and n.rsplit(".", 1)[1] in ("obj", "ply", "gltf", "glb")
    )
    return main, files


@st.composite
def mesh_cases(draw, fmt: str) -> Case:
    """A case for ``load_mesh``: ``fmt`` is ``obj``, ``ply`` or ``gltf`` (with GLB)."""
    main, files = mesh_files(draw, "m", fmt)
    return Case("mesh", main, files, label=fmt)
