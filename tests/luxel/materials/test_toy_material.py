"""A material registered from outside luxel: one class, three device functions, one call.

``ToyLambert`` is a Lambertian reflector sampled *uniformly* over the hemisphere (pdf
1 / 2 pi, unlike luxel's cosine-sampled ``diffuse``), so its sampling routine is its
own. It is registered by this test module alone, without editing luxel's files, and
then passes the checks every registered material passes (white furnace, chi-square,
reciprocity, ``tests/luxel/materials/conftest.py``), loads from a scene table, and
renders through the path tracer: inside a closed sphere that emits ``Le`` and reflects
``a``, the radiance is ``Le / (1 - a)``.

It registers in a module-scoped fixture and unregisters afterwards, so the rest of the
session's kernels keep the registries' usual fingerprint (and their disk cache).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

import luxel
from luxel.kernel.registry import Layout, Param, current_plugins
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials import MATERIALS, make_material, register_material
from luxel.scene.compile import compile_scene
from luxel.util.jit import device

ALBEDO = 0
LAYOUT = Layout(MAT_PARAMS, [Param("albedo", ALBEDO, 3, texturable=True)])
INV_2PI = 0.5 / math.pi


@dataclass(frozen=True)
class ToyLambert:
    albedo: tuple[float, float, float] = (0.5, 0.5, 0.5)

    tag: ClassVar[int]

    def __post_init__(self) -> None:
        a = self.albedo
        rgb = (float(a),) * 3 if isinstance(a, int | float) else tuple(map(float, a))
        object.__setattr__(self, "albedo", rgb)

    def params(self) -> np.ndarray:
        row = np.zeros(MAT_PARAMS)
        row[ALBEDO : ALBEDO + 3] = self.albedo
        return row


@device
def toy_eval(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return (0.0, 0.0, 0.0)
    k = 1.0 / math.pi
    return (params[ALBEDO] * k, params[ALBEDO + 1] * k, params[ALBEDO + 2] * k)


@device
def toy_pdf(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return 0.0
    return INV_2PI


@device
def toy_sample(params, wo, uc, u1, u2):
    z = u1
    r = math.sqrt(max(0.0, 1.0 - z * z))
    phi = 2.0 * math.pi * u2
    wi = (r * math.cos(phi), r * math.sin(phi), z if wo[2] >= 0.0 else -z)
    if z == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    return wi, toy_eval(params, wo, wi), INV_2PI, False


@pytest.fixture(scope="module")
def toy():
    before = current_plugins()
    tag = register_material(
        "toy_lambert", ToyLambert, layout=LAYOUT, base="albedo",
        eval=toy_eval, pdf=toy_pdf, sample=toy_sample,
    )  # fmt: skip
    assert current_plugins() != before  # a new fingerprint: kernels compile anew
    yield tag
    MATERIALS.unregister("toy_lambert")
    assert current_plugins() == before


def test_the_registry_assigns_a_free_tag(toy):
    assert toy == ToyLambert.tag == MATERIALS["toy_lambert"].tag
    assert len({p.tag for p in MATERIALS}) == len(MATERIALS)
    with pytest.raises(ValueError, match="registered already"):
        register_material("toy_lambert", ToyLambert, layout=LAYOUT, base="albedo",
                          eval=toy_eval, pdf=toy_pdf, sample=toy_sample)  # fmt: skip
    with pytest.raises(ValueError, match="taken by 'diffuse'"):
        register_material("toy_again", type("Other", (), {}), layout=LAYOUT,
                          base="albedo", tag=0, eval=toy_eval, pdf=toy_pdf,
                          sample=toy_sample)  # fmt: skip


def test_toy_passes_every_registered_materials_checks(toy, bk):
    bk.check_material(ToyLambert(albedo=1.0))
    bk.check_material(ToyLambert(albedo=(0.2, 0.5, 0.9)))


def test_a_wrong_pdf_would_fail_the_chi_square(toy, bk):
    """The checks can fail for a toy too: the cosine pdf is not the toy's."""
    wo = bk.direction(30.0)
    wi, _, _, _ = bk.sample(ToyLambert(), wo, 50_000, seed=3)
    cos_pdf = np.abs(wi[:, 2]) / math.pi
    assert not np.allclose(bk.density(ToyLambert(), wo, wi), cos_pdf)


def _furnace(albedo: float, Le: float, material: dict) -> luxel.Scene:
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90},
            "film": {"resolution": [8, 8], "filter": "box"},
            "integrator": {"type": "path"},
            "materials": {"wall": material},
            "shapes": [
                {
                    "type": "sphere",
                    "radius": 2.0,
                    "material": "wall",
                    "emission": Le,
                    "flip_normals": True,
                }
            ],  # fmt: skip
        }
    )


def test_toy_loads_from_a_scene_table_and_renders_the_furnace(toy, stats):
    a, Le = 0.5, 1.0
    scene = _furnace(a, Le, {"type": "toy_lambert", "albedo": a})
    assert isinstance(scene.materials["wall"].material, ToyLambert)
    data = compile_scene(scene)
    assert int(data.mat_tag[0]) == toy
    image = luxel.render(scene, spp=64, seed=3, compiled=data)
    mean, err = stats(image.pixels)
    assert np.all(np.abs(mean - Le / (1.0 - a)) <= 4.5 * err + 1e-4), (mean, err)


def test_toy_texture_reaches_the_kernel(toy, stats):
    """A one-cell checkerboard of 0.8 on the toy's texturable albedo (its default is
    0.5): emission plus one bounce (max_depth 2) is Le (1 + 0.8), not Le (1 + 0.5)."""
    texture = {"checkerboard": [0.8, 0.1], "cells": [1, 1]}
    scene = _furnace(0.0, 1.0, {"type": "toy_lambert", "albedo": texture})
    assert set(scene.materials["wall"].textures) == {"albedo"}
    image = luxel.render(scene, spp=64, seed=1, max_depth=2)
    mean, err = stats(image.pixels)
    assert np.all(np.abs(mean - 1.8) <= 4.5 * err + 1e-4), (mean, err)
    assert make_material("toy_lambert", {"albedo": 0.25}).albedo == (0.25, 0.25, 0.25)
