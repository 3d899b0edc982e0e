"""The tag dispatch, the registry, and ``make_material`` on scene-file values."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.kernel.registry import current_plugins
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials import (
    BSDF,
    MAT_BLINN_PHONG,
    MAT_CONDUCTOR,
    MAT_DIELECTRIC,
    MAT_DIFFUSE,
    MAT_MIRROR,
    MATERIALS,
    BlinnPhong,
    Conductor,
    Dielectric,
    Diffuse,
    Mirror,
    bsdf_base,
    bsdf_eval,
    bsdf_is_delta,
    bsdf_pdf,
    bsdf_sample,
    make_bsdf,
    make_material,
)
from luxel.materials.blinn_phong import (
    blinn_phong_eval,
    blinn_phong_pdf,
    blinn_phong_sample,
)
from luxel.materials.conductor import conductor_eval, conductor_pdf, conductor_sample
from luxel.materials.dielectric import dielectric_eval, dielectric_pdf, dielectric_sample
from luxel.materials.diffuse import diffuse_eval, diffuse_pdf, diffuse_sample
from luxel.materials.mirror import mirror_eval, mirror_pdf, mirror_sample

EXAMPLES = [
    (Diffuse(reflectance=(0.7, 0.5, 0.3)), (diffuse_eval, diffuse_pdf, diffuse_sample)),
    (
        BlinnPhong(diffuse=(0.5, 0.4, 0.3), specular=0.3, exponent=25.0),
        (blinn_phong_eval, blinn_phong_pdf, blinn_phong_sample),
    ),
    (Mirror(reflectance=0.8), (mirror_eval, mirror_pdf, mirror_sample)),
    (Dielectric(int_ior=1.6), (dielectric_eval, dielectric_pdf, dielectric_sample)),
    (
        Conductor(material="Au", alpha=0.2),
        (conductor_eval, conductor_pdf, conductor_sample),
    ),
]


def test_tags_and_registry():
    assert (MAT_DIFFUSE, MAT_BLINN_PHONG, MAT_MIRROR, MAT_DIELECTRIC, MAT_CONDUCTOR) == (
        0,
        1,
        2,
        3,
        4,
    )
    tags = {p.name: p.cls.tag for p in MATERIALS}
    # The first five keep their fixed tags; later plugins take the next free ones.
    assert {
        name: tags[name]
        for name in ("diffuse", "blinn_phong", "mirror", "dielectric", "conductor")
    } == {  # fmt: skip
        "diffuse": MAT_DIFFUSE,
        "blinn_phong": MAT_BLINN_PHONG,
        "mirror": MAT_MIRROR,
        "dielectric": MAT_DIELECTRIC,
        "conductor": MAT_CONDUCTOR,
    }
    assert all(p.cls.tag == p.tag for p in MATERIALS)
    assert len({p.tag for p in MATERIALS}) == len(MATERIALS)


@pytest.mark.parametrize(("material", "funcs"), EXAMPLES)
def test_dispatch_matches_the_module_functions(material, funcs):
    ev, pd, sm = funcs
    p = material.params()
    assert p.shape == (MAT_PARAMS,) and p.dtype == np.float64
    bsdf = make_bsdf(material)
    rng = np.random.default_rng(0)
    for _ in range(50):
        wo = rng.normal(size=3)
        wo = tuple(wo / np.linalg.norm(wo))
        wi = rng.normal(size=3)
        wi = tuple(wi / np.linalg.norm(wi))
        uc, u1, u2 = rng.random(3)
        # Equal up to rounding: fast-math may contract differently once inlined.
        assert bsdf_eval(bsdf, wo, wi) == pytest.approx(
            ev(p, wo, wi), rel=1e-12, abs=1e-300
        )
        assert bsdf_pdf(bsdf, wo, wi) == pytest.approx(
            pd(p, wo, wi), rel=1e-12, abs=1e-300
        )
        got = bsdf_sample(bsdf, wo, uc, u1, u2)
        want = sm(p, wo, uc, u1, u2)
        assert got[3] == want[3]
        assert got[0] == pytest.approx(want[0], rel=1e-12, abs=1e-15)
        assert got[1] == pytest.approx(want[1], rel=1e-12, abs=1e-300)
        assert got[2] == pytest.approx(want[2], rel=1e-12, abs=1e-300)


def test_is_delta():
    assert not bsdf_is_delta(make_bsdf(Diffuse()))
    assert not bsdf_is_delta(make_bsdf(BlinnPhong()))
    assert bsdf_is_delta(make_bsdf(Mirror()))
    assert bsdf_is_delta(make_bsdf(Dielectric()))
    assert not bsdf_is_delta(make_bsdf(Conductor(alpha=0.1)))
    assert bsdf_is_delta(make_bsdf(Conductor(alpha=0.0)))
    unknown = BSDF(current_plugins(), 99, np.zeros(MAT_PARAMS))
    assert not bsdf_is_delta(unknown)


def test_unknown_tag_is_black_and_fails_to_sample():
    bsdf = BSDF(current_plugins(), 99, np.zeros(MAT_PARAMS))
    wo = (0.0, 0.0, 1.0)
    assert bsdf_eval(bsdf, wo, wo) == (0.0, 0.0, 0.0)
    assert bsdf_pdf(bsdf, wo, wo) == 0.0
    assert bsdf_sample(bsdf, wo, 0.5, 0.5, 0.5)[2] == 0.0


@pytest.mark.parametrize(
    ("material", "base"),
    [
        (Diffuse(reflectance=(0.1, 0.2, 0.3)), "reflectance"),
        (BlinnPhong(diffuse=(0.1, 0.2, 0.3)), "diffuse"),
        (Mirror(reflectance=(0.1, 0.2, 0.3)), "reflectance"),
        (Dielectric(specular_transmittance=(0.1, 0.2, 0.3)), "specular_transmittance"),
        (Conductor(specular_reflectance=(0.1, 0.2, 0.3)), "specular_reflectance"),
    ],
)
def test_base_colour_is_the_named_parameter(material, base):
    plugin = MATERIALS.of(material)
    assert plugin.traits["base"] == base
    assert plugin.layout[base].texturable
    k = plugin.layout.offset(base)
    assert material.params()[k : k + 3].tolist() == [0.1, 0.2, 0.3]
    assert bsdf_base(make_bsdf(material)) == pytest.approx((0.1, 0.2, 0.3))


def test_the_texture_colour_replaces_params_base(bk):
    m = Diffuse(reflectance=0.5)
    wo = bk.direction(10.0)
    wi = bk.direction(40.0)[None]
    np.testing.assert_allclose(
        bk.evaluate(m, wo, wi, base=(0.9, 0.0, 0.3)), [[0.9 / np.pi, 0.0, 0.3 / np.pi]]
    )


def test_chi2_rejects_a_wrong_pdf(bk):
    """The chi-square machinery can fail: a slightly wrong exponent is detected."""
    sampled = BlinnPhong(diffuse=0.3, specular=0.6, exponent=30.0)
    claimed = BlinnPhong(diffuse=0.3, specular=0.6, exponent=34.0)
    wo = bk.direction(35.0)
    assert bk.chi2_pvalue(sampled, wo) > bk.P_MIN
    assert bk.chi2_pvalue(sampled, wo, pdf_material=claimed) < 1e-6
    # And a lobe selection probability that is off.
    claimed = BlinnPhong(diffuse=0.32, specular=0.58, exponent=30.0)
    assert bk.chi2_pvalue(sampled, wo, pdf_material=claimed) < 1e-6


# ---- make_material --------------------------------------------------------------------


def test_make_material_converts_scene_values():
    m = make_material("blinn_phong", {"diffuse": [0.2, 0.3, 0.4], "specular": 0.1})
    assert m == BlinnPhong(diffuse=(0.2, 0.3, 0.4), specular=(0.1, 0.1, 0.1))
    assert isinstance(m.diffuse, tuple)
    c = make_material("conductor", {"material": "Au", "alpha_x": 0.1, "alpha_y": 0.3})
    assert isinstance(c, Conductor) and (c.alpha_x, c.alpha_y) == (0.1, 0.3)
    g = make_material("dielectric", {"int_ior": "diamond"})
    assert isinstance(g, Dielectric) and g.int_ior == 2.419
    assert make_material("mirror", {}) == Mirror()


def test_make_material_unknown_type():
    with pytest.raises(LuxelError) as info:
        make_material("velvet", {}, file="scene.toml", element="materials.red")
    text = str(info.value)
    assert text.startswith("scene.toml: materials.red: unknown material type 'velvet'")
    for name in MATERIALS.names():
        assert name in text


def test_make_material_unknown_key_lists_the_valid_ones():
    with pytest.raises(LuxelError) as info:
        make_material(
            "diffuse", {"reflectence": 0.5}, file="s.toml", element="materials.wall"
        )
    text = str(info.value)
    assert "s.toml: materials.wall: unknown key 'reflectence'" in text
    assert "valid keys: reflectance" in text
    with pytest.raises(
        LuxelError, match="roughness.*valid keys: material, eta, k, alpha"
    ):
        make_material("conductor", {"roughness": 0.1})


@pytest.mark.parametrize(
    ("type_name", "fields", "match"),
    [
        ("diffuse", {"reflectance": -0.2}, "'reflectance' must be >= 0"),
        ("diffuse", {"reflectance": [0.5, 1.2, 0.5]}, "'reflectance' must be <= 1"),
        (
            "diffuse",
            {"reflectance": "red"},
            "'reflectance' must be a number or 3 numbers",
        ),
        ("diffuse", {"reflectance": [0.5, 0.5]}, "'reflectance' must be a number or 3"),
        ("mirror", {"reflectance": True}, "'reflectance' must be a number"),
        ("dielectric", {"int_ior": 0.0}, "'int_ior' must be > 0"),
        ("dielectric", {"ext_ior": -1.0}, "'ext_ior' must be > 0"),
        ("dielectric", {"int_ior": [1.5]}, "'int_ior' must be a number"),
        ("blinn_phong", {"exponent": "high"}, "'exponent' must be a number"),
        ("blinn_phong", {"diffuse": 0.8, "specular": 0.3}, "<= 1 per channel"),
        ("conductor", {"alpha": -1.0}, "'alpha' must be >= 0"),
        ("conductor", {"material": "Kryptonite"}, "unknown metal 'Kryptonite'"),
        ("conductor", {"eta": [0.1, 0.2, float("nan")]}, "'eta' must be finite"),
    ],
)
def test_make_material_bad_values(type_name, fields, match):
    with pytest.raises(LuxelError, match=match) as info:
        make_material(type_name, fields, file="scene.toml", element="materials.x")
    assert str(info.value).startswith("scene.toml: materials.x: ")
