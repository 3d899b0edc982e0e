"""Mesh loading: round trips through independent writers, the shared assets, errors."""

import base64
import io
import json
import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image as PILImage

from luxel.errors import LuxelError
from luxel.io.meshes import load_mesh
from luxel.util.color import srgb_to_linear

SQRT_HALF = 0.5**0.5
ASSETS = Path(__file__).parents[3] / ".." / "shared" / "assets"


def _asset(*parts):
    p = ASSETS.joinpath(*parts)
    if not p.is_file():
        pytest.skip(f"shared asset {p} not present")
    return p


# ---- random meshes -------------------------------------------------------------------


@st.composite
def meshes(draw):
    """A small random mesh whose faces reference every vertex (so order is checkable)."""
    seed = draw(st.integers(0, 2**32 - 1))
    nv = draw(st.integers(3, 12))
    extra = draw(st.integers(0, 6))
    rng = np.random.default_rng(seed)
    corners = np.concatenate([rng.permutation(nv), rng.integers(0, nv, 3 * extra)])
    corners = np.concatenate([corners, rng.integers(0, nv, (-len(corners)) % 3)])
    positions = rng.normal(size=(nv, 3)) * 10.0 ** rng.integers(-3, 4)
    normals = rng.normal(size=(nv, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return (
        positions,
        corners.reshape(-1, 3).astype(np.int64),
        rng.random((nv, 2)),
        normals,
    )


def _write_obj(path, positions, faces, uvs, normals, *, crlf, relative):
    nl = "\r\n" if crlf else "\n"
    lines = ["# written by the test", "o thing"]
    # repr of a Python float round-trips exactly.
    lines += [f"v {x!r}\t{y!r} {z!r}" for x, y, z in positions.tolist()]
    lines += [f"vt {u!r} {v!r}" for u, v in uvs.tolist()]
    lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in normals.tolist()]
    n = len(positions)
    for f in faces:
        idx = [i - n if relative else i + 1 for i in f]
        lines.append("f " + " ".join(f"{i}/{i}/{i}" for i in idx) + "  ")
    path.write_bytes(nl.join(lines).encode())


_SETTINGS = settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


@_SETTINGS
@given(mesh=meshes(), crlf=st.booleans(), relative=st.booleans())
def test_obj_round_trip(tmp_path, mesh, crlf, relative):
    positions, faces, uvs, normals = mesh
    _write_obj(
        tmp_path / "m.obj", positions, faces, uvs, normals, crlf=crlf, relative=relative
    )
    (m,) = load_mesh(tmp_path / "m.obj")
    assert m.name == "thing" and m.material is None
    np.testing.assert_array_equal(m.positions, positions)
    np.testing.assert_array_equal(m.indices, faces)
    np.testing.assert_array_equal(m.uvs, uvs)
    np.testing.assert_allclose(m.normals, normals, atol=1e-12)


@_SETTINGS
@given(mesh=meshes(), encoding=st.sampled_from(["ascii", "binary"]))
def test_ply_round_trip_through_trimesh_exporter(tmp_path, mesh, encoding):
    positions, faces, uvs, _ = mesh
    tm = trimesh.Trimesh(positions, faces, process=False)
    tm.visual = trimesh.visual.TextureVisuals(uv=uvs)
    (tmp_path / "m.ply").write_bytes(tm.export(file_type="ply", encoding=encoding))
    (m,) = load_mesh(tmp_path / "m.ply")
    # trimesh writes float32 positions (ASCII with 8 decimals) and float64 uvs.
    np.testing.assert_allclose(m.positions, positions, rtol=1e-6, atol=1e-8)
    np.testing.assert_array_equal(m.indices, faces)
    np.testing.assert_allclose(m.uvs, uvs, atol=1e-7)


@_SETTINGS
@given(mesh=meshes())
def test_glb_round_trip_through_trimesh_exporter(tmp_path, mesh):
    positions, faces, uvs, _ = mesh
    tm = trimesh.Trimesh(positions, faces, process=False)
    tm.visual = trimesh.visual.TextureVisuals(
        uv=uvs
    )  # trimesh flips v for glTF on export
    (tmp_path / "m.glb").write_bytes(tm.export(file_type="glb"))
    (m,) = load_mesh(tmp_path / "m.glb")
    np.testing.assert_allclose(m.positions, positions.astype(np.float32), rtol=1e-7)
    np.testing.assert_array_equal(m.indices, faces)
    np.testing.assert_allclose(m.uvs, uvs, atol=1e-6)


def test_ply_binary_big_endian_polygons_normals_and_extra_elements(tmp_path):
    header = (
        "ply\nformat binary_big_endian 1.0\nelement vertex 5\n"
        "property double x\nproperty double y\nproperty double z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property float texture_u\nproperty float texture_v\n"
        "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
        "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    )
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 2, 0]], float)
    body = b""
    for i, p in enumerate(pos):
        body += struct.pack(">3d3f2f", *p, 0, 0, 2.0, i / 4, 1 - i / 4)
    body += struct.pack(">B4iB", 4, 0, 1, 2, 3, 7) + struct.pack(">B3iB", 3, 2, 4, 3, 7)
    body += struct.pack(">2i", 0, 1)
    (tmp_path / "p.ply").write_bytes(header.encode() + body)
    (m,) = load_mesh(tmp_path / "p.ply")
    np.testing.assert_array_equal(m.positions, pos)
    np.testing.assert_array_equal(m.indices, [[0, 1, 2], [0, 2, 3], [2, 4, 3]])  # fans
    np.testing.assert_array_equal(m.normals, np.tile([0, 0, 1.0], (5, 1)))
    np.testing.assert_allclose(m.uvs[:, 0], np.arange(5) / 4)


# ---- glTF written by hand: node transforms, winding, materials -------------------------


def _gltf_doc(png: bytes):
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    nrm = np.array([[0, 0, 1]] * 3, np.float32)
    uv = np.array([[0, 0], [1, 0], [0, 0.25]], np.float32)  # glTF: v down the image
    idx = np.array([0, 1, 2], np.uint16)
    blob = pos.tobytes() + nrm.tobytes() + uv.tobytes() + idx.tobytes() + b"\0\0"
    views = [(0, 36), (36, 36), (72, 24), (96, 6)]
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "parent", "translation": [0, 0, 5], "children": [1, 2]},
            # 90 degrees about z, scale 2: (x, y) -> (-2y, 2x)
            {"name": "rot", "mesh": 0, "rotation": [0, 0, SQRT_HALF, SQRT_HALF],
             "scale": [2, 2, 2]},
            {"name": "mirror", "mesh": 0, "matrix": [-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0,
                                                      0, 0, 0, 1]},
        ],
        "meshes": [{"name": "tri", "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
            "indices": 3, "material": 0}]}],
        "materials": [{
            "name": "m",
            "pbrMetallicRoughness": {"baseColorFactor": [0.123, 0.5, 1.0, 1.0],
                                     "baseColorTexture": {"index": 0}},
            "emissiveFactor": [1.0, 0.5, 0.25],
            "extensions": {
                "KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in views],
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64,"
                            + base64.b64encode(blob).decode()}],
    }  # fmt: skip
    return doc


def test_gltf_transforms_winding_and_material(tmp_path):
    buf = io.BytesIO()
    PILImage.new("RGB", (2, 2), (255, 128, 0)).save(buf, format="PNG")
    (tmp_path / "s.gltf").write_text(json.dumps(_gltf_doc(buf.getvalue())))
    rot, mirror = load_mesh(tmp_path / "s.gltf")
    assert (rot.name, mirror.name) == ("rot", "mirror")
    np.testing.assert_allclose(
        rot.positions, [[0, 0, 5], [0, 2, 5], [-2, 0, 5]], atol=1e-6
    )
    np.testing.assert_allclose(rot.normals, np.tile([0, 0, 1.0], (3, 1)), atol=1e-7)
    np.testing.assert_array_equal(rot.indices, [[0, 1, 2]])
    np.testing.assert_allclose(mirror.positions, [[0, 0, 5], [-1, 0, 5], [0, 1, 5]])
    np.testing.assert_array_equal(mirror.indices, [[2, 1, 0]])  # det < 0 flips winding
    for m in (rot, mirror):  # the front face still faces its normal
        p0, p1, p2 = m.positions[m.indices[0]]
        assert np.dot(np.cross(p1 - p0, p2 - p0), m.normals[0]) > 0
    np.testing.assert_allclose(rot.uvs, [[0, 1], [1, 1], [0, 0.75]])  # v flipped to GL
    mat = rot.material
    assert mat.base_color == pytest.approx((0.123, 0.5, 1.0), abs=1e-15)  # not quantised
    assert mat.emission == pytest.approx((4.0, 2.0, 1.0))
    expected = srgb_to_linear(np.array([1.0, 128 / 255, 0.0])) * [0.123, 0.5, 1.0]
    np.testing.assert_allclose(mat.base_color_texture[0, 0], expected, rtol=1e-6)


@pytest.mark.parametrize(
    "uri",
    ["../outside.bin", "sub/../../outside.bin", "/etc/passwd", "file:///etc/passwd",
     "http://example.com/b.bin", "%2E%2E/outside.bin"],
)  # fmt: skip
def test_gltf_uris_outside_the_asset_are_refused(tmp_path, uri):
    # glTF references its files relative to the asset; one that is absolute or climbs
    # out of the asset's folder is refused, naming the buffer, and nothing is read.
    buf = io.BytesIO()
    PILImage.new("RGB", (2, 2), (255, 128, 0)).save(buf, format="PNG")
    doc = _gltf_doc(buf.getvalue())
    blob = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    (tmp_path / "outside.bin").write_bytes(blob)  # the file it must not reach
    (tmp_path / "asset").mkdir()
    doc["buffers"][0]["uri"] = uri
    (tmp_path / "asset" / "s.gltf").write_text(json.dumps(doc))
    with pytest.raises(LuxelError, match=r"is absolute|leaves the asset's folder") as e:
        load_mesh(tmp_path / "asset" / "s.gltf")
    assert e.value.element == "buffers[0]"
    # The same buffer beside the asset loads.
    (tmp_path / "asset" / "b.bin").write_bytes(blob)
    doc["buffers"][0]["uri"] = "b.bin"
    (tmp_path / "asset" / "s.gltf").write_text(json.dumps(doc))
    assert len(load_mesh(tmp_path / "asset" / "s.gltf")) == 2


# ---- shared assets -------------------------------------------------------------------


def test_cornell_box_mcguire():
    meshes = load_mesh(_asset("cornell-box-mcguire", "CornellBox-Original.obj"))
    names = [m.name for m in meshes]
    assert names == ["floor", "ceiling", "backWall", "rightWall", "leftWall", "shortBox",
                     "tallBox", "light"]  # fmt: skip
    # 18 quads (each box has 5 distinct faces plus one duplicated side, README) -> 36.
    assert sum(len(m.indices) for m in meshes) == 36
    by = {m.name: m for m in meshes}
    assert by["leftWall"].material.base_color == (0.63, 0.065, 0.05)
    assert by["rightWall"].material.base_color == (0.14, 0.45, 0.091)
    assert by["floor"].material.base_color == (0.725, 0.71, 0.68)
    assert by["light"].material.emission == (17.0, 12.0, 4.0)
    assert all(by[n].material.emission == (0, 0, 0) for n in names if n != "light")
    light = by["light"]
    p0, p1, p2 = light.positions[light.indices[0]]
    assert np.cross(p1 - p0, p2 - p0)[1] < 0  # wound to face down (-y), README
    np.testing.assert_allclose(light.positions[:, 1], 1.98)
    allp = np.concatenate([m.positions for m in meshes])
    np.testing.assert_allclose(allp.min(0), [-1.02, 0.0, -1.04])
    np.testing.assert_allclose(allp.max(0), [1.0, 1.99, 0.99])


@pytest.mark.parametrize(
    ("name", "nv", "nf"),
    [("bun_zipper.ply", 35947, 69451), ("bun_zipper_res2.ply", 8171, 16301),
     ("bun_zipper_res3.ply", 1889, 3851), ("bun_zipper_res4.ply", 453, 948)],
)  # fmt: skip
def test_stanford_bunny_counts(name, nv, nf):
    (m,) = load_mesh(_asset("stanford-bunny", name))
    assert m.positions.shape == (nv, 3) and m.indices.shape == (nf, 3)
    assert m.normals is None and m.uvs is None
    if name == "bun_zipper.ply":  # bounding box quoted in the README
        np.testing.assert_allclose(
            m.positions.min(0), [-0.0947, 0.0330, -0.0619], atol=1e-4
        )
        np.testing.assert_allclose(
            m.positions.max(0), [0.0610, 0.1873, 0.0588], atol=1e-4
        )


def test_gltf_texture_coordinate_orientation():
    meshes = load_mesh(
        _asset("gltf-TextureCoordinateTest", "glTF-Binary", "TextureCoordinateTest.glb")
    )
    by = {m.name: m for m in meshes}
    assert sum(len(m.indices) for m in meshes) == 10  # README: 10 triangles
    # README: TopLeft's glTF uvs span ~0..0.4 in both (v down); in OpenGL convention the
    # top-left of the image is u in [0, 0.4], v in [0.6, 1].
    expected = {
        "TopLeftObj": ((0, 0.6), (0.4, 1.0)),
        "TopRightObj": ((0.6, 0.6), (1.0, 1.0)),
        "BottomLeftObj": ((0, 0), (0.4, 0.4)),
        "BottomRightObj": ((0.6, 0), (1.0, 0.4)),
    }
    for name, (lo, hi) in expected.items():
        m = by[name]
        np.testing.assert_allclose(m.uvs.min(0), lo, atol=1e-6)
        np.testing.assert_allclose(m.uvs.max(0), hi, atol=1e-6)
        # The quad sits in the matching quadrant of the scene and faces +z (the viewer).
        centre = m.positions.mean(0)
        assert np.sign(centre[0]) == (-1 if "Left" in name else 1)
        assert np.sign(centre[1]) == (1 if "Top" in name else -1)
        for tri in m.indices:
            p0, p1, p2 = m.positions[tri]
            assert np.cross(p1 - p0, p2 - p0)[2] > 0
        tex = m.material.base_color_texture
        assert tex.shape == (512, 512, 3) and tex.dtype == np.float32
    assert by["BackPlane"].uvs is None


# ---- errors ------------------------------------------------------------------------


def test_errors_name_the_file(tmp_path):
    with pytest.raises(LuxelError, match="nothere.obj.*not found"):
        load_mesh(tmp_path / "nothere.obj")
    with pytest.raises(LuxelError, match=r"m\.stl.*unknown mesh format"):
        (tmp_path / "m.stl").write_text("solid")
        load_mesh(tmp_path / "m.stl")
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    with pytest.raises(LuxelError, match=r"nan\.obj: mesh 'nan': vertex 2 .*non-finite"):
        load_mesh(tmp_path / "nan.obj")
    (tmp_path / "idx.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 4\n")
    with pytest.raises(
        LuxelError, match=r"idx\.obj: mesh 'red', line 5: index 4 out of range"
    ):
        load_mesh(tmp_path / "idx.obj")
    (tmp_path / "bad.obj").write_text("v 0 zero 0\n")
    with pytest.raises(LuxelError, match=r"bad\.obj: line 1: bad 'v'"):
        load_mesh(tmp_path / "bad.obj")
    (tmp_path / "empty.obj").write_text("v 0 0 0\n")
    with pytest.raises(LuxelError, match=r"empty\.obj.*no triangles"):
        load_mesh(tmp_path / "empty.obj")
    ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    ply += "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    ply += "end_header\n0 0 0\n1 0 0\n0 1 0\n"
    (tmp_path / "oob.ply").write_text(ply + "3 0 1 3\n")
    with pytest.raises(
        LuxelError, match=r"oob\.ply: mesh 'oob': vertex index 3 out of range"
    ):
        load_mesh(tmp_path / "oob.ply")
    (tmp_path / "inf.ply").write_text(ply.replace("1 0 0", "inf 0 0") + "3 0 1 2\n")
    with pytest.raises(LuxelError, match=r"inf\.ply: mesh 'inf'.*non-finite"):
        load_mesh(tmp_path / "inf.ply")
    (tmp_path / "g.glb").write_bytes(b"garbage!" * 4)
    with pytest.raises(LuxelError, match=r"g\.glb"):
        load_mesh(tmp_path / "g.glb")


def test_missing_mtl_and_texture(tmp_path, caplog):
    (tmp_path / "a.obj").write_text(
        "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n"
    )
    (m,) = load_mesh(tmp_path / "a.obj")
    assert m.material.name == "x" and "gone.mtl" in caplog.text
    (tmp_path / "b.mtl").write_text("newmtl x\nKd 0.1 0.2 0.3\nmap_Kd -s 1 1 1 tex.png\n")
    (tmp_path / "b.obj").write_text(
        "mtllib b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n"
    )
    with pytest.raises(LuxelError, match=r"tex\.png.*not found"):
        load_mesh(tmp_path / "b.obj")
    PILImage.new("RGB", (1, 1), (255, 255, 255)).save(tmp_path / "tex.png")
    (m,) = load_mesh(tmp_path / "b.obj")
    assert m.material.base_color == (0.1, 0.2, 0.3)
    np.testing.assert_allclose(m.material.base_color_texture, np.ones((1, 1, 3)))


# ---- hostile files: every count checked before anything is allocated ---------------
#
# Each class below was a hang, a memory bomb or a stray exception before the readers
# checked it (found by tests/luxel/io/test_meshes_fuzz.py and docs/robustness.md).

_PLY_HEAD = (
    "ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\n"
    "property float z\nelement face {nf}\nproperty list uchar int vertex_indices\n"
    "end_header\n"
)


def _ply(tmp_path, body: bytes, *, fmt="ascii", nv=3, nf=1, name="h.ply"):
    path = tmp_path / name
    path.write_bytes(_PLY_HEAD.format(fmt=fmt, nv=nv, nf=nf).encode() + body)
    return path


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_ply_absurd_count_names_file_element_and_limit(tmp_path, fmt):
    body = b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n" if fmt == "ascii" else bytes(40)
    path = _ply(tmp_path, body, fmt=fmt, nv=99999999999)
    with pytest.raises(LuxelError) as e:
        load_mesh(path)
    msg = str(e.value)
    assert msg.startswith(str(path)) and "\n" not in msg
    assert "element 'vertex': declares 99999999999 rows" in msg
    assert "268435456, luxel.util.limits.MAX_MESH_VERTICES" in msg
    for count in ("-1", "1e3", "x", "1" * 400):
        with pytest.raises(LuxelError, match="element 'vertex'"):
            load_mesh(_ply(tmp_path, body, fmt=fmt, nv=count))


def test_ply_counts_within_the_limit_are_checked_against_the_data(tmp_path):
    # Binary: 1000 rows of 12 bytes cannot fit in 40 bytes.
    path = _ply(tmp_path, bytes(40), fmt="binary_little_endian", nv=1000)
    with pytest.raises(LuxelError, match=r"element 'vertex': declares 1000 rows of at "
                       r"least 12 bytes, but only 40 bytes remain"):  # fmt: skip
        load_mesh(path)
    # ASCII: more rows than lines.
    path = _ply(tmp_path, b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", nf=5000)
    with pytest.raises(LuxelError, match="element 'face': declares 5000 rows but the "
                       "file ends after 1"):  # fmt: skip
        load_mesh(path)


def test_ply_lying_list_lengths(tmp_path):
    verts = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    # A list of 255 indices in a file that holds 3: not read past the end.
    path = _ply(tmp_path, verts + struct.pack("<B3i", 255, 0, 1, 2),
                fmt="binary_little_endian")  # fmt: skip
    with pytest.raises(LuxelError, match="row 0: list 'vertex_indices' of 255 items "
                       "runs past the end"):  # fmt: skip
        load_mesh(path)
    # A negative length (a signed count type) and a row that is longer than it says.
    head = _PLY_HEAD.format(fmt="binary_little_endian", nv=3, nf=1)
    (tmp_path / "neg.ply").write_bytes(
        head.replace("list uchar", "list char").encode() + verts
        + struct.pack("<b3i", -1, 0, 1, 2)
    )  # fmt: skip
    with pytest.raises(LuxelError, match="list 'vertex_indices' of -1 items"):
        load_mesh(tmp_path / "neg.ply")
    path = _ply(tmp_path, b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2 9\n")
    with pytest.raises(LuxelError, match=r"element 'face': row 0 \('3 0 1 2 9'\) does "
                       "not match"):  # fmt: skip
        load_mesh(path)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("property float z", "property float128 z"), "unknown property type 'float128'"),
        (("list uchar int", "list float int"), "must have an integer type, not float"),
        (("property float y", "property float x"), "two properties named 'x'"),
        (("format ascii 1.0", "format ebcdic 1.0"), "unknown PLY format 'ebcdic'"),
        (("element face 1", "element face"), "an element needs a name and a count"),
    ],
)
def test_ply_header_errors_name_the_line(tmp_path, change, message):
    text = _PLY_HEAD.format(fmt="ascii", nv=3, nf=1).replace(*change)
    (tmp_path / "h.ply").write_text(text + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    with pytest.raises(LuxelError, match=message):
        load_mesh(tmp_path / "h.ply")


def test_ply_without_faces_is_a_mesh_without_triangles(tmp_path):
    # An empty face element used to fail inside the fan triangulation (ValueError).
    for fmt in ("ascii", "binary_little_endian"):
        body = b"0 0 0\n1 0 0\n0 1 0\n" if fmt == "ascii" else bytes(36)
        with pytest.raises(LuxelError, match="mesh has no triangles"):
            load_mesh(_ply(tmp_path, body, fmt=fmt, nf=0))


def _gltf_triangle() -> dict:
    """One triangle: positions (36 bytes) and uint16 indices (6 bytes) in one buffer."""
    blob = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    blob += np.array([0, 1, 2], np.uint16).tobytes() + b"\0\0"
    return {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;"
                     "base64," + base64.b64encode(blob).decode()}],
    }  # fmt: skip


def _load_doc(tmp_path, doc, name="t.gltf"):
    (tmp_path / name).write_text(json.dumps(doc))
    return load_mesh(tmp_path / name)


def test_gltf_reference_triangle_loads(tmp_path):
    (m,) = _load_doc(tmp_path, _gltf_triangle())
    np.testing.assert_array_equal(m.indices, [[0, 1, 2]])


def test_gltf_accessor_of_a_billion_elements_without_a_buffer(tmp_path):
    doc = _gltf_triangle()
    doc["accessors"][0] = {"componentType": 5126, "count": 10**9, "type": "VEC3"}
    with pytest.raises(LuxelError) as e:
        _load_doc(tmp_path, doc)
    assert "accessors[0]: 'count' must be an integer from 0 to 268435456, got " in str(
        e.value
    )
    # Within the limit, an accessor without data is still refused for POSITION ...
    doc["accessors"][0]["count"] = 1000
    with pytest.raises(LuxelError, match=r"accessors\[0\]: has no bufferView"):
        _load_doc(tmp_path, doc)
    # ... and accepted (all zeros) for another attribute at POSITION's count.
    doc = _gltf_triangle()
    doc["accessors"].append({"componentType": 5126, "count": 3, "type": "VEC3"})
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 2
    (m,) = _load_doc(tmp_path, doc)
    np.testing.assert_array_equal(m.normals, np.zeros((3, 3)))


@pytest.mark.parametrize(
    ("nodes", "roots", "bad"),
    [
        ([{"mesh": 0, "children": [0]}], [0], 0),  # its own child: hung
        ([{"children": [1]}, {"mesh": 0, "children": [0]}], [0], 0),  # a 2-cycle
        ([{"children": [1, 2]}, {"children": [2]}, {"mesh": 0}], [0], 2),  # two parents
        # Node i lists node i + 1 forty times: 40^8 instances without the check.
        ([{"children": [i + 1] * 40} for i in range(8)] + [{"mesh": 0}], [0], 8),
    ],
)
def test_gltf_node_cycles_and_shared_children_are_refused(tmp_path, nodes, roots, bad):
    doc = _gltf_triangle()
    doc["nodes"], doc["scenes"] = nodes, [{"nodes": roots}]
    with pytest.raises(LuxelError, match=rf"nodes\[{bad}\]: is reached twice"):
        _load_doc(tmp_path, doc)
    # Without a scene, the roots are the nodes nobody lists: a cycle has none.
    del doc["scenes"]
    if bad == 0:
        with pytest.raises(LuxelError, match="no triangles"):
            _load_doc(tmp_path, doc)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: d["accessors"][0].update(count=4),
            r"accessors\[0\]: 4 elements of 12 "
            r"bytes, 12 apart from byte 0, need 48 bytes, but bufferViews\[0\] holds 36",
        ),
        (lambda d: d["accessors"][0].update(byteOffset=2**40), r"accessors\[0\]: .*need"),
        (
            lambda d: d["accessors"][0].update(byteOffset=-4),
            r"'byteOffset' must be an "
            r"integer from 0",
        ),
        (
            lambda d: d["bufferViews"][0].update(byteStride=4),
            r"bufferViews\[0\]: "
            r"byteStride 4 must be an integer from 12",
        ),
        (
            lambda d: d["bufferViews"][1].update(byteLength=600),
            r"bufferViews\[1\]: bytes "
            r"36 to 636 lie beyond the end of buffers\[0\] \(44 bytes\)",
        ),
        (
            lambda d: d["buffers"][0].update(byteLength=10**6),
            r"buffers\[0\]: declares "
            r"1000000 bytes but holds 44",
        ),
        (
            lambda d: d["accessors"][1].update(componentType=5126),
            "indices must be unsigned integers",
        ),
        (
            lambda d: d["accessors"][0].update(type="VEC2"),
            r"type 'VEC2', but "
            r"meshes\[0\].primitives\[0\].POSITION must be VEC3",
        ),
        (
            lambda d: d["meshes"][0]["primitives"][0].update(indices=7),
            r"refers to "
            r"accessors\[7\], which does not exist \(the file has 2\)",
        ),
        (
            lambda d: d["nodes"][0].update(matrix=[1.0] * 15),
            r"nodes\[0\]: 'matrix' must "
            r"be 16 finite numbers",
        ),
        (
            lambda d: d["nodes"][0].update(scale=[1, float("nan"), 1]),
            r"'scale' must be 3 "
            r"finite numbers",
        ),
        (
            lambda d: d["meshes"][0]["primitives"][0].update(mode=9),
            "mode 9 is not a glTF primitive mode",
        ),
        (lambda d: d.update(accessors={}), "accessors: must be a JSON array"),
        (lambda d: d["buffers"][0].update(uri="data:nothing"), r"malformed data URI"),
    ],
)
def test_gltf_lies_about_data_are_named(tmp_path, edit, message):
    doc = _gltf_triangle()
    edit(doc)
    with pytest.raises(LuxelError, match=message) as e:
        _load_doc(tmp_path, doc)
    assert "\n" not in str(e.value) and str(e.value).startswith(str(tmp_path / "t.gltf"))


def test_gltf_instances_are_counted_before_they_are_read(tmp_path, monkeypatch):
    import luxel.io.meshes as meshes

    doc = _gltf_triangle()
    doc["nodes"] = [{"children": list(range(1, 6))}] + [{"mesh": 0}] * 5
    assert len(_load_doc(tmp_path, doc)) == 5
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 4)  # five instances of one triangle
    with pytest.raises(LuxelError, match="scene: the scene instances 5 triangles and 15 "
                       "vertices, more than luxel reads"):  # fmt: skip
        _load_doc(tmp_path, doc)


def test_glb_chunk_lengths_that_lie(tmp_path):
    js = json.dumps(_gltf_triangle()).encode()
    js += b" " * (-len(js) % 4)
    good = struct.pack("<II", len(js), 0x4E4F534A) + js
    (tmp_path / "ok.glb").write_bytes(
        struct.pack("<III", 0x46546C67, 2, 12 + len(good)) + good
    )
    assert len(load_mesh(tmp_path / "ok.glb")) == 1
    for body, length, message in [
        (
            struct.pack("<II", 2**32 - 1, 0x4E4F534A) + js,
            None,
            "declares 4294967295 bytes",
        ),
        (good, 10**6, "header declares 1000000 bytes but the file has"),
        (good[:8], None, "declares"),
        (b"", None, "no JSON chunk"),
    ]:
        n = 12 + len(body) if length is None else length
        (tmp_path / "bad.glb").write_bytes(struct.pack("<III", 0x46546C67, 2, n) + body)
        with pytest.raises(LuxelError, match=message):
            load_mesh(tmp_path / "bad.glb")


def test_mesh_paths_that_are_not_files(tmp_path):
    import os

    os.symlink("loop.obj", tmp_path / "loop.obj")
    with pytest.raises(LuxelError, match=r"loop\.obj: mesh file is a symbolic-link loop"):
        load_mesh(tmp_path / "loop.obj")
    (tmp_path / "dir.ply").mkdir()
    with pytest.raises(LuxelError, match=r"dir\.ply: mesh file is a folder"):
        load_mesh(tmp_path / "dir.ply")
    os.mkfifo(tmp_path / "pipe.gltf")  # opening it would block forever
    with pytest.raises(LuxelError, match="mesh file is not a regular file"):
        load_mesh(tmp_path / "pipe.gltf")
    with pytest.raises(LuxelError, match="NUL byte"):
        load_mesh(tmp_path / "a\x00b.obj")
    # A glTF buffer that is a link loop, and an OBJ library that is a pipe.
    doc = _gltf_triangle()
    doc["buffers"][0]["uri"] = "b.bin"
    os.symlink("b.bin", tmp_path / "b.bin")
    with pytest.raises(LuxelError, match=r"buffers\[0\]: uri 'b.bin' is a symbolic-link"):
        _load_doc(tmp_path, doc)
    os.mkfifo(tmp_path / "p.mtl")
    (tmp_path / "p.obj").write_text("mtllib p.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert len(load_mesh(tmp_path / "p.obj")) == 1  # warned, not blocked


def test_obj_libraries_and_textures_are_read_once(tmp_path, monkeypatch):
    import luxel.io.meshes as meshes

    PILImage.new("RGB", (1, 1), (255, 255, 255)).save(tmp_path / "t.png")
    (tmp_path / "a.mtl").write_text("newmtl a\nmap_Kd t.png\nnewmtl b\nmap_Kd t.png\n")
    faces = "usemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n"
    verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
    (tmp_path / "m.obj").write_text("mtllib a.mtl\n" * 1000 + verts + faces)
    calls = []
    real = meshes.read_image_stored
    monkeypatch.setattr(
        meshes, "read_image_stored", lambda *a, **k: calls.append(a) or real(*a, **k)
    )
    a, b = load_mesh(tmp_path / "m.obj")
    assert len(calls) == 1
    assert a.material.base_color_texels is b.material.base_color_texels
    # Kept as the 8-bit file stores it: uint8 sRGB codes, linear on demand.
    assert a.material.base_color_texels.dtype == np.uint8
    assert a.material.base_color_encoding == "srgb8"
    np.testing.assert_array_equal(a.material.base_color_texture, np.ones((1, 1, 3)))


def test_gltf_base_colour_textures_keep_their_8_bit_codes(tmp_path):
    from luxel.io.images import read_image

    rng = np.random.default_rng(3)
    codes = rng.integers(0, 256, (4, 6, 3), dtype=np.uint8)
    PILImage.fromarray(codes).save(tmp_path / "c.png")
    doc = _gltf_triangle()
    doc["images"] = [{"uri": "c.png"}]
    doc["textures"] = [{"source": 0}]
    doc["materials"] = [
        {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}},
        {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                  "baseColorFactor": [0.5, 1, 1, 1]}},
    ]  # fmt: skip
    prim = doc["meshes"][0]["primitives"][0]
    doc["meshes"][0]["primitives"] = [{**prim, "material": 0}, {**prim, "material": 1}]
    plain, scaled = _load_doc(tmp_path, doc)
    assert plain.material.base_color_encoding == "srgb8"
    np.testing.assert_array_equal(plain.material.base_color_texels, codes)
    linear = read_image(tmp_path / "c.png")
    np.testing.assert_array_equal(plain.material.base_color_texture, linear)
    # A factor makes floats of them, as glTF multiplies it in.
    assert scaled.material.base_color_encoding == "float32"
    np.testing.assert_allclose(scaled.material.base_color_texture,
                               linear * np.float32([0.5, 1, 1]), rtol=1e-6)  # fmt: skip


def test_gltf_singular_node_transform_keeps_normals_finite(tmp_path):
    doc = _gltf_triangle()
    doc["accessors"].append({"componentType": 5126, "count": 3, "type": "VEC3"})
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 2
    doc["nodes"][0]["scale"] = [0, 0, 0]  # legal in glTF: a hidden node
    (m,) = _load_doc(tmp_path, doc)
    assert np.isfinite(m.normals).all()


def test_cofactor_is_determinant_times_inverse_transpose():
    from luxel.io.meshes import _cofactor

    rng = np.random.default_rng(7)
    for _ in range(20):
        m = rng.normal(size=(3, 3))
        np.testing.assert_allclose(_cofactor(m), np.linalg.det(m) * np.linalg.inv(m).T,
                                   atol=1e-12)  # fmt: skip


def test_gltf_texture_copies_are_bounded(tmp_path, monkeypatch):
    import luxel.io.meshes as meshes

    buf = io.BytesIO()
    PILImage.new("RGB", (4, 4), (255, 128, 0)).save(buf, format="PNG")
    doc = _gltf_doc(buf.getvalue())
    # Three materials, each with its own factor, all of the one 4x4 image.
    doc["materials"] = [
        {"pbrMetallicRoughness": {"baseColorFactor": [f, 1, 1, 1], "baseColorTexture":
                                  {"index": 0}}} for f in (0.1, 0.2, 0.3)
    ]  # fmt: skip
    doc["meshes"] = [
        {
            "primitives": [
                {"attributes": {"POSITION": 0}, "indices": 3, "material": i}
                for i in range(3)
            ]
        }
    ]
    doc["nodes"] = [{"mesh": 0}]
    doc["scenes"] = [{"nodes": [0]}]  # fmt: skip
    assert len(_load_doc(tmp_path, doc)) == 3
    monkeypatch.setattr(meshes, "MAX_MESH_TEXELS", 40)  # room for two copies of 16
    with pytest.raises(LuxelError, match="scaled by their factors, hold more than 40"):
        _load_doc(tmp_path, doc)


def test_huge_normals_are_normalised_without_overflow(tmp_path):
    head = _PLY_HEAD.format(fmt="ascii", nv=3, nf=1).replace(
        "property float z\n", "property float z\nproperty double nx\n"
        "property double ny\nproperty double nz\n"
    )  # fmt: skip
    rows = "".join(f"{p} 1e300 1e300 1e300\n" for p in ("0 0 0", "1 0 0", "0 1 0"))
    (tmp_path / "n.ply").write_text(head + rows + "3 0 1 2\n")
    (m,) = load_mesh(tmp_path / "n.ply")
    np.testing.assert_allclose(m.normals, np.full((3, 3), 3**-0.5))


@pytest.mark.parametrize("normal", ["0 0 inf", "nan 0 1", "-inf inf 0"])
def test_non_finite_normals_are_named_without_a_warning(tmp_path, normal):
    # filterwarnings = error: numpy's overflow and invalid-value warnings would raise.
    head = _PLY_HEAD.format(fmt="ascii", nv=3, nf=1).replace(
        "property float z\n", "property float z\nproperty double nx\n"
        "property double ny\nproperty double nz\n"
    )  # fmt: skip
    rows = "".join(f"{p} {normal}\n" for p in ("0 0 0", "1 0 0", "0 1 0"))
    (tmp_path / "n.ply").write_text(head + rows + "3 0 1 2\n")
    with pytest.raises(LuxelError, match="non-finite normal"):
        load_mesh(tmp_path / "n.ply")
