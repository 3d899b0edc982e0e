"""The Python scene: validated objects that a user can build, inspect and change.

A :class:`Scene` is what ``luxel.load`` returns and ``luxel.render`` takes. It holds
world-space shapes, named materials, lights, the camera, the film and the default render
settings. :func:`luxel.scene.compile.compile_scene` turns it into the flat
:class:`~luxel.kernel.scene_data.SceneData` that kernels read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from luxel.cameras import PerspectiveCamera
from luxel.errors import LuxelError
from luxel.film.filters import BoxFilter, GaussianFilter, TentFilter
from luxel.materials import MATERIALS
from luxel.shapes.mesh import TriangleMesh
from luxel.textures import ImageTexture
from luxel.textures.bump import BumpMap

__all__ = ["Shape", "MaterialEntry", "RenderSettings", "Scene"]

Filter = BoxFilter | TentFilter | GaussianFilter


@dataclass
class Shape:
    """One shape in world space: a triangle mesh or an analytic sphere.

    Attributes
    ----------
    name : str
    material : str
        Key into :attr:`Scene.materials`.
    mesh : TriangleMesh, optional
        World-space triangles (exactly one of ``mesh`` and ``sphere_radius`` is set).
    sphere_center : (3,) float64, optional
    sphere_radius : float, optional
    sphere_world_to_object : (3, 3) float64
        Rotation used for the sphere's (u, v) parameterisation.
    emission : (3,) float, optional
        Radiance emitted by the front side (both with ``twosided``): an area light.
    emission_scale : float
    twosided : bool
    flip_normals : bool
        Reverse the orientation (pbrt's ``ReverseOrientation``).
    """

    name: str
    material: str
    mesh: TriangleMesh | None = None
    sphere_center: tuple[float, float, float] | None = None
    sphere_radius: float | None = None
    sphere_world_to_object: np.ndarray = field(default_factory=lambda: np.eye(3))
    emission: tuple[float, float, float] | None = None
    emission_scale: float = 1.0
    twosided: bool = False
    flip_normals: bool = False

    @property
    def is_sphere(self) -> bool:
        return self.sphere_radius is not None

    @property
    def is_emitter(self) -> bool:
        return self.emission is not None and any(c > 0.0 for c in self.emission)


@dataclass
class MaterialEntry:
    """A material, the textures of its texturable parameters, and the bump map that
    perturbs its shading normal (``luxel.textures.bump``).

    Attributes
    ----------
    material : Material
        A registered material plugin's object.
    texture : ImageTexture, optional
        The texture of its base colour (the plugin's ``base`` parameter).
    bump : BumpMap, optional
    textures : dict of str to ImageTexture
        Textures of other texturable parameters, by parameter name.
    """

    material: Any
    texture: ImageTexture | None = None
    bump: BumpMap | None = None
    textures: dict[str, ImageTexture] = field(default_factory=dict)

    @classmethod
    def textured(
        cls, material: Any, bump: BumpMap | None = None, **textures: ImageTexture | None
    ) -> MaterialEntry:
        """``material`` with the given parameters textured, by parameter name (the
        importers' way: ``MaterialEntry.textured(Diffuse(), reflectance=tex)``); a
        ``None`` texture leaves its parameter a constant."""
        named = {k: t for k, t in textures.items() if t is not None}
        return cls(material, bump=bump, textures=named)

    @property
    def base_texture(self) -> ImageTexture | None:
        """The texture of the base colour (the plugin's ``base`` parameter), given as
        ``texture`` or by name in ``textures``: what a preview that draws one colour
        texture (the raster renderer) shows."""
        if self.texture is not None:
            return self.texture
        try:
            base = MATERIALS.of(self.material).traits.get("base")
        except LuxelError:
            return None
        return self.textures.get(base) if base else None

    @property
    def texture_count(self) -> int:
        """How many of its parameters are textured."""
        return (self.texture is not None) + len(self.textures)


@dataclass
class RenderSettings:
    """Defaults for ``luxel.render`` stored with the scene; the CLI overrides them."""

    integrator: str = "path"
    integrator_options: dict[str, Any] = field(default_factory=dict)
    sampler: str = "independent"
    #: How next-event estimation chooses a light: ``"bvh"`` (by what each may
    #: contribute at the shading point) or ``"power"`` (``luxel.lights.light``).
    light_sampler: str = "bvh"
    spp: int = 16
    seed: int = 0
    exposure: float = 0.0
    #: Output file the scene asks for (pbrt's ``Film "filename"``), relative to the
    #: current directory; ``luxel render`` uses it when no ``-o`` is given.
    output: str | None = None


@dataclass
class Scene:
    """Everything needed to render an image.

    Attributes
    ----------
    camera : PerspectiveCamera
        Also holds the image resolution.
    shapes : list of Shape
    materials : dict of str to MaterialEntry
    lights : list
        Lights that are not shapes: point, spot and directional lights, and at most one
        environment.
    filter : BoxFilter | TentFilter | GaussianFilter
    settings : RenderSettings
    source : str, optional
        The file the scene was loaded from (used in messages).
    inputs : tuple of str
        The real paths of every file the load read (the scene file, its includes,
        meshes, textures), recorded by :mod:`luxel.io.access`; ``luxel render`` refuses
        to write an output over one of them.
    """

    camera: PerspectiveCamera
    shapes: list[Shape] = field(default_factory=list)
    materials: dict[str, MaterialEntry] = field(default_factory=dict)
    lights: list[Any] = field(default_factory=list)
    filter: Filter = field(default_factory=TentFilter)
    settings: RenderSettings = field(default_factory=RenderSettings)
    source: str | None = None
    inputs: tuple[str, ...] = ()

    @property
    def resolution(self) -> tuple[int, int]:
        return self.camera.resolution

    def triangle_count(self) -> int:
        return sum(s.mesh.triangle_count for s in self.shapes if s.mesh is not None)

    def summary(self) -> dict[str, Any]:
        """What the scene holds, for ``luxel info``."""
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        for s in self.shapes:
            if s.mesh is not None:
                lo = np.minimum(lo, s.mesh.positions.min(axis=0))
                hi = np.maximum(hi, s.mesh.positions.max(axis=0))
            else:
                c = np.asarray(s.sphere_center)
                lo = np.minimum(lo, c - s.sphere_radius)
                hi = np.maximum(hi, c + s.sphere_radius)
        return {
            "source": self.source,
            "resolution": self.camera.resolution,
            "camera": {
                "eye": self.camera.eye,
                "look_at": self.camera.look_at,
                "fov": self.camera.fov,
                "lens_radius": self.camera.lens_radius,
            },
            "shapes": len(self.shapes),
            "triangles": self.triangle_count(),
            "spheres": sum(1 for s in self.shapes if s.is_sphere),
            "materials": {
                k: type(v.material).__name__ for k, v in self.materials.items()
            },
            "textures": sum(v.texture_count for v in self.materials.values()),
            "area_lights": [s.name for s in self.shapes if s.is_emitter],
            "other_lights": [type(light).__name__ for light in self.lights],
            "bounds": (lo.tolist(), hi.tolist()),
            "settings": self.settings,
            "filter": self.filter,
        }
