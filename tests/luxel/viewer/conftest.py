"""Fixtures of the viewer's tests: a small scene with bump maps (no assets needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import luxel
from luxel.scene.model import MaterialEntry, Scene
from luxel.textures.bump import BumpMap, bake_derivative_map


def _bumped_plane(res: tuple[int, int] = (80, 60), source: str = "height") -> Scene:
    """A horizontal plane under a directional light, its material bumped by ripples
    (a height map, or the derivative map baked from it)."""
    theta = math.radians(30.0)
    light = {
        "type": "directional",
        "irradiance": 2.0,
        "direction": [0.0, -math.cos(theta), -math.sin(theta)],
    }
    scene = luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 1.6, 2.2], "look_at": [0, 0, 0], "fov": 45},
            "film": {"resolution": list(res)},
            "materials": {"m": {"type": "diffuse", "reflectance": 0.5}},
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "m",
                    "transform": [{"rotate": [1, 0, 0], "angle": -90}],
                }
            ],
            "lights": [light],
            "integrator": {"type": "direct"},
        }
    )
    j, i = np.mgrid[0:64, 0:64]
    height = (0.5 + 0.5 * np.sin(2 * np.pi * i / 16) * np.cos(2 * np.pi * j / 16)).astype(
        np.float32
    )
    texels = height if source == "height" else bake_derivative_map(height)
    entry = scene.materials["m"]
    bumped = MaterialEntry(entry.material, entry.texture, BumpMap(texels, scale=0.05))
    return Scene(**{**scene.__dict__, "materials": {"m": bumped}})


@pytest.fixture
def bumped_plane():
    """``bumped_plane(res=(80, 60), source="height" | "derivative") -> Scene``."""
    return _bumped_plane
