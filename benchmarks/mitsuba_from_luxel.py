"""Render a luxel-imported scene with Mitsuba 3 (meshes, spheres, diffuse and conductor
materials, area lights), to check an importer and a scene against an independent renderer.

Used for ``docs/validation.md``: ``veach-mis`` and ``veach-ajar`` through luxel's pbrt-v4
importer, then Mitsuba with what the file says, and with the changes that test a
hypothesis about the reference's scene: Beckmann instead of GGX microfacets, a scale on
the conductors' reflectance (Tungsten's ``albedo``) or on one material, another depth.

Usage::

    python benchmarks/mitsuba_from_luxel.py SCENE.pbrt --width 256 --spp 64
        [--distribution ggx|beckmann] [--conductor-scale S] [--scale-material NAME=S]
        [--max-depth N] [-o out.exr]
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

import luxel
from luxel.materials import Conductor, Dielectric, Diffuse
from luxel.tools.peers import import_mitsuba


def to_mitsuba(
    scene: luxel.Scene,
    mi,
    distribution: str,
    width: int,
    height: int,
    spp,
    power=1.0,
    conductor_scale=1.0,
    max_depth=None,
    material_scale=None,
    rfilter="tent",
):
    cam = scene.camera.with_resolution((width, height))
    tan_x, tan_y = cam.tan_half_fov()
    fov_y = float(np.degrees(2.0 * np.arctan(tan_y)))
    d = {
        "type": "scene",
        "integrator": {
            "type": "path",
            "max_depth": int(
                scene.settings.integrator_options.get("max_depth", -1)
                if max_depth is None
                else max_depth
            ),
        },
        "sensor": {
            "type": "perspective",
            "fov": fov_y,
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f(cam.to_world().tolist()),
            "film": {
                "type": "hdrfilm",
                "width": width,
                "height": height,
                "rfilter": {"type": rfilter},
            },
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }

    scales = material_scale or {}

    def bsdf(name: str):
        entry = scene.materials[name]
        m = entry.material
        scale = scales.get(name, conductor_scale if isinstance(m, Conductor) else 1.0)
        # The importers name a texture by the parameter it gives (``textures``); the
        # base colour's is what a diffuse material's reflectance is.
        texture = entry.base_texture
        if isinstance(m, Diffuse) and texture is not None:
            # luxel's texels are linear with row 0 at v = 1, as Mitsuba's bitmaps (raw).
            return {
                "type": "diffuse",
                "reflectance": {
                    "type": "bitmap",
                    "bitmap": mi.Bitmap(texture.linear() * np.float32(scale)),
                    "raw": True,
                },
            }
        if isinstance(m, Diffuse):
            return {
                "type": "diffuse",
                "reflectance": {
                    "type": "rgb",
                    "value": [c * scale for c in m.reflectance],
                },
            }
        if isinstance(m, Dielectric):
            return {"type": "dielectric", "int_ior": m.int_ior, "ext_ior": m.ext_ior}
        if isinstance(m, Conductor):
            return {
                "type": "roughconductor",
                "distribution": distribution,
                "alpha_u": m.alpha_x**power,
                "alpha_v": m.alpha_y**power,
                "eta": {"type": "rgb", "value": m.eta},
                "k": {"type": "rgb", "value": m.k},
                "specular_reflectance": {"type": "rgb", "value": [scale] * 3},
            }
        raise SystemExit(f"material {name}: {type(m).__name__} not converted")

    def surface(name: str):
        # luxel's reflective materials are two-sided; a dielectric has two sides anyway.
        b = bsdf(name)
        return b if b["type"] == "dielectric" else {"type": "twosided", "bsdf": b}

    for i, s in enumerate(scene.shapes):
        entry = {"bsdf": surface(s.material)}
        if s.is_sphere:
            entry.update(
                type="sphere", center=list(s.sphere_center), radius=s.sphere_radius
            )
        else:
            props = mi.Properties()
            props["bsdf"] = mi.load_dict(surface(s.material))
            if s.is_emitter:
                radiance = [c * s.emission_scale for c in s.emission]
                props["emitter"] = mi.load_dict(
                    {"type": "area", "radiance": {"type": "rgb", "value": radiance}}
                )
            mesh = mi.Mesh(
                f"m{i}",
                s.mesh.positions.shape[0],
                s.mesh.indices.shape[0],
                props=props,
                has_vertex_normals=s.mesh.normals is not None,
                has_vertex_texcoords=s.mesh.uvs is not None,
            )
            params = mi.traverse(mesh)
            params["vertex_positions"] = s.mesh.positions.astype(np.float32).ravel()
            params["faces"] = s.mesh.indices.astype(np.uint32).ravel()
            if s.mesh.normals is not None:
                params["vertex_normals"] = s.mesh.normals.astype(np.float32).ravel()
            if s.mesh.uvs is not None:
                # Mitsuba looks textures up with v = 0 at the image top.
                uv = s.mesh.uvs.astype(np.float32).copy()
                uv[:, 1] = 1.0 - uv[:, 1]
                params["vertex_texcoords"] = uv.ravel()
            params.update()
            entry = mesh
        if s.is_emitter and isinstance(entry, dict):
            radiance = [c * s.emission_scale for c in s.emission]
            entry["emitter"] = {
                "type": "area",
                "radiance": {"type": "rgb", "value": radiance},
            }
        d[f"shape{i}"] = entry
    return mi.load_dict(d)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", type=Path)
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--distribution", default="ggx")
    parser.add_argument(
        "--alpha-power",
        type=float,
        default=1.0,
        help="render with alpha**POWER (a test of roughness conventions)",
    )
    parser.add_argument(
        "--conductor-scale",
        type=float,
        default=1.0,
        help="multiply every conductor's reflectance by this (Tungsten's 'albedo')",
    )
    parser.add_argument(
        "--max-depth",
        type=int,
        default=None,
        help="path length in segments (luxel's and Mitsuba's convention); default: "
        "the scene's",
    )
    parser.add_argument(
        "--scale-material",
        action="append",
        default=[],
        metavar="NAME=S",
        help="multiply one named material's reflectance by S (repeatable; overrides "
        "--conductor-scale for that material)",
    )
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args()
    mi = import_mitsuba()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = luxel.load(args.scene)
    w0, h0 = scene.camera.resolution
    height = round(args.width * h0 / w0)
    mscene = to_mitsuba(
        scene,
        mi,
        args.distribution,
        args.width,
        height,
        args.spp,
        args.alpha_power,
        args.conductor_scale,
        args.max_depth,
        {k: float(v) for k, v in (a.split("=", 1) for a in args.scale_material)},
    )
    t0 = time.perf_counter()
    image = np.array(mi.render(mscene, spp=args.spp))[..., :3]
    print(
        f"mitsuba {mi.variant()} {args.distribution} alpha^{args.alpha_power:g} "
        f"conductor x{args.conductor_scale:g}: "
        f"{args.width}x{height} "
        f"{args.spp} spp in {time.perf_counter() - t0:.1f} s, mean (R G B) = "
        + " ".join(f"{c:.4f}" for c in image.mean(axis=(0, 1)))
    )
    if args.output:
        mi.Bitmap(image).write(str(args.output))


if __name__ == "__main__":
    main()
