"""``luxel.load`` on hostile files: one LuxelError naming the file, never a traceback."""

from __future__ import annotations

import os

import pytest

import luxel
from luxel.errors import LuxelError


@pytest.mark.parametrize("suffix", [".toml", ".pbrt", ".xml"])
def test_random_bytes_are_one_line(tmp_path, suffix):
    path = tmp_path / f"noise{suffix}"
    path.write_bytes(b"\xff\xfe" + os.urandom(1 << 16))
    with pytest.raises(LuxelError) as e:
        luxel.load(path)
    assert e.value.file is not None and "\n" not in str(e.value)


def test_a_toml_array_nested_100000_deep(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("a = 1\nb = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(LuxelError, match=r"deep.toml: line 2: arrays or tables nested "
                       r"more than 64 deep"):  # fmt: skip
        luxel.load(path)


@pytest.mark.parametrize(
    "text",
    [
        # Brackets inside strings and comments do not nest; tables [[x]] do not either.
        'a = "' + "[" * 200 + "\"\nb = '" + "{" * 200 + "'\n# " + "[" * 200 + "\n",
        'a = """\n' + "[" * 200 + '\n"""\n' + "[[t]]\nx = " + "[" * 60 + "]" * 60 + "\n",
    ],
)
def test_toml_nesting_counts_only_real_brackets(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(LuxelError) as e:
        luxel.load(path)
    assert "nested" not in str(e.value)  # it parsed: what fails is the scene's content


def test_mitsuba_elements_nested_2000_deep(tmp_path):
    path = tmp_path / "deep.xml"
    path.write_text(
        '<scene version="3.0.0"><shape type="sphere">\n'
        + '<bsdf type="twosided">' * 2000
        + '<bsdf type="diffuse"/>'
        + "</bsdf>" * 2000
        + "</shape></scene>"
    )
    with pytest.raises(LuxelError, match=r"deep.xml: line 2: elements nested more than "
                       r"64 deep"):  # fmt: skip
        luxel.load(path)


def test_a_mitsuba_reference_cycle_is_named(tmp_path):
    path = tmp_path / "cycle.xml"
    path.write_text(
        '<scene version="3.0.0">'
        '<bsdf type="twosided" id="a"><ref id="b"/></bsdf>'
        '<bsdf type="twosided" id="b"><ref id="a"/></bsdf>'
        '<shape type="sphere"><ref id="a"/></shape></scene>'
    )
    with pytest.raises(LuxelError, match=r"reference cycle: a -> b -> a"):
        luxel.load(path)


# ---- Confinement and the record of inputs (luxel.io.access) --------------------------

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
PBRT = 'Scale -1 1 1 Camera "perspective"\nWorldBegin\n'
CAMERA = (
    '[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = "diffuse"\n'
)


def _scenes(root, mesh: str) -> dict[str, os.PathLike]:
    """The same one-triangle scene in the three formats, its mesh named ``mesh``."""
    scenes = root / "scenes"
    scenes.mkdir(exist_ok=True)
    toml = scenes / "s.toml"
    toml.write_text(
        CAMERA + f'[[shapes]]\ntype = "mesh"\nfile = "{mesh}"\nmaterial = "m"\n'
    )
    pbrt = scenes / "s.pbrt"
    ply = mesh.replace(".obj", ".ply")
    pbrt.write_text(PBRT + f'Shape "plymesh" "string filename" "{ply}"\n')
    xml = scenes / "s.xml"
    xml.write_text(f'<scene version="3.0.0"><shape type="obj"><string name="filename" '
                   f'value="{mesh}"/></shape></scene>')  # fmt: skip
    return {"toml": toml, "pbrt": pbrt, "xml": xml}


def _meshes(folder) -> None:
    folder.mkdir(exist_ok=True)
    (folder / "tri.obj").write_text(TRI)
    (folder / "tri.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    )


@pytest.mark.parametrize("fmt", ["toml", "pbrt", "xml"])
def test_confine_refuses_files_outside_the_folder(tmp_path, fmt):
    _meshes(tmp_path / "outside")
    _meshes(tmp_path / "scenes")
    outside = _scenes(tmp_path, "../outside/tri.obj")[fmt]
    scene = luxel.load(outside)  # not confined: reads it
    assert str((tmp_path / "outside").resolve()) in " ".join(scene.inputs)
    with pytest.raises(LuxelError) as e:
        luxel.load(outside, confine=tmp_path / "scenes")
    msg = str(e.value)
    assert "outside the folder the load is confined to" in msg and "tri." in msg, msg
    assert msg.startswith(str(outside)), msg  # names the file that asked for it
    inside = _scenes(tmp_path, "tri.obj")[fmt]
    scene = luxel.load(inside, confine=tmp_path / "scenes")
    assert scene.triangle_count() == 1
    assert sorted(os.path.basename(p) for p in scene.inputs) == sorted(
        [inside.name, "tri.ply" if fmt == "pbrt" else "tri.obj"]
    )


def test_confine_follows_symbolic_links(tmp_path):
    _meshes(tmp_path / "outside")
    path = _scenes(tmp_path, "tri.obj")["toml"]
    (tmp_path / "scenes" / "tri.obj").symlink_to(tmp_path / "outside" / "tri.obj")
    with pytest.raises(LuxelError, match="outside the folder"):
        luxel.load(path, confine=tmp_path / "scenes")
    # The scene file itself is a read too.
    with pytest.raises(LuxelError, match="outside the folder"):
        luxel.load(path, confine=tmp_path / "outside")


def test_confine_covers_includes(tmp_path):
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "part.pbrt").write_text('Shape "sphere"\n')
    (tmp_path / "outside" / "part.xml").write_text(
        '<scene version="3.0.0"><shape type="sphere"/></scene>'
    )
    (tmp_path / "scenes").mkdir()
    pbrt = tmp_path / "scenes" / "s.pbrt"
    pbrt.write_text(
        'Scale -1 1 1 Camera "perspective"\nWorldBegin\nInclude "../outside/part.pbrt"\n'
    )
    xml = tmp_path / "scenes" / "s.xml"
    xml.write_text('<scene version="3.0.0"><include filename="../outside/part.xml"/>'
                   "</scene>")  # fmt: skip
    for path, where in ((pbrt, "line 3: Include"), (xml, "line 1")):
        assert luxel.load(path).shapes
        with pytest.raises(LuxelError) as e:
            luxel.load(path, confine=tmp_path / "scenes")
        assert where in str(e.value) and "outside the folder" in str(e.value)


def test_confine_needs_a_folder_and_spares_the_default_scene(tmp_path):
    with pytest.raises(LuxelError, match="no such folder to confine reads to"):
        luxel.load(_scenes(tmp_path, "tri.obj")["toml"], confine=tmp_path / "nowhere")
    assert luxel.load(None, confine=tmp_path).shapes  # luxel's own, not confined


# ---- Found by the fuzzing suite (docs/robustness.md): one line each -------------------

BIG = "1" + "0" * 400
TRIANGLE = ('Shape "trianglemesh" "point3 P" [0 0 0 1 0 0 0 1 0] "integer indices" '
            '[0 1 2] "normal N" [0 0 1 0 0 1 0 0 1]\n')  # fmt: skip


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("s.toml", f"[camera]\neye = [{BIG}, 0, 0]\n", "camera.eye[0]: integer of 401 "
         "digits is outside TOML's 64-bit range"),
        ("s.toml", CAMERA + '[[lights]]\ntype = "envmap"\nfile = "a\\u0000b.png"\n',
         "lights[0].file: a file name with a NUL byte"),
        ("s.pbrt", f"Translate {BIG} 0 0\n", f"line 1: number {BIG[:20]}... (401 "
         "characters) is beyond pbrt-v4's 32-bit floats"),
        ("s.pbrt", "LookAt 0 0 0 0 0 1e39 0 1 0\n", "number 1e39 is beyond"),
        ("s.pbrt", PBRT + 'Shape "sphere" "integer foo" [ 3000000000 ]\n',
         "integers beyond 32 bits"),
        ("s.pbrt", PBRT + "Scale 0 0 0\n" + TRIANGLE,
         'line 4: Shape "trianglemesh": a singular transform'),
        ("s.pbrt", PBRT + "Scale 1e38 1e38 1e38\n" * 12 + 'Shape "sphere"\n',
         "numbers out of floating-point range (overflow"),
        ("s.xml", '<?xml version="1.0" encoding="nope"?><scene version="3.0.0"/>',
         "malformed XML: unknown encoding: nope"),
        ("s.xml", '<scene version="3.0.0"><shape type="sphere"><transform '
         'name="to_world">' + '<scale value="1e300"/>' * 12
         + "</transform></shape></scene>",
         "s.xml: numbers out of floating-point range (overflow"),
    ],
)  # fmt: skip
def test_numbers_names_and_encodings_the_fuzzer_found(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(LuxelError) as e:
        luxel.load(path)
    assert message in str(e.value) and "\n" not in str(e.value), e.value


@pytest.mark.parametrize("fmt", ["toml", "xml"])
def test_a_loop_of_symbolic_links_is_named(tmp_path, fmt):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "tri.obj").symlink_to("tri.obj")  # itself
    path = _scenes(tmp_path, "tri.obj")[fmt]
    with pytest.raises(LuxelError, match="a loop of symbolic links: .*tri.obj"):
        luxel.load(path)


@pytest.mark.parametrize("fmt", ["pbrt", "xml"])
def test_include_fan_out_is_bounded(tmp_path, fmt):
    # Eight files of seven includes each: 7^8 = 5.8 million reads, once a time bomb.
    if fmt == "pbrt":
        leaf, include = 'Shape "sphere"\n', 'Include "f{}.pbrt"\n'
    else:
        leaf = '<scene version="3.0.0"><shape type="sphere"/></scene>'
        include = '<include filename="f{}.xml"/>'
    (tmp_path / f"f8.{fmt}").write_text(leaf)
    for k in range(8):
        body = include.format(k + 1) * 7
        if fmt == "xml":
            body = f'<scene version="3.0.0">{body}</scene>'
        (tmp_path / f"f{k}.{fmt}").write_text(body)
    main = tmp_path / f"s.{fmt}"
    xml = '<scene version="3.0.0"><include filename="f0.xml"/></scene>'
    main.write_text(PBRT + 'Include "f0.pbrt"\n' if fmt == "pbrt" else xml)
    with pytest.raises(LuxelError, match="more than 4096 includes in all"):
        luxel.load(main)


def test_confine_covers_what_a_mesh_file_names(tmp_path):
    # An OBJ inside the folder whose material library, or its texture, lies outside.
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "m.mtl").write_text("newmtl a\nKd 0.5 0.5 0.5\n")
    path = _scenes(tmp_path, "tri.obj")["toml"]
    (tmp_path / "scenes" / "tri.obj").write_text(
        "mtllib ../outside/m.mtl\nusemtl a\n" + TRI
    )
    assert luxel.load(path).triangle_count() == 1
    with pytest.raises(LuxelError) as e:
        luxel.load(path, confine=tmp_path / "scenes")
    assert "tri.obj: line 1: mtllib: reads" in str(e.value), e.value
    assert "outside the folder the load is confined to" in str(e.value)
