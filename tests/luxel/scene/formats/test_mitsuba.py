"""Mitsuba 3 XML import: every tag and plugin, against independent answers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError, LuxelWarning
from luxel.film.filters import BoxFilter, GaussianFilter, TentFilter
from luxel.lights import ConstantEnvironment, ImageEnvironment, PointLight
from luxel.materials import (
    BlinnPhong,
    Conductor,
    Dielectric,
    Diffuse,
    Mirror,
    Mix,
    Plastic,
    ThinDielectric,
)
from luxel.scene.formats.mitsuba import load_mitsuba
from luxel.scene.formats.mitsuba_data import MITSUBA_CONDUCTORS
from luxel.util import transform as tf

SHAPE = '<shape type="rectangle"><bsdf type="diffuse"/></shape>'


def write(tmp_path: Path, body: str, name: str = "scene.xml", version="3.0.0") -> Path:
    path = tmp_path / name
    path.write_text(f'<scene version="{version}">\n{body}\n</scene>\n')
    return path


def load(tmp_path: Path, body: str, **kw) -> luxel.Scene:
    return load_mitsuba(write(tmp_path, body), **kw)


def fails(tmp_path: Path, body: str, *needles: str, **kw) -> str:
    with pytest.raises(LuxelError) as info:
        load(tmp_path, body, **kw)
    msg = str(info.value)
    for needle in needles:
        assert needle in msg, msg
    return msg


# ---- Structure: defaults, defines, refs, includes --------------------------------------


def test_defaults_and_defines(tmp_path):
    body = (
        '<default name="spp" value="8"/><default name="res" value="32"/>'
        '<sensor type="perspective"><float name="fov" value="40"/>'
        '<sampler type="independent"><integer name="sample_count" value="$spp"/>'
        '</sampler><film type="hdrfilm"><integer name="width" value="$res"/>'
        '<integer name="height" value="$res"/></film></sensor>' + SHAPE
    )
    s = load(tmp_path, body)
    assert s.settings.spp == 8 and s.resolution == (32, 32)
    s = load(tmp_path, body, defines={"spp": "3"})
    assert s.settings.spp == 3 and s.resolution == (32, 32)


def test_unknown_define_lists_defaults(tmp_path):
    body = '<default name="spp" value="8"/>' + SHAPE
    fails(tmp_path, body, "unknown parameter 'sp'", "spp=8", defines={"sp": "1"})


def test_undefined_dollar_parameter(tmp_path):
    body = (
        '<sensor type="perspective"><sampler type="independent">'
        '<integer name="sample_count" value="$nope"/></sampler></sensor>' + SHAPE
    )
    fails(tmp_path, body, "$nope", "line 2")


def test_ref_to_top_level_and_nested_ids(tmp_path):
    body = (
        '<bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.5 0 0"/></bsdf>'
        '<shape type="rectangle" id="a"><ref id="red"/></shape>'
        '<shape type="cube" id="b"><bsdf type="diffuse" id="blue">'
        '<rgb name="reflectance" value="0, 0, 0.5"/></bsdf></shape>'
        '<shape type="cube" id="c"><ref id="blue"/></shape>'
    )
    s = load(tmp_path, body)
    assert [sh.material for sh in s.shapes] == ["red", "blue", "blue"]
    assert s.materials["red"].material == Diffuse(reflectance=(0.5, 0.0, 0.0))
    assert s.materials["blue"].material == Diffuse(reflectance=(0.0, 0.0, 0.5))
    fails(tmp_path, '<shape type="cube"><ref id="nah"/></shape>', "'nah'", "no such id")


def test_include(tmp_path):
    write(tmp_path, '<bsdf type="diffuse" id="m"/>' + SHAPE, name="inc.xml")
    s = load(
        tmp_path, '<include filename="inc.xml"/><shape type="cube"><ref id="m"/></shape>'
    )
    assert len(s.shapes) == 2 and s.shapes[1].material == "m"
    fails(tmp_path, '<include filename="missing.xml"/>', "file not found", "line 2")


def test_path_elements_add_search_folders(tmp_path):
    # Published test scenes reach shared meshes with <path value="../../common"/>.
    (tmp_path / "common").mkdir()
    (tmp_path / "common" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "common" / "inc.xml").write_text(
        '<scene version="3.0.0"><bsdf type="conductor" id="m"/></scene>'
    )
    scene_dir = tmp_path / "tests" / "a"
    scene_dir.mkdir(parents=True)
    obj = (
        '<shape type="obj"><string name="filename" value="tri.obj"/><ref id="m"/></shape>'
    )
    s = load_mitsuba(write(scene_dir, '<path value="../../common"/>'
                           '<include filename="inc.xml"/>' + obj))  # fmt: skip
    assert s.shapes[0].mesh.triangle_count == 1
    assert isinstance(s.materials["m"].material, Mirror)  # a default conductor
    # The scene's own folder comes after the <path> folders; without one, not found.
    (scene_dir / "tri.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"
    )
    s = load_mitsuba(write(scene_dir, '<path value="../../common"/>'
                           '<include filename="inc.xml"/>' + obj))  # fmt: skip
    assert s.shapes[0].mesh.triangle_count == 1
    fails(scene_dir, '<include filename="inc.xml"/>', "file not found", "inc.xml")
    fails(scene_dir, '<path value="../nowhere"/>', "<path> folder not found", "line 2")
    fails(scene_dir, "<path/>", "<path> needs a value")


def test_include_cycles_are_named(tmp_path):
    write(tmp_path, '<include filename="b.xml"/>', name="a.xml")
    write(tmp_path, '<include filename="a.xml"/>', name="b.xml")
    fails(tmp_path, '<include filename="a.xml"/>',
          "include cycle: a.xml -> b.xml -> a.xml")  # fmt: skip
    fails(
        tmp_path,
        '<include filename="scene.xml"/>',
        "include cycle: scene.xml -> scene.xml",
    )


def test_version_and_root(tmp_path):
    with pytest.raises(LuxelError, match="version '0.6.0' is not supported"):
        load_mitsuba(write(tmp_path, SHAPE, version="0.6.0"))
    bad = tmp_path / "bad.xml"
    bad.write_text("<scene version='3.0.0'><shape type='cube'></scene>")
    with pytest.raises(LuxelError, match="malformed XML"):
        load_mitsuba(bad)
    with pytest.raises(LuxelError, match="file not found"):
        load_mitsuba(tmp_path / "none.xml")


# ---- Properties and transforms ----------------------------------------------------


def test_transform_composition_order_against_numpy(tmp_path):
    body = (
        '<shape type="rectangle"><transform name="to_world">'
        '<scale value="2"/><rotate y="1" angle="90"/><translate x="1" y="2" z="3"/>'
        '<scale x="1" y="3" z="1"/><rotate value="1 1 0" angle="30"/>'
        "</transform></shape>"
    )
    s = load(tmp_path, body)
    m = (
        tf.rotate(30, [1, 1, 0])
        @ tf.scale([1, 3, 1])
        @ tf.translate([1, 2, 3])
        @ tf.rotate(90, [0, 1, 0])
        @ tf.scale(2)
    )
    p = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    np.testing.assert_allclose(s.shapes[0].mesh.positions, tf.transform_points(m, p))


def test_matrix_is_row_major_and_lookat(tmp_path):
    body = (
        '<sensor type="perspective"><float name="fov" value="30"/>'
        '<transform name="to_world"><lookat origin="1, 2, 3" target="1 2 0" up="0 1 0"/>'
        '</transform></sensor><shape type="rectangle"><transform name="to_world">'
        '<matrix value="1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1"/></transform></shape>'
    )
    s = load(tmp_path, body)
    np.testing.assert_allclose(s.shapes[0].mesh.positions.mean(0), [5, 6, 7])
    cam = s.camera
    np.testing.assert_allclose(cam.eye, [1, 2, 3])
    np.testing.assert_allclose(np.subtract(cam.look_at, cam.eye), [0, 0, -1], atol=1e-12)
    assert cam.fov == 30 and cam.fov_axis == "x"


def test_rgb_forms_and_bad_values(tmp_path):
    for text, rgb in (
        ("0.1, 0.2, 0.3", (0.1, 0.2, 0.3)),
        ("0.1 0.2 0.3", (0.1, 0.2, 0.3)),
    ):
        s = load(
            tmp_path,
            f'<bsdf type="diffuse" id="m"><rgb name="reflectance" '
            f'value="{text}"/></bsdf>' + SHAPE,
        )
        assert s.materials["m"].material.reflectance == rgb
    s = load(
        tmp_path,
        '<shape type="cube"><bsdf type="diffuse">'
        '<spectrum name="reflectance" value="0.25"/></bsdf></shape>',
    )
    assert (
        s.materials["cube" if False else next(iter(s.materials))].material.reflectance
        == (0.25,) * 3
    )
    fails(
        tmp_path,
        '<shape type="cube"><bsdf type="diffuse">'
        '<rgb name="reflectance" value="0.1 x"/></bsdf></shape>',
        "expected numbers",
    )
    fails(
        tmp_path,
        '<shape type="cube"><float name="radius" value="1 2"/></shape>',
        "expected one number",
    )
    fails(
        tmp_path,
        '<shape type="cube"><boolean name="flip_normals" value="yes"/></shape>',
        "true or false",
    )
    fails(
        tmp_path,
        '<shape type="cube"><integer name="x" value="1.5"/></shape>',
        "expected an integer",
    )


def test_spectrum_pairs_warn(tmp_path):
    pytest.importorskip("luxel.util.spectrum")
    body = (
        '<shape type="cube"><bsdf type="diffuse"><spectrum name="reflectance" '
        'value="400:0.5, 500:0.5, 600:0.5, 700:0.5"/></bsdf></shape>'
    )
    with pytest.warns(LuxelWarning, match="spectrum converted to RGB"):
        s = load(tmp_path, body)
    rgb = next(iter(s.materials.values())).material.reflectance
    np.testing.assert_allclose(rgb, 0.5, atol=0.05)  # a flat spectrum stays grey


def test_unknown_parameter_message(tmp_path):
    body = (
        '<bsdf type="twosided" id="LeftWallBSDF"><bsdf type="diffuse" id="inner">'
        '<rgb name="reflectanse" value="1 0 0"/></bsdf></bsdf>' + SHAPE
    )
    msg = fails(
        tmp_path,
        body,
        "scene.xml: line 2: bsdf 'inner' (diffuse): unknown parameter 'reflectanse'",
    )
    assert msg.startswith(str(tmp_path / "scene.xml"))
    fails(
        tmp_path,
        '<shape type="cube"><bsdf type="velvet"/></shape>',
        "unknown bsdf type 'velvet'",
    )
    fails(tmp_path, '<shape type="teapot"/>', "unknown shape type 'teapot'")
    fails(tmp_path, '<emitter type="laser"/>', "unknown emitter type 'laser'")
    fails(tmp_path, '<integrator type="bdpt"/>' + SHAPE, "unknown integrator type")
    fails(tmp_path, '<shape type="cube"><velvet/></shape>', "unknown element <velvet>")


# ---- Sensor, film, sampler, integrator ----------------------------------------------


def sensor(inner: str, kind: str = "perspective") -> str:
    return f'<sensor type="{kind}">{inner}</sensor>' + SHAPE


def test_perspective_defaults_and_focal_length(tmp_path):
    s = load(tmp_path, sensor(""))
    assert s.resolution == (768, 576) and s.settings.spp == 4
    assert s.filter == GaussianFilter(radius=2.0, sigma=0.5)
    s = load(tmp_path, sensor('<string name="focal_length" value="50mm"/>'))
    assert s.camera.fov_axis == "diagonal"
    assert s.camera.fov == pytest.approx(2 * math.degrees(math.atan(43.2666 / 100)), 1e-4)


def test_thinlens_and_fov_axis(tmp_path):
    s = load(
        tmp_path,
        sensor(
            '<float name="fov" value="50"/><string name="fov_axis" value="smaller"/>'
            '<float name="aperture_radius" value="0.1"/><float name="focus_distance" '
            'value="4"/>',
            "thinlens",
        ),
    )
    assert s.camera.lens_radius == 0.1 and s.camera.focus_distance == 4.0
    assert s.camera.fov_axis == "smaller"
    fails(
        tmp_path,
        sensor('<float name="fov" value="50"/>', "thinlens"),
        "'aperture_radius': missing",
    )
    fails(tmp_path, sensor('<string name="fov_axis" value="z"/>'), "unknown fov_axis")


@pytest.mark.parametrize(
    ("rfilter", "expected"),
    [
        ('<rfilter type="box"/>', BoxFilter(radius=0.5)),
        (
            '<rfilter type="tent"><float name="radius" value="2"/></rfilter>',
            TentFilter(radius=2.0),
        ),
        (
            '<rfilter type="gaussian"><float name="stddev" value="0.25"/></rfilter>',
            GaussianFilter(radius=1.0, sigma=0.25),
        ),
    ],
)
def test_film_and_filters(tmp_path, rfilter, expected):
    s = load(
        tmp_path,
        sensor(
            f'<film type="hdrfilm"><integer name="width" value="20"/>'
            f'<integer name="height" value="10"/>{rfilter}</film>'
        ),
    )
    assert s.resolution == (20, 10) and s.filter == expected


def test_other_filters_warn(tmp_path):
    with pytest.warns(LuxelWarning, match="approximated by a Gaussian"):
        load(tmp_path, sensor('<film type="hdrfilm"><rfilter type="mitchell"/></film>'))


@pytest.mark.parametrize(
    ("kind", "expected"),
    [
        ("independent", "independent"),
        ("stratified", "stratified"),
        ("multijitter", "stratified"),
        ("ldsampler", "sobol"),
        ("orthogonal", "sobol"),
    ],
)
def test_samplers(tmp_path, kind, expected):
    s = load(
        tmp_path,
        sensor(
            f'<sampler type="{kind}"><integer name="sample_count" '
            'value="9"/><integer name="seed" value="3"/></sampler>'
        ),
    )
    assert (s.settings.sampler, s.settings.spp, s.settings.seed) == (expected, 9, 3)


def test_integrators(tmp_path):
    s = load(
        tmp_path,
        '<integrator type="path"><integer name="max_depth" value="7"/>'
        '<integer name="rr_depth" value="3"/></integrator>' + SHAPE,
    )
    assert s.settings.integrator == "path"
    assert s.settings.integrator_options == {"max_depth": 7, "rr_depth": 3}
    assert load(tmp_path, '<integrator type="direct"/>' + SHAPE).settings.integrator == (
        "direct"
    )
    with pytest.warns(LuxelWarning, match="emitter_samples is not supported"):
        load(
            tmp_path,
            '<integrator type="direct"><integer name="emitter_samples" '
            'value="4"/></integrator>' + SHAPE,
        )
    assert load(tmp_path, '<integrator type="depth"/>' + SHAPE).settings.integrator == (
        "depth"
    )
    s = load(
        tmp_path,
        '<integrator type="aov"><string name="aovs" value="nn:sh_normal"/>'
        "</integrator>" + SHAPE,
    )
    assert s.settings.integrator == "normal"
    assert s.settings.integrator_options == {"raw": True}
    fails(
        tmp_path,
        '<integrator type="aov"><string name="aovs" value="a:albedo,d:depth"/>'
        "</integrator>" + SHAPE,
        "one output",
    )
    with pytest.warns(LuxelWarning, match="luxel's path tracer"):
        s = load(tmp_path, '<integrator type="volpath"/>' + SHAPE)
    assert s.settings.integrator == "path"


# ---- BSDFs and textures ---------------------------------------------------------


def material(tmp_path, bsdf: str):
    s = load(tmp_path, f'<shape type="cube">{bsdf}</shape>')
    return next(iter(s.materials.values()))


def test_twosided_unwraps(tmp_path):
    entry = material(
        tmp_path,
        '<bsdf type="twosided"><bsdf type="diffuse">'
        '<rgb name="reflectance" value="0.2"/></bsdf></bsdf>',
    )
    assert entry.material == Diffuse(reflectance=(0.2, 0.2, 0.2))


def test_conductors(tmp_path):
    assert isinstance(material(tmp_path, '<bsdf type="conductor"/>').material, Mirror)
    m = material(
        tmp_path, '<bsdf type="conductor"><string name="material" value="Au"/></bsdf>'
    ).material
    # Mitsuba's own RGB IOR of its named metals (mitsuba_data), not luxel's table.
    eta, k = MITSUBA_CONDUCTORS["Au"]
    assert m == Conductor(eta=eta, k=k, alpha=0.0, masking="separable")
    m = material(
        tmp_path,
        '<bsdf type="roughconductor"><string name="distribution" '
        'value="ggx"/><float name="alpha_u" value="0.2"/><float name="alpha_v" '
        'value="0.05"/><rgb name="eta" value="0.2 0.9 1.1"/><rgb name="k" '
        'value="3 2.5 2"/></bsdf>',
    ).material
    assert (m.alpha_x, m.alpha_y, m.eta, m.k) == (0.2, 0.05, (0.2, 0.9, 1.1), (3, 2.5, 2))
    assert m.distribution == "ggx" and m.masking == "separable"  # Mitsuba's G1 G1
    # Mitsuba's default distribution is Beckmann, and luxel has it.
    m = material(
        tmp_path,
        '<bsdf type="roughconductor"><string name="material" value="Al"/></bsdf>',
    ).material
    assert m.alpha == 0.1 and m.distribution == "beckmann"
    assert (m.eta, m.k) == MITSUBA_CONDUCTORS["Al"]
    fails(
        tmp_path,
        '<shape type="cube"><bsdf type="roughconductor"><string name="distribution" '
        'value="phong"/></bsdf></shape>',
        "unknown distribution 'phong'",
    )
    fails(
        tmp_path,
        '<shape type="cube"><bsdf type="conductor"><string name="material" '
        'value="Unobtainium"/></bsdf></shape>',
        "unknown conductor material 'Unobtainium' (Mitsuba 3 has: a-C, Ag",
    )
    # Every metal Mitsuba names imports (luxel's own table has eight).
    w = material(
        tmp_path, '<bsdf type="conductor"><string name="material" value="W"/></bsdf>'
    ).material
    assert (w.eta, w.k) == MITSUBA_CONDUCTORS["W"]


def test_dielectrics(tmp_path):
    m = material(
        tmp_path,
        '<bsdf type="dielectric"><string name="int_ior" value="water"/>'
        '<float name="ext_ior" value="1.0"/></bsdf>',
    ).material
    assert m == Dielectric(int_ior="water", ext_ior=1.0)
    thin = material(
        tmp_path,
        '<bsdf type="thindielectric"><rgb name="specular_transmittance" '
        'value="0.5, 0.6, 0.7"/></bsdf>',
    ).material
    assert thin == ThinDielectric(int_ior="bk7", ext_ior="air",
                                  specular_transmittance=(0.5, 0.6, 0.7))  # fmt: skip
    rough = material(
        tmp_path,
        '<bsdf type="roughdielectric"><float name="alpha" value="0.3"/></bsdf>',
    ).material
    assert rough == Dielectric(int_ior="bk7", ext_ior="air", alpha=0.3,
                               distribution="beckmann", masking="separable")  # fmt: skip
    aniso = material(
        tmp_path,
        '<bsdf type="roughdielectric"><string name="distribution" value="ggx"/>'
        '<float name="alpha_u" value="0.2"/><float name="alpha_v" value="0.05"/></bsdf>',
    ).material
    assert (aniso.alpha_x, aniso.alpha_y, aniso.distribution) == (0.2, 0.05, "ggx")


def test_blendbsdf_is_a_mix(tmp_path):
    s = load(
        tmp_path,
        '<shape type="cube"><bsdf type="blendbsdf" id="worn"><float name="weight" '
        'value="0.3"/><bsdf type="diffuse"/><bsdf type="conductor"/></bsdf></shape>',
    )
    m = s.materials[s.shapes[0].material].material
    assert isinstance(m, Mix) and m.amount == pytest.approx(0.3)
    assert m.materials == ("worn.0", "worn.1")
    fails(
        tmp_path,
        '<shape type="cube"><bsdf type="blendbsdf"><bsdf type="diffuse"/></bsdf></shape>',
        "a blendbsdf holds two BSDFs, found 1",
    )


def test_plastic_warns_with_substitute(tmp_path):
    with pytest.warns(
        LuxelWarning,
        match=r"roughplastic approximated by blinn_phong "
        r"\(diffuse=.*exponent=198\)",
    ):
        entry = material(
            tmp_path,
            '<bsdf type="roughplastic"><rgb name='
            '"diffuse_reflectance" value="0.5"/><float name="alpha" '
            'value="0.1"/></bsdf>',
        )
    m = entry.material
    from luxel.materials.dielectric import IOR_TABLE

    eta = IOR_TABLE["polypropylene"] / IOR_TABLE["air"]  # Mitsuba's plastic defaults
    f0 = ((eta - 1) / (eta + 1)) ** 2
    assert isinstance(m, BlinnPhong)
    np.testing.assert_allclose(m.specular, f0)
    np.testing.assert_allclose(m.diffuse, 0.5 * (1 - f0))
    # Smooth plastic is Mitsuba's model itself.
    smooth = material(
        tmp_path,
        '<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.3, 0.4"/>'
        '<boolean name="nonlinear" value="true"/></bsdf>',
    ).material
    assert smooth == Plastic(diffuse_reflectance=(0.2, 0.3, 0.4), int_ior="polypropylene",
                             ext_ior="air", nonlinear=True)  # fmt: skip


@pytest.mark.parametrize("kind", ["bumpmap", "normalmap", "mask"])
def test_wrappers_use_nested_bsdf(tmp_path, kind):
    tex = (
        '<texture type="checkerboard" name="arg"/>'
        if kind != "mask"
        else ('<float name="opacity" value="0.5"/>')
    )
    with pytest.warns(LuxelWarning, match="ignored"):
        entry = material(
            tmp_path, f'<bsdf type="{kind}">{tex}<bsdf type="diffuse"/></bsdf>'
        )
    assert entry.material == Diffuse(reflectance=(0.5, 0.5, 0.5))


def test_bitmap_texture(tmp_path):
    from luxel.io.images import write_image

    img = np.zeros((2, 3, 3), np.float32)
    img[0] = 1.0  # the top row
    write_image(tmp_path / "t.exr", img)
    entry = material(
        tmp_path,
        '<bsdf type="diffuse"><texture type="bitmap" '
        'name="reflectance"><string name="filename" value="t.exr"/>'
        '<string name="filter_type" value="nearest"/></texture></bsdf>',
    )
    assert entry.base_texture.filter == "nearest"
    np.testing.assert_allclose(entry.base_texture.texels, img)
    fails(
        tmp_path,
        '<shape type="cube"><bsdf type="diffuse"><texture type="bitmap" '
        'name="reflectance"><string name="filename" value="no.png"/></texture></bsdf>'
        "</shape>",
        "file not found",
    )


def test_bitmap_to_uv(tmp_path):
    """Mitsuba's (su u + tu, sv v + tv), v down, becomes luxel's mapping with v up."""
    from luxel.io.images import write_image

    write_image(tmp_path / "t.exr", np.ones((2, 2, 3), np.float32))
    entry = material(
        tmp_path,
        '<bsdf type="diffuse"><texture type="bitmap" name="reflectance">'
        '<string name="filename" value="t.exr"/><transform name="to_uv">'
        '<scale x="4" y="2"/><translate x="0.5" y="0.25"/></transform>'
        "</texture></bsdf>",
    )
    # to_uv = T(0.5, 0.25) S(4, 2): tu = 0.5, tv = 0.25; luxel's dv = 1 - sv - tv.
    assert entry.base_texture.uv_scale == (4.0, 2.0)
    assert entry.base_texture.uv_offset == pytest.approx((0.5, 1.0 - 2.0 - 0.25))


def test_uvs_follow_mitsuba_top_down_convention(tmp_path):
    # Mitsuba's rectangle has uv (0, 0) at (-1, -1) with v = 0 at the image top, so in
    # luxel's bottom-up convention that corner reads v = 1.
    s = load(tmp_path, SHAPE)
    np.testing.assert_allclose(s.shapes[0].mesh.uvs[0], [0.0, 1.0])


def test_checkerboard(tmp_path):
    pytest.importorskip("luxel.textures.procedural")
    entry = material(
        tmp_path,
        '<bsdf type="diffuse"><texture type="checkerboard" '
        'name="reflectance"><rgb name="color0" value="1"/><rgb name="color1" '
        'value="0"/><transform name="to_uv"><scale x="2" y="1"/></transform>'
        "</texture></bsdf>",
    )
    tex = entry.base_texture
    assert (tex.width, tex.height) == (4, 2)
    # Mitsuba's cell (0, 0) at uv (0, 0), v = 0 at the top: luxel's top-left texel.
    np.testing.assert_allclose(tex.texels[0, 0], 1.0)
    np.testing.assert_allclose(tex.texels[1, 0], 0.0)


# ---- Shapes and emitters ------------------------------------------------------------


def test_an_emitter_without_a_bsdf_reflects_nothing(tmp_path):
    # As Mitsuba 3 (found comparing renders: a grey light added 0.4 % to a scene).
    s = load(
        tmp_path,
        '<shape type="rectangle"><emitter type="area"><rgb name="radiance" '
        'value="1"/></emitter></shape><shape type="cube"/>',
    )
    light, cube = s.shapes
    assert s.materials[light.material].material == Diffuse(reflectance=0.0)
    assert s.materials[cube.material].material == Diffuse(reflectance=0.5)


def test_canonical_shapes(tmp_path):
    s = load(
        tmp_path,
        '<shape type="cube"/><shape type="disk"><boolean name="flip_normals" '
        'value="true"/></shape><shape type="sphere"><point name="center" x="1" y="2" '
        'z="3"/><float name="radius" value="0.5"/><transform name="to_world"><scale '
        'value="2"/></transform></shape>',
    )
    cube, disk, sphere = s.shapes
    assert cube.mesh.triangle_count == 12 and cube.material == "default"
    assert disk.flip_normals
    assert sphere.sphere_center == (2.0, 4.0, 6.0) and sphere.sphere_radius == 1.0
    fails(
        tmp_path,
        '<shape type="sphere"><transform name="to_world"><scale x="1" y="2"/>'
        "</transform></shape>",
        "similarity",
    )
    fails(tmp_path, '<shape type="serialized"/>', "unsupported: serialized")


def test_obj_and_ply(tmp_path):
    (tmp_path / "t.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0.25\nvt 1 0.25\nvt 0 1\nf 1/1 2/2 3/3\n"
    )
    (tmp_path / "t.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nproperty float u\nproperty float v\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n0 0 0 0 0.25\n1 0 0 1 0.25\n"
        "0 1 0 0 1\n3 0 1 2\n"
    )
    s = load(
        tmp_path,
        '<shape type="obj"><string name="filename" value="t.obj"/>'
        '<transform name="to_world"><translate z="2"/></transform></shape>'
        '<shape type="ply"><string name="filename" value="t.ply"/></shape>',
    )
    obj, ply = s.shapes
    np.testing.assert_allclose(obj.mesh.positions[:, 2], 2.0)
    np.testing.assert_allclose(obj.mesh.uvs[0], [0, 0.25])  # default flip_tex_coords
    np.testing.assert_allclose(ply.mesh.uvs[0], [0, 0.75])  # Mitsuba reads PLY v down
    fails(
        tmp_path,
        '<shape type="obj"><string name="filename" value="no.obj"/></shape>',
        "file not found",
    )


def test_emitters(tmp_path):
    s = load(
        tmp_path,
        '<shape type="rectangle"><emitter type="area"><rgb name="radiance" '
        'value="1 2 3"/></emitter></shape><emitter type="point"><rgb name="intensity" '
        'value="5"/><point name="position" value="0 1 0"/></emitter>'
        '<emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>',
    )
    assert s.shapes[0].emission == (1.0, 2.0, 3.0)
    point, const = s.lights
    assert point == PointLight(position=(0, 1, 0), intensity=(5, 5, 5))
    assert const == ConstantEnvironment(radiance=(0.5, 0.5, 0.5))
    s = load(
        tmp_path,
        '<emitter type="point"><transform name="to_world"><translate x="3"/>'
        "</transform></emitter>",
    )
    assert s.lights[0].position == (3.0, 0.0, 0.0)


def test_envmap_keeps_mitsuba_mapping(tmp_path):
    from luxel.io.images import write_image

    write_image(tmp_path / "sky.exr", np.ones((4, 8, 3), np.float32))
    s = load(
        tmp_path,
        '<emitter type="envmap"><string name="filename" value="sky.exr"/>'
        '<float name="scale" value="2"/><transform name="to_world"><rotate y="1" '
        'angle="90"/></transform></emitter>',
    )
    env = s.lights[0]
    assert isinstance(env, ImageEnvironment) and env.scale == 2.0
    np.testing.assert_allclose(env.to_world, tf.rotate(90, [0, 1, 0])[:3, :3])


def test_directional(tmp_path):
    from luxel.lights import DirectionalLight

    s = load(
        tmp_path,
        '<emitter type="directional"><vector name="direction" '
        'value="0 -2 0"/><rgb name="irradiance" value="3"/></emitter>',
    )
    light = s.lights[0]
    assert isinstance(light, DirectionalLight)
    np.testing.assert_allclose(light.direction, [0, -1, 0])
    s = load(
        tmp_path,
        '<emitter type="directional"><transform name="to_world"><lookat '
        'origin="0 0 0" target="1 0 0" up="0 1 0"/></transform></emitter>',
    )
    np.testing.assert_allclose(s.lights[0].direction, [1, 0, 0], atol=1e-12)


# ---- The Cornell box against the bundled conversion ---------------------------------


def test_cornell_box_matches_bundled_scene(assets):
    path = assets / "cornell-box-bitterli" / "scene_v3.xml"
    xml = luxel.load(path, defines={"resx": "64", "resy": "64", "spp": "16"})
    ref = luxel.load()
    assert xml.triangle_count() == ref.triangle_count()
    assert xml.settings.integrator_options == ref.settings.integrator_options
    assert xml.filter == ref.filter
    assert sorted(m.material.reflectance for m in xml.materials.values()) == sorted(
        [m.material.reflectance for m in ref.materials.values()]
        + [(0.725, 0.71, 0.68)] * 4  # the XML has one white BSDF per shape
    )

    def lights(scene):
        return [(s.emission, s.mesh.surface_area()) for s in scene.shapes if s.is_emitter]

    ((e1, a1),) = lights(xml)
    ((e2, a2),) = lights(ref)
    assert e1 == e2 and a1 == pytest.approx(a2, rel=1e-9)
    p1 = xml.camera.params()
    p2 = ref.camera.with_resolution((64, 64)).params()
    np.testing.assert_allclose(p1[:16], p2[:16], atol=1e-6)
    np.testing.assert_allclose(p1[18:27], p2[18:27], atol=1e-6)
    ref.camera = ref.camera.with_resolution((64, 64))
    a = luxel.render(xml, spp=16, seed=1).pixels.mean(axis=(0, 1))
    b = luxel.render(ref, spp=16, seed=1).pixels.mean(axis=(0, 1))
    np.testing.assert_allclose(a, b, rtol=0.01)


def test_textures_go_to_the_parameters_they_name(tmp_path):
    # A dielectric's two texturable colours each keep their own texture, by name, and
    # the compiled scene binds each to its own cells of the row.
    from luxel.io.images import write_image
    from luxel.materials.dielectric import LAYOUT
    from luxel.scene.compile import compile_scene

    write_image(tmp_path / "r.exr", np.full((2, 2, 3), 0.25, np.float32))
    write_image(tmp_path / "t.exr", np.full((2, 2, 3), 0.75, np.float32))
    bitmap = (
        '<texture type="bitmap" name="{}"><string name="filename" value="{}"/></texture>'
    )
    entry = material(
        tmp_path,
        '<bsdf type="dielectric">'
        + bitmap.format("specular_reflectance", "r.exr")
        + bitmap.format("specular_transmittance", "t.exr")
        + "</bsdf>",
    )
    assert set(entry.textures) == {"specular_reflectance", "specular_transmittance"}
    np.testing.assert_allclose(entry.textures["specular_reflectance"].texels, 0.25)
    np.testing.assert_allclose(entry.textures["specular_transmittance"].texels, 0.75)
    scene = luxel.scene_from_dict(
        {
            "materials": {"glass": {"type": "dielectric"}},
            "shapes": [{"type": "sphere", "material": "glass"}],
        }
    )
    scene.materials["glass"] = entry
    data = compile_scene(scene)
    bound = {int(offset) for _, offset, _ in data.tex_bind}
    assert bound == {
        LAYOUT.offset("specular_reflectance"),
        LAYOUT.offset("specular_transmittance"),
    }
