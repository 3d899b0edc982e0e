"""Every registered integrator, enumerated from ``INTEGRATORS``, renders the furnace.

The furnace is a closed sphere with Lambertian walls that reflect ``a`` and emit
``Le``, seen from its centre; each integrator module says what it returns there
(``furnace(albedo, Le, radius)``, e.g. ``Le / (1 - a)`` for a full path tracer, ``a``
for ``albedo``). No list of integrators is written here: one that is registered is
checked, and one without a closed form must say so (``None``).
"""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.integrators import INTEGRATORS

A, LE, RADIUS = 0.5, 1.0, 2.0


def furnace_scene(integrator: str) -> luxel.Scene:
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90},
            "film": {"resolution": [8, 8], "filter": "box"},
            "integrator": {"type": integrator},
            "materials": {"wall": {"type": "diffuse", "reflectance": A}},
            "shapes": [
                {
                    "type": "sphere",
                    "radius": RADIUS,
                    "material": "wall",
                    "emission": LE,
                    "flip_normals": True,
                }
            ],
        }
    )


def test_every_integrator_declares_its_furnace():
    assert len(INTEGRATORS) >= 8
    for name, module in INTEGRATORS.items():
        assert callable(getattr(module, "furnace", None)), name


@pytest.mark.parametrize("name", list(INTEGRATORS))
def test_registered_integrator_in_the_furnace(name, stats):
    expected = INTEGRATORS[name].furnace(A, LE, RADIUS)
    if expected is None:
        pytest.skip(f"{name} has no single furnace value (its module says why)")
    image = luxel.render(furnace_scene(name), spp=32, seed=9)
    mean, err = stats(image.pixels)
    tol = 4.5 * err + 2e-5 * abs(expected) + 1e-6
    assert np.all(np.abs(mean - expected) <= tol), (name, mean, expected, err)
