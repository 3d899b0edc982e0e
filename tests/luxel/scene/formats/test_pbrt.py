"""pbrt-v4 import: tokenizer, parser, every directive, errors, and the shared scenes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import luxel
from luxel.errors import LuxelError, LuxelWarning
from luxel.lights import ConstantEnvironment, ImageEnvironment, PointLight
from luxel.materials import (
    BlinnPhong,
    Conductor,
    Dielectric,
    Diffuse,
    DiffuseTransmission,
    Mix,
    Plastic,
    ThinDielectric,
)
from luxel.scene.compile import compile_scene
from luxel.scene.formats.pbrt import (
    equal_area_sphere_to_square,
    equal_area_square_to_sphere,
    load_pbrt,
    octahedral_to_equirect,
    parse_pbrt,
)
from luxel.scene.formats.pbrt_tokens import tokenize

HEADER = 'Scale -1 1 1 Camera "perspective" "float fov" [ 45 ]\nWorldBegin\n'
QUAD = (
    'Shape "trianglemesh" "point3 P" [ -1 -1 0  1 -1 0  1 1 0  -1 1 0 ] '
    '"integer indices" [ 0 1 2 0 2 3 ]\n'
)


def write(tmp_path: Path, text: str, name: str = "scene.pbrt") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def load(tmp_path: Path, text: str) -> luxel.Scene:
    return load_pbrt(write(tmp_path, text))


# ---- Tokenizer ---------------------------------------------------------------------


def test_tokens_strings_comments_numbers() -> None:
    text = 'Shape "a b  c" # comment "not a string"\n[ 1 -2 +3. .5 1e3 -1.5E-2 ] true'
    toks = tokenize(text)
    assert [t.kind for t in toks] == [
        "word", "string", "[", *["number"] * 6, "]", "word"
    ]  # fmt: skip
    assert toks[1].value == "a b  c"
    assert [t.value for t in toks[3:9]] == [1.0, -2.0, 3.0, 0.5, 1000.0, -0.015]
    assert [t.line for t in (toks[0], toks[2], toks[-1])] == [1, 2, 2]
    assert toks[3].is_integer_text and not toks[5].is_integer_text


def test_tokens_escapes_and_comment_at_end_of_file() -> None:
    toks = tokenize(r'"a\"b\\c\n" # end')
    assert [t.value for t in toks] == ['a"b\\c\n']


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('Shape\n"trianglemesh', "f.pbrt: line 2: unterminated string"),
        ("Shape 1.5x", "f.pbrt: line 1: unexpected text '1.5x'"),
        ('"a\\q"', "f.pbrt: line 1: unknown escape '\\q' in string"),
    ],
)
def test_tokenizer_errors(text: str, message: str) -> None:
    with pytest.raises(LuxelError) as err:
        tokenize(text, "f.pbrt")
    assert str(err.value) == message


# ---- Parameter lists ---------------------------------------------------------------


def test_every_parameter_type() -> None:
    text = (
        'Shape "x" "float a" [ 1.5 ] "integer b" [ 1 2 ] "bool c" true '
        '"bool d" [ false ] "string e" "s" "rgb f" [ 1 2 3 ] '
        '"spectrum g" [ 400 1 700 2 ] '
        '"spectrum h" "metal-Au-eta" "point2 i" [ 1 2 ] "point3 j" [ 1 2 3 ] '
        '"vector3 k" [ 1 2 3 ] "normal l" [ 0 0 1 ] "normal3 m" [ 0 1 0 ] '
        '"texture n" "tex" "blackbody o" [ 6500 ] "float p" 2'
    )
    (d,) = parse_pbrt(text)
    got = {p.name: (p.type, p.values) for p in d.params}
    assert got == {
        "a": ("float", [1.5]),
        "b": ("integer", [1, 2]),
        "c": ("bool", [True]),
        "d": ("bool", [False]),
        "e": ("string", ["s"]),
        "f": ("rgb", [1.0, 2.0, 3.0]),
        "g": ("spectrum", [400.0, 1.0, 700.0, 2.0]),
        "h": ("spectrum", ["metal-Au-eta"]),
        "i": ("point2", [1.0, 2.0]),
        "j": ("point3", [1.0, 2.0, 3.0]),
        "k": ("vector3", [1.0, 2.0, 3.0]),
        "l": ("normal", [0.0, 0.0, 1.0]),
        "m": ("normal3", [0.0, 1.0, 0.0]),
        "n": ("texture", ["tex"]),
        "o": ("blackbody", [6500.0]),
        "p": ("float", [2.0]),
    }
    assert isinstance(got["b"][1][0], int)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('Integrator "path" "integer maxdepth" [ 1.5 ]',
         'line 1: parameter "integer maxdepth": expected integers, got 1.5'),
        ('Camera "perspective" "float fov" [ "wide" ]',
         'line 1: parameter "float fov": expected numbers, got "wide"'),
        ('Shape "sphere"\n "floot radius" [ 1 ]',
         'line 2: unknown parameter type "floot" in "floot radius"'),
        ('Shape "sphere" "radius" [ 1 ]',
         'line 1: malformed parameter declaration "radius" (expected "type name")'),
        ('WorldBegin\n\nShpe "sphere"', 'line 3: unknown directive "Shpe"'),
        ('Shape "x" "bool b" [ 1 ]',
         'line 1: parameter "bool b": expected true or false, got 1'),
        ('Shape "x" "rgb c" [ 1 2 ]',
         'line 1: parameter "rgb c": expected a multiple of 3 numbers, got 2'),
        ('Translate 1 2', "line 1: Translate expects 3 numbers, got 2"),
        ('Shape "x" "float a" [ 1', "line 1: parameter \"float a\": missing ']'"),
        ("Shape sphere", "line 1: Shape expects a quoted string"),
    ],
)  # fmt: skip
def test_malformed_input_messages(text: str, message: str) -> None:
    with pytest.raises(LuxelError) as err:
        parse_pbrt(text, "s.pbrt")
    assert str(err.value) == f"s.pbrt: {message}"


# Tokens of a small scene, to be re-joined with random separators.
_SCENE_TOKENS = [
    "LookAt", "0", "1", "5", "0", "1", "0", "0", "1", "0",
    "Camera", '"perspective"', '"float fov"', "[", "30", "]",
    "WorldBegin", "AttributeBegin", "Translate", "1", "-2", "3.5",
    "Material", '"diffuse"', '"rgb reflectance"', "[", ".2", "0.3", "4e-1", "]",
    "Shape", '"sphere"', '"float radius"', "2", "AttributeEnd",
]  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.sampled_from([" ", "\n", "\t", '  # a comment [ ] " \n', "\r\n", "\n#\n"]),
        min_size=len(_SCENE_TOKENS) - 1,
        max_size=len(_SCENE_TOKENS) - 1,
    )
)
def test_whitespace_and_comments_do_not_change_the_parse(seps: list[str]) -> None:
    plain = parse_pbrt(" ".join(_SCENE_TOKENS))
    text = _SCENE_TOKENS[0] + "".join(
        s + t for s, t in zip(seps, _SCENE_TOKENS[1:], strict=True)
    )
    spaced = parse_pbrt(text)
    key = [
        (d.name, d.args, [(p.type, p.name, p.values) for p in d.params]) for d in plain
    ]
    assert key == [
        (d.name, d.args, [(p.type, p.name, p.values) for p in d.params]) for d in spaced
    ]


# ---- Camera, film, sampler, filter, integrator -------------------------------------


def test_camera_convention_lookat_scale(tmp_path: Path) -> None:
    # "Scale -1 1 1" before LookAt is the usual pbrt idiom for a right-handed view.
    s = load(
        tmp_path,
        "Scale -1 1 1 LookAt 0 1 6.8  0 1 0  0 1 0\n"
        'Camera "perspective" "float fov" 19.5 "float lensradius" 0.1 '
        '"float focaldistance" 6\nFilm "rgb" "integer xresolution" 64 '
        '"integer yresolution" 32\nWorldBegin\n' + QUAD,
    )
    c = s.camera
    assert np.allclose(c.eye, (0, 1, 6.8))
    forward = np.subtract(c.look_at, c.eye)
    assert np.allclose(forward / np.linalg.norm(forward), (0, 0, -1))
    p = c.params()
    assert np.allclose(p[3:6], (1, 0, 0))  # image right = world +x
    assert (c.fov, c.fov_axis, c.resolution) == (19.5, "smaller", (64, 32))
    assert (c.lens_radius, c.focus_distance) == (0.1, 6.0)


def test_camera_without_handedness_fix_warns_mirrored(tmp_path: Path) -> None:
    with pytest.warns(LuxelWarning, match="mirrored left-right"):
        s = load(
            tmp_path, 'LookAt 0 0 5 0 0 0 0 1 0 Camera "perspective"\nWorldBegin\n' + QUAD
        )
    assert np.allclose(s.camera.eye, (0, 0, 5))


def test_settings(tmp_path: Path) -> None:
    s = load(
        tmp_path,
        'Sampler "stratified" "integer xsamples" 3 "integer ysamples" 5 '
        '"integer seed" 7\nPixelFilter "gaussian" "float xradius" 2 "float sigma" 0.7\n'
        'Integrator "ambientocclusion" "bool cossample" false "float maxdistance" 2\n'
        + HEADER
        + QUAD,
    )
    assert (s.settings.sampler, s.settings.spp, s.settings.seed) == ("stratified", 15, 7)
    assert (s.filter.radius, s.filter.sigma) == (2.0, 0.7)
    assert s.settings.integrator == "ao"
    assert s.settings.integrator_options == {"sampling": "uniform", "max_distance": 2.0}
    s = load(
        tmp_path,
        'Sampler "zsobol" "integer pixelsamples" 8 PixelFilter "triangle"\n'
        'Integrator "simplepath" "integer maxdepth" 3\n' + HEADER + QUAD,
    )
    assert (s.settings.sampler, s.settings.spp) == ("sobol", 8)
    assert type(s.filter).__name__ == "TentFilter" and s.filter.radius == 2.0
    assert (s.settings.integrator, s.settings.integrator_options) == (
        "randomwalk",
        {"max_depth": 4},
    )


def test_unsupported_integrator_names_line(tmp_path: Path) -> None:
    path = write(tmp_path, HEADER.replace("WorldBegin", 'Integrator "bdpt"\nWorldBegin'))
    with pytest.raises(LuxelError) as err:
        load_pbrt(path)
    assert str(err.value) == f'{path}: line 2: Integrator "bdpt": unsupported integrator'


# ---- Transforms and the graphics state ---------------------------------------------


def test_transform_directives(tmp_path: Path) -> None:
    s = load(
        tmp_path,
        HEADER
        + 'AttributeBegin Translate 1 2 3 Scale 2 2 2 Shape "sphere" AttributeEnd\n'
        'TransformBegin Rotate 90 0 0 1 Translate 1 0 0 Shape "sphere" "float radius" .5 '
        "TransformEnd\n"
        'ConcatTransform [ 1 0 0 0 0 1 0 0 0 0 1 0 0 0 5 1 ] CoordinateSystem "here"\n'
        'Identity CoordSysTransform "here" Shape "sphere"\n'
        'Transform [ 1 0 0 0 0 1 0 0 0 0 1 0 4 0 0 1 ] Shape "sphere"\n',
    )
    centers = [s_.sphere_center for s_ in s.shapes]
    radii = [s_.sphere_radius for s_ in s.shapes]
    assert np.allclose(centers, [(1, 2, 3), (0, 1, 0), (0, 0, 5), (4, 0, 0)])
    assert np.allclose(radii, [2, 0.5, 1, 1])


def test_coordsys_camera(tmp_path: Path) -> None:
    s = load(
        tmp_path,
        'Scale -1 1 1 Translate 0 0 -5 Camera "perspective"\nWorldBegin\n'
        'CoordSysTransform "camera" LightSource "point" "rgb I" [1 1 1]\n' + QUAD,
    )
    assert np.allclose(s.lights[0].position, (0, 0, 5))


def test_unbalanced_blocks(tmp_path: Path) -> None:
    path = write(tmp_path, HEADER + "AttributeBegin TransformEnd\n")
    with pytest.raises(LuxelError, match="line 3: TransformEnd: TransformEnd closes the"):
        load_pbrt(path)
    with pytest.raises(LuxelError, match="AttributeEnd without a matching"):
        load(tmp_path, HEADER + "AttributeEnd\n")


def test_reverse_orientation_and_normals(tmp_path: Path) -> None:
    def face_normal(shape) -> np.ndarray:
        t = shape.mesh.triangles()[0]
        return np.cross(t[1] - t[0], t[2] - t[0])

    s = load(
        tmp_path,
        HEADER
        + QUAD
        + "AttributeBegin ReverseOrientation "
        + QUAD
        + "AttributeEnd\n"
        + QUAD.replace("\n", ' "normal N" [0 0 -1 0 0 -1 0 0 -1 0 0 -1]\n')
        + 'ReverseOrientation Shape "sphere"\n',
    )
    assert face_normal(s.shapes[0])[2] > 0
    assert face_normal(s.shapes[1])[2] < 0
    assert face_normal(s.shapes[2])[2] < 0  # faces its vertex normals (pbrt-v4)
    assert s.shapes[3].flip_normals


def test_instances_are_flattened(tmp_path: Path) -> None:
    s = load(
        tmp_path,
        HEADER + 'ObjectBegin "q" Translate 0 0 1 ' + QUAD + "ObjectEnd\n"
        'Translate 10 0 0 ObjectInstance "q"\nTranslate 10 0 0 ObjectInstance "q"\n',
    )
    assert len(s.shapes) == 2
    assert np.allclose(s.shapes[0].mesh.positions.mean(axis=0), (10, 0, 1))
    assert np.allclose(s.shapes[1].mesh.positions.mean(axis=0), (20, 0, 1))


@pytest.mark.parametrize("scale", ["0 0 0", "1 0 1", "1e-300 1e-300 1e-300"])
def test_a_singular_camera_transform_is_one_line(tmp_path: Path, scale: str) -> None:
    with pytest.raises(LuxelError, match=r'line 1: Camera "perspective": the camera '
                       r"transform is singular"):  # fmt: skip
        load(tmp_path, f'Scale {scale} Camera "perspective"\nWorldBegin\n' + QUAD)


def test_include_cycles_are_named(tmp_path: Path) -> None:
    write(tmp_path, 'Include "b.pbrt"\n', "a.pbrt")
    write(tmp_path, QUAD + 'Include "a.pbrt"\n', "b.pbrt")
    with pytest.raises(LuxelError) as e:
        load(tmp_path, HEADER + 'Include "a.pbrt"\n')
    assert str(e.value).endswith("include cycle: a.pbrt -> b.pbrt -> a.pbrt"), e.value
    assert "b.pbrt: line 2: Include" in str(e.value)
    with pytest.raises(LuxelError, match="include cycle: scene.pbrt -> scene.pbrt"):
        load(tmp_path, HEADER + 'Include "scene.pbrt"\n')


def test_an_object_instancing_itself_is_named(tmp_path: Path) -> None:
    # It once copied a list while appending to it: memory grew until the OOM killer.
    with pytest.raises(LuxelError, match=r'line 4: ObjectInstance "q": .*object "q" '
                       r"\(an object instancing itself\)"):  # fmt: skip
        load(tmp_path, HEADER + 'ObjectBegin "q" ' + QUAD + 'ObjectInstance "q"\n'
             "ObjectEnd\n")  # fmt: skip
    with pytest.raises(LuxelError, match='inside the definition of object "b"'):
        load(tmp_path, HEADER + 'ObjectBegin "a" ' + QUAD + 'ObjectEnd\nObjectBegin "b" '
             'ObjectInstance "a"\nObjectEnd\n')  # fmt: skip


def test_instancing_fan_out_is_checked_before_copying(tmp_path: Path) -> None:
    from luxel.util.memory import limited

    lines = "".join('Translate 1 0 0 ObjectInstance "q"\n' for _ in range(1000))
    text = HEADER + 'ObjectBegin "q" ' + QUAD + "ObjectEnd\n" + lines
    assert load(tmp_path, text).triangle_count() == 2000
    # 2000 triangles at ~768 bytes each do not fit in 1 MiB: refused at the instance
    # that crosses the budget, naming it, before its copy is made.
    with limited(1 << 20), pytest.raises(LuxelError) as info:
        load(tmp_path, text)
    msg = str(info.value)
    assert "scene.pbrt: line " in msg and 'ObjectInstance "q"' in msg, msg
    assert "--max-memory limit of 1.0 MiB" in msg, msg
    line = int(msg.split("line ")[1].split(":")[0])
    # 1 MiB holds 1365 triangles: the 683rd instance (on line 4 + 683) crosses it.
    assert line == 4 + (1 << 20) // 768 // 2 + 1, msg


def test_include_relative_to_including_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    write(tmp_path, 'Include "geo/quad.pbrt"\n', "sub/part.pbrt")
    (tmp_path / "sub" / "geo").mkdir()
    write(tmp_path, QUAD, "sub/geo/quad.pbrt")
    s = load(tmp_path, HEADER + 'Import "sub/part.pbrt"\n')
    assert s.triangle_count() == 2
    path = write(tmp_path, HEADER + 'Include "nope.pbrt"\n')
    with pytest.raises(LuxelError) as err:
        load_pbrt(path)
    assert str(err.value) == (
        f'{path}: line 3: Include "nope.pbrt": file not found: {tmp_path / "nope.pbrt"}'
    )


@pytest.mark.parametrize(
    "secret",
    [
        "root:x:0:0:SECRET-LINE:/root:/bin/bash\n",  # /etc/passwd's shape
        "AWS_SECRET=SECRET-LINE\n",  # a .env file
        '"SECRET-LINE" 1 2 3\n',  # text that tokenizes, then fails as a directive
    ],
)
def test_an_included_file_that_is_not_a_scene_is_not_quoted(tmp_path, secret):
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / ".env").write_text(secret)
    path = write(tmp_path, HEADER + 'Include "outside/.env"\n')
    with pytest.raises(LuxelError) as err:
        load_pbrt(path)
    problem = err.value.problem  # the paths around it are the test's own
    assert "SECRET" not in problem and "root" not in problem
    assert "not pbrt-v4 syntax" in problem
    assert err.value.element == f"included from {path}, line 3"
    # A .pbrt file's own syntax errors still quote it (it is a scene file).
    bad = write(tmp_path, "Shapee\n", "bad.pbrt")
    with pytest.raises(LuxelError, match="Shapee"):
        load_pbrt(write(tmp_path, HEADER + f'Include "{bad.name}"\n', "main.pbrt"))


def test_missing_scene_file(tmp_path: Path) -> None:
    with pytest.raises(LuxelError, match="file not found"):
        load_pbrt(tmp_path / "none.pbrt")


def test_ignored_directives_warn(tmp_path: Path) -> None:
    with pytest.warns(LuxelWarning) as record:
        load(
            tmp_path,
            'Option "bool disablepixeljitter" true ColorSpace "aces2065-1"\n'
            + HEADER
            + 'Attribute "shape" "float radius" 2\n'
            + QUAD,
        )
    text = " | ".join(str(w.message) for w in record)
    assert 'Option "bool disablepixeljitter" is ignored' in text
    assert "colour space ignored" in text and "Attribute are ignored" in text


# ---- Shapes -------------------------------------------------------------------------


def test_shapes(tmp_path: Path) -> None:
    ply = tmp_path / "tri.ply"
    ply.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    )
    with pytest.warns(LuxelWarning) as record:
        s = load(
            tmp_path,
            HEADER + 'Shape "plymesh" "string filename" "tri.ply" "float alpha" 0.5\n'
            'Shape "disk" "float radius" 2 "float height" 1\n'
            'Shape "bilinearmesh" "point3 P" [0 0 0 1 0 0 0 1 0 1 1 0] '
            '"integer indices" [0 1 2 3]\n'
            'Shape "sphere" "float zmax" 0.5\n'
            'Shape "trianglemesh" "point3 P" [0 0 0 1 0 0 0 1 0] '
            '"point2 uv" [0 0 1 0 0 1]\n',
        )
    text = " | ".join(str(w.message) for w in record)
    assert '"alpha" (cut-out) is not supported' in text
    assert "two triangles each" in text and "full sphere" in text
    ply_s, disk_s, bil, sph, tri = s.shapes
    assert ply_s.mesh.triangle_count == 1
    assert np.isclose(disk_s.mesh.surface_area(), 4 * math.pi, rtol=1e-3)
    assert np.allclose(disk_s.mesh.positions[:, 2], 1)
    assert bil.mesh.triangle_count == 2 and np.isclose(bil.mesh.surface_area(), 1.0)
    n = np.cross(
        *(bil.mesh.triangles()[:, 1:] - bil.mesh.triangles()[:, :1]).swapaxes(0, 1)
    )
    assert np.all(n[:, 2] > 0)  # dpdu x dpdv = +z
    assert sph.sphere_radius == 1.0
    assert np.allclose(tri.mesh.uvs, [[0, 0], [1, 0], [0, 1]])


def test_unsupported_shape(tmp_path: Path) -> None:
    path = write(tmp_path, HEADER + 'Shape "curve"\n')
    with pytest.raises(LuxelError) as err:
        load_pbrt(path)
    assert str(err.value) == f'{path}: line 3: Shape "curve": unsupported shape type'


def test_missing_ply(tmp_path: Path) -> None:
    path = write(tmp_path, HEADER + 'Shape "plymesh" "string filename" "x.ply"\n')
    with pytest.raises(LuxelError, match='line 3: Shape "plymesh": file not found'):
        load_pbrt(path)


# ---- Materials and textures --------------------------------------------------------


def _materials(tmp_path: Path, body: str) -> list:
    s = load(tmp_path, HEADER + body)
    return [s.materials[sh.material] for sh in s.shapes]


def test_materials(tmp_path: Path) -> None:
    with pytest.warns(LuxelWarning) as record:
        m = _materials(
            tmp_path,
            'Material "diffuse" "rgb reflectance" [.1 .2 .3]\n'
            + QUAD
            + 'Material "conductor" "spectrum eta" "metal-Au-eta" "spectrum k" '
            '"metal-Au-k" "float roughness" 0.04\n'
            + QUAD
            + 'Material "conductor" "rgb eta" [.2 .9 1.1] "rgb k" [3.9 2.4 2.1] '
            '"float uroughness" 0.01 "float vroughness" 0.09 '
            '"bool remaproughness" false\n'
            + QUAD
            + 'Material "dielectric" "float eta" 1.33\n'
            + QUAD
            + 'Material "dielectric" "spectrum eta" "glass-BK7" "float roughness" 0.1\n'
            + QUAD
            + 'Material "coateddiffuse" "rgb reflectance" [.5 .5 .5] '
            '"float roughness" 0.01\n'
            + QUAD
            + 'MakeNamedMaterial "n" "string type" "diffuse"\nNamedMaterial "n"\n'
            + QUAD
            + 'Material "coateddiffuse" "rgb reflectance" [.4 .3 .2] "float eta" 1.6\n'
            + QUAD,
        )
    assert m[0].material == Diffuse(reflectance=(0.1, 0.2, 0.3))
    assert m[1].material.material == "Au"
    assert math.isclose(m[1].material.alpha_x, 0.2)  # sqrt(0.04), RoughnessToAlpha
    assert (m[2].material.alpha_x, m[2].material.alpha_y) == (0.01, 0.09)
    assert m[2].material.eta == (0.2, 0.9, 1.1)
    assert m[3].material == Dielectric(int_ior=1.33)
    assert math.isclose(m[4].material.int_ior, 1.5168)
    # Rough: GGX with pbrt-v4's RoughnessToAlpha (sqrt) on both axes.
    rough = m[4].material
    assert math.isclose(rough.alpha_x, math.sqrt(0.1)) and not rough.smooth
    assert rough.distribution == "ggx"
    assert isinstance(m[5].material, BlinnPhong)
    assert math.isclose(m[5].material.specular[0], 0.04)
    assert m[6].material == Diffuse()
    # A smooth coat (pbrt-v4's default roughness 0) is the nonlinear plastic.
    assert m[7].material == Plastic(diffuse_reflectance=(0.4, 0.3, 0.2), int_ior=1.6,
                                    nonlinear=True)  # fmt: skip
    text = " | ".join(str(w.message) for w in record)
    assert 'Conductor(material="Au")' in text
    assert "smooth dielectric" not in text
    assert "coateddiffuse approximated by blinn_phong" in text
    assert "coateddiffuse with a smooth coat rendered as plastic" in text
    assert isinstance(m[1].material, Conductor)


def test_thin_and_diffuse_transmission_and_conductor_reflectance(tmp_path: Path) -> None:
    m = _materials(
        tmp_path,
        'Material "thindielectric" "float eta" 1.33\n'
        + QUAD
        + 'Material "diffusetransmission" "rgb reflectance" [.2 .3 .4] '
        '"rgb transmittance" [.5 .5 .5] "float scale" 1.5\n'
        + QUAD
        + 'Material "diffusetransmission"\n'
        + QUAD
        + 'Material "conductor" "rgb reflectance" [.9 .5 .2] "float roughness" 0.01\n'
        + QUAD,
    )
    assert m[0].material == ThinDielectric(int_ior=1.33, ext_ior=1.0)
    dt = m[1].material
    assert isinstance(dt, DiffuseTransmission)
    np.testing.assert_allclose(dt.reflectance, (0.3, 0.45, 0.6))
    np.testing.assert_allclose(dt.transmittance, (0.75, 0.75, 0.75))
    assert m[2].material == DiffuseTransmission()  # pbrt-v4's defaults 0.25, 0.25
    # The artist-friendly conductor: eta 1, k = 2 sqrt(r) / sqrt(1 - r), so that the
    # Fresnel reflectance at normal incidence is r.
    c = m[3].material
    assert c.eta == (1.0, 1.0, 1.0) and math.isclose(c.alpha_x, 0.1)
    for r, k in zip((0.9, 0.5, 0.2), c.k, strict=True):
        assert math.isclose(((1 - 1) ** 2 + k * k) / ((1 + 1) ** 2 + k * k), r)


def test_mix_material(tmp_path: Path) -> None:
    s = load(
        tmp_path,
        HEADER
        + 'MakeNamedMaterial "red" "string type" "diffuse" "rgb reflectance" [.8 0 0]\n'
        'MakeNamedMaterial "blue" "string type" "diffuse" "rgb reflectance" [0 0 .8]\n'
        'MakeNamedMaterial "both" "string type" "mix" "string materials" ["red" "blue"] '
        '"float amount" 0.25\nNamedMaterial "both"\n' + QUAD,
    )
    m = s.materials[s.shapes[0].material].material
    assert isinstance(m, Mix) and m.materials == ("red", "blue") and m.amount == 0.25
    # The two it chooses from are kept although no shape names them.
    assert {"red", "blue"} <= set(s.materials)
    with pytest.raises(LuxelError, match='mix names unknown material "nope"'):
        load(tmp_path, HEADER + 'MakeNamedMaterial "red" "string type" "diffuse"\n'
             'Material "mix" "string materials" ["red" "nope"]\n' + QUAD)  # fmt: skip


def test_normalmap_on_a_material(tmp_path: Path) -> None:
    from PIL import Image

    # A normal map tilted toward +u everywhere, stored as pbrt-v4 reads it: linear
    # codes, n = 2 rgb - 1; and a flat one.
    tilted = np.array([0.6, 0.0, 0.8])
    for name, n in (("tilt.png", tilted), ("flat.png", np.array([0.0, 0.0, 1.0]))):
        codes = np.round((n + 1.0) / 2.0 * 255.0).astype(np.uint8)
        Image.fromarray(np.tile(codes, (4, 4, 1))).save(tmp_path / name)
    uv = '"point2 uv" [ 0 0  1 0  1 1  0 1 ] '
    quad = QUAD.replace('"integer indices"', uv + '"integer indices"')
    images = {}
    for name in ("tilt.png", "flat.png", None):
        nm = f'"string normalmap" "{name}"' if name else ""
        s = load(tmp_path, HEADER + f'Material "diffuse" {nm}\n' + quad)
        bump = s.materials[s.shapes[0].material].bump
        if name == "tilt.png":
            np.testing.assert_allclose(bump.texels[0, 0], tilted, atol=2 / 255)
        images[name] = luxel.render(s, spp=1, resolution=(4, 4), integrator="normal")
    # The flat map shades as no map (to its 8-bit codes: 128 is 0.0039, not 0); the
    # tilted one turns the normals.
    flat, none, tilt = (images[k].pixels for k in ("flat.png", None, "tilt.png"))
    np.testing.assert_allclose(flat, none, atol=5e-3)
    assert np.abs(tilt - none).max() > 0.1
    with pytest.warns(LuxelWarning, match="normal map not found"):
        load(tmp_path, HEADER + 'Material "diffuse" "string normalmap" "no.png"\n' + QUAD)


def test_interface_and_unknown_material(tmp_path: Path) -> None:
    with pytest.warns(LuxelWarning, match="interface material"):
        s = load(
            tmp_path,
            HEADER + 'Material "interface"\n' + QUAD + 'Material "diffuse"\n' + QUAD,
        )
    assert len(s.shapes) == 1
    path = write(tmp_path, HEADER + 'Material "hair"\n')
    with pytest.raises(LuxelError) as err:
        load_pbrt(path)
    assert (
        str(err.value)
        == f'{path}: line 3: Material "hair": unsupported material type "hair"'
    )


def test_textures(tmp_path: Path) -> None:
    img = np.zeros((4, 4, 3), np.uint8)
    img[..., 0] = 255
    from PIL import Image

    Image.fromarray(img).save(tmp_path / "red.png")
    with pytest.warns(LuxelWarning, match="replaced by a constant reflectance 0.5"):
        m = _materials(
            tmp_path,
            'Texture "t" "spectrum" "imagemap" "string filename" "red.png" '
            '"string filter" "trilinear"\n'
            'Texture "half" "spectrum" "scale" "texture tex" "t" "float scale" 0.5\n'
            'Texture "c" "spectrum" "constant" "rgb value" [.1 .2 .3]\n'
            'Texture "gone" "spectrum" "imagemap" "string filename" "gone.tga"\n'
            'Texture "lin" "spectrum" "imagemap" "string filename" "red.png" '
            '"string encoding" "linear"\n'
            'Material "diffuse" "texture reflectance" "t"\n'
            + QUAD
            + 'Material "diffuse" "texture reflectance" "half"\n'
            + QUAD
            + 'Material "diffuse" "texture reflectance" "c"\n'
            + QUAD
            + 'Material "diffuse" "texture reflectance" "gone"\n'
            + QUAD
            + 'Material "diffuse" "texture reflectance" "lin"\n'
            + QUAD,
        )
    assert np.allclose(m[0].base_texture.linear()[..., 0], 1.0)
    assert np.allclose(m[1].base_texture.linear()[..., 0], 0.5)
    assert m[2].base_texture is None and m[2].material.reflectance == (0.1, 0.2, 0.3)
    assert m[3].base_texture is None and m[3].material.reflectance == (0.5, 0.5, 0.5)
    assert np.allclose(m[4].base_texture.linear()[..., 0], 1.0)
    # The file's 8-bit codes are kept; a scaled texture is float.
    encodings = [m[k].base_texture.encoding for k in (0, 1, 4)]
    assert encodings == ["srgb8", "float32", "linear8"]


def test_imagemap_uv_mapping(tmp_path: Path) -> None:
    from PIL import Image

    Image.fromarray(np.full((2, 2, 3), 255, np.uint8)).save(tmp_path / "white.png")
    (entry,) = _materials(
        tmp_path,
        'Texture "t" "spectrum" "imagemap" "string filename" "white.png" '
        '"float uscale" 4 "float vscale" 2 "float udelta" 0.5 "float vdelta" -0.25\n'
        'Material "diffuse" "texture reflectance" "t"\n' + QUAD,
    )
    assert entry.base_texture.uv_scale == (4.0, 2.0)
    assert entry.base_texture.uv_offset == (0.5, -0.25)


def test_checkerboard(tmp_path: Path) -> None:
    pytest.importorskip("luxel.textures.procedural")
    (entry,) = _materials(
        tmp_path,
        'Texture "k" "spectrum" "checkerboard" "float uscale" 4 "float vscale" 2 '
        '"rgb tex1" [1 1 1] "rgb tex2" [0 0 0]\n'
        'Material "diffuse" "texture reflectance" "k"\n' + QUAD,
    )
    from luxel.textures import texture_lookup
    from luxel.textures.image import build_texture_table

    tables = build_texture_table([entry.base_texture])
    assert texture_lookup(*tables, 0, 0.1, 0.1)[0] == 1.0  # cell (0, 0): tex1
    assert texture_lookup(*tables, 0, 0.35, 0.1)[0] == 0.0


def test_unknown_texture_reference(tmp_path: Path) -> None:
    with pytest.raises(LuxelError, match='unknown texture "nope"'):
        load(
            tmp_path, HEADER + 'Material "diffuse" "texture reflectance" "nope"\n' + QUAD
        )


# ---- Lights ------------------------------------------------------------------------


def test_lights(tmp_path: Path) -> None:
    s = load(
        tmp_path,
        HEADER + 'AttributeBegin Translate 0 2 0 LightSource "point" "rgb I" [1 2 3] '
        '"point3 from" [1 0 0] "float scale" 2 AttributeEnd\n'
        'LightSource "infinite" "rgb L" [.5 .5 .5]\n'
        'AttributeBegin AreaLightSource "diffuse" "rgb L" [4 5 6] "bool twosided" true '
        '"float scale" 3\n' + QUAD + "AttributeEnd\n" + QUAD,
    )
    point, env = s.lights
    assert isinstance(point, PointLight) and np.allclose(point.position, (1, 2, 0))
    assert point.intensity == (1, 2, 3) and point.scale == 2
    assert isinstance(env, ConstantEnvironment) and env.radiance == (0.5, 0.5, 0.5)
    lamp, plain = s.shapes
    assert (lamp.emission, lamp.emission_scale, lamp.twosided) == ((4, 5, 6), 3, True)
    assert plain.emission is None


def test_distant_and_spot(tmp_path: Path) -> None:
    lights = pytest.importorskip("luxel.lights")
    if not hasattr(lights, "SpotLight") or not hasattr(lights, "DirectionalLight"):
        pytest.skip("SpotLight / DirectionalLight not available yet")
    s = load(
        tmp_path,
        HEADER + 'LightSource "distant" "point3 from" [0 10 0] "point3 to" [0 0 0] '
        '"rgb L" [1 1 1]\n'
        'LightSource "spot" "point3 from" [0 5 0] "point3 to" [0 0 0] '
        '"float coneangle" 20 "float conedelta" 5\n' + QUAD,
    )
    distant, spot = s.lights
    assert np.allclose(distant.direction, (0, -1, 0))
    assert np.allclose(spot.direction, (0, -1, 0)) and np.allclose(
        spot.position, (0, 5, 0)
    )
    assert (spot.cone_angle, spot.falloff_start) == (20, 15)


def test_equal_area_mapping_round_trip() -> None:
    rng = np.random.default_rng(1)
    uv = rng.random((1000, 2))
    d = equal_area_square_to_sphere(uv)
    assert np.allclose(np.linalg.norm(d, axis=1), 1)
    assert np.allclose(equal_area_sphere_to_square(d), uv, atol=1e-9)
    # Equal area: uniform squares give uniform directions (mean ~ 0, E[z^2] = 1/3).
    d = equal_area_square_to_sphere(rng.random((200000, 2)))
    assert np.allclose(d.mean(axis=0), 0, atol=0.01)
    assert np.allclose((d**2).mean(axis=0), 1 / 3, atol=0.01)


def test_octahedral_envmap(tmp_path: Path) -> None:
    # pbrt's map: +z half bright (u + v ... inside the central diamond), -z half dark.
    n = 64
    uv = (np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2) + 0.5) / n
    z = equal_area_square_to_sphere(uv)[:, 2].reshape(n, n)
    img = np.repeat(np.where(z > 0, 1.0, 0.0)[..., None], 3, axis=2).astype(np.float32)
    eq = octahedral_to_equirect(img)
    # luxel's map frame: the image centre looks toward +z, the left edge toward -z.
    assert eq[n // 2, n][0] == 1.0 and eq[n // 2, 0][0] == 0.0
    from luxel.io.images import write_image

    write_image(tmp_path / "sky.exr", img)
    s = load(
        tmp_path, HEADER + 'LightSource "infinite" "string filename" "sky.exr"\n' + QUAD
    )
    assert isinstance(s.lights[0], ImageEnvironment)
    assert s.lights[0].image.shape == (n, 2 * n, 3)
    write_image(tmp_path / "wide.exr", np.zeros((4, 8, 3), np.float32))
    with pytest.raises(LuxelError, match="square equal-area octahedral"):
        load(tmp_path, HEADER + 'LightSource "infinite" "string filename" "wide.exr"\n')


# ---- The shared scenes -------------------------------------------------------------


def test_cornell_camera_matches_readme(assets: Path) -> None:
    s = load_pbrt(assets / "cornell-box-bitterli" / "scene-v4.pbrt")
    c = s.camera
    assert np.allclose(c.eye, (0, 1, 6.8))
    p = c.params()
    assert np.allclose(p[9:12], (0, 0, -1))  # forward
    assert np.allclose(p[3:6], (1, 0, 0))  # world +x on the image right
    assert np.allclose(p[6:9], (0, 1, 0))
    assert (c.fov, c.resolution) == (19.5, (1024, 1024))
    assert s.settings.integrator_options == {"max_depth": 66}
    assert (s.settings.sampler, s.settings.spp) == ("sobol", 64)


def test_cornell_equivalent_to_default_scene(assets: Path) -> None:
    pbrt = load_pbrt(assets / "cornell-box-bitterli" / "scene-v4.pbrt")
    native = luxel.load()
    assert pbrt.triangle_count() == native.triangle_count() == 36
    for s in (pbrt, native):
        compile_scene(s)

    def lights(scene):
        return sorted(
            (round(x.mesh.surface_area(), 4), x.emission)
            for x in scene.shapes
            if x.is_emitter
        )

    assert lights(pbrt) == lights(native) == [(0.1786, (17.0, 12.0, 4.0))]
    # Same seed and sampler: the two scenes must give the same estimate, up to the
    # last bits of the vertex data (pbrt prints 6 digits).
    a = luxel.render(pbrt, spp=64, resolution=(64, 64), seed=3, sampler="independent")
    b = luxel.render(native, spp=64, resolution=(64, 64), seed=3, max_depth=66)
    ma = a.pixels.reshape(-1, 3).mean(axis=0)
    mb = b.pixels.reshape(-1, 3).mean(axis=0)
    assert np.allclose(ma, mb, rtol=0.02), (ma, mb)


@pytest.mark.parametrize("name", ["cornell-box-bitterli", "veach-mis", "veach-ajar"])
def test_shared_scenes_render(assets: Path, name: str) -> None:
    path = assets / name / "scene-v4.pbrt"
    if name == "veach-ajar":
        with pytest.warns(LuxelWarning, match="constant reflectance 0.5"):
            scene = luxel.load(path)
    else:
        scene = luxel.load(path)
    image = luxel.render(scene, spp=2, resolution=(32, 18))
    px = image.pixels
    assert px.shape == (18, 32, 3)
    assert np.all(np.isfinite(px)) and px.mean() > 0.0


def test_spectrum_and_blackbody_parameters(tmp_path: Path) -> None:
    pytest.importorskip("luxel.util.spectrum")
    from luxel.util.spectrum import blackbody_rgb

    with pytest.warns(
        LuxelWarning, match='spectrum "reflectance" converted to linear sRGB'
    ):
        s = load(
            tmp_path,
            HEADER + 'Material "diffuse" "spectrum reflectance" [300 .5 800 .5]\n'
            'AttributeBegin AreaLightSource "diffuse" "blackbody L" 5000\n'
            + QUAD
            + "AttributeEnd\n",
        )
    (shape,) = s.shapes
    assert np.allclose(shape.emission, blackbody_rgb(5000.0))
    refl = s.materials[shape.material].material.reflectance
    assert np.allclose(refl, 0.5, atol=0.02)  # a flat spectrum stays grey


def test_film_filename_becomes_the_default_output(tmp_path, monkeypatch):
    from luxel.cli import main

    scene = tmp_path / "s.pbrt"
    scene.write_text(
        "Scale -1 1 1\nLookAt 0 0 5  0 0 0  0 1 0\n"
        'Camera "perspective" "float fov" [ 30 ]\n'
        'Film "rgb" "integer xresolution" [ 8 ] "integer yresolution" [ 6 ] '
        '"string filename" [ "picture.exr" ]\n'
        'WorldBegin\nAttributeBegin\nAreaLightSource "diffuse" "rgb L" [ 1 1 1 ]\n'
        'Shape "sphere" "float radius" [ 1 ]\nAttributeEnd\n'
    )
    assert load_pbrt(scene).settings.output == "picture.exr"
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(scene), "--spp", "1", "-q"]) == 0
    assert (tmp_path / "picture.exr").exists()
