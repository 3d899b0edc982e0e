"""luxel's native scene format: TOML, or the same structure as a Python dict.

The format is documented with examples in ``docs/scene-format.md``. Every table is
checked against the keys it may hold: an unknown key, a wrong type or a missing file is a
:class:`~luxel.errors.LuxelError` naming the file and the element, never ignored.

Top-level tables: ``camera``, ``film``, ``sampler``, ``integrator``, ``materials``
(named sub-tables), ``shapes`` (array of tables), ``lights`` (array of tables).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from luxel.cameras import PerspectiveCamera
from luxel.errors import LuxelError
from luxel.film.filters import make_filter
from luxel.integrators import INTEGRATORS
from luxel.io.access import admit, once, resolved
from luxel.io.images import read_image
from luxel.io.meshes import load_mesh
from luxel.lights import LIGHT_SAMPLERS, LIGHTS, ImageEnvironment
from luxel.materials import MATERIALS, Diffuse, make_material
from luxel.samplers import SAMPLERS
from luxel.scene.model import MaterialEntry, RenderSettings, Scene, Shape
from luxel.shapes.mesh import TriangleMesh, cube, rectangle
from luxel.textures import ImageTexture
from luxel.textures.bump import BumpMap
from luxel.textures.procedural import checkerboard_texture
from luxel.util import transform as tf
from luxel.util.limits import MAX_NESTING

__all__ = ["load_toml", "scene_from_dict"]


def load_toml(path: str | Path) -> Scene:
    """Read a ``.toml`` scene file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise LuxelError("file not found", file=path) from None
    except OSError as err:
        raise LuxelError(f"cannot read file ({err.strerror})", file=path) from None
    except UnicodeDecodeError as err:
        raise LuxelError(
            f"not a text file (byte {err.start} is not UTF-8)", file=path
        ) from None
    _check_nesting(text, path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise LuxelError(f"malformed TOML: {err}", file=path) from None
    except ValueError as err:
        # tomllib converts integer literals with int(), which refuses more than
        # sys.get_int_max_str_digits() (4300) digits: a number no scene needs.
        raise LuxelError(f"a number in the file is too long to read ({err})",
                         file=path) from None  # fmt: skip
    except RecursionError:
        raise LuxelError(
            "arrays or tables nested more deeply than luxel reads", file=path
        ) from None
    _check_integers(data, path)
    return scene_from_dict(data, base_dir=path.parent, source=str(path))


def _check_integers(data: dict[str, Any], path: Path) -> None:
    """TOML integers are 64-bit (TOML 1.0, "Integer"); ``tomllib`` reads any size, and
    a 400-digit one would overflow later where it becomes a float. Refused here, with
    its key."""
    stack: list[tuple[str, Any]] = [("", data)]
    while stack:
        key, value = stack.pop()
        if isinstance(value, dict):
            stack.extend((f"{key}.{k}" if key else str(k), v) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((f"{key}[{i}]", v) for i, v in enumerate(value))
        elif isinstance(value, int) and not -(1 << 63) <= value < (1 << 63):
            digits = len(str(abs(value)))
            raise LuxelError(
                f"integer of {digits} digits is outside TOML's 64-bit range",
                file=path,
                element=key,
            )


class _Table:
    """A mapping whose keys are checked off as they are read; leftovers are errors."""

    def __init__(self, data: Any, element: str, source: str | None) -> None:
        if not isinstance(data, Mapping):
            raise LuxelError(
                f"expected a table, got {type(data).__name__}",
                file=source,
                element=element,
            )
        self.data = dict(data)
        self.element = element
        self.source = source
        self.used: set[str] = set()

    def error(self, problem: str, key: str | None = None) -> LuxelError:
        element = self.element if key is None else f"{self.element}.{key}"
        return LuxelError(problem, file=self.source, element=element)

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def require(self, key: str) -> Any:
        self.used.add(key)
        if key not in self.data:
            raise self.error("missing required key", key)
        return self.data[key]

    def number(self, key: str, default: float | None = None) -> float:
        value = self.get(key, default) if default is not None else self.require(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"expected a number, got {value!r}", key)
        if math.isnan(value):
            raise self.error("NaN is not allowed", key)
        return float(value)

    def integer(self, key: str, default: int | None = None) -> int:
        value = self.get(key, default) if default is not None else self.require(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"expected an integer, got {value!r}", key)
        return int(value)

    def boolean(self, key: str, default: bool) -> bool:
        value = self.get(key, default)
        if not isinstance(value, bool):
            raise self.error(f"expected true or false, got {value!r}", key)
        return value

    def string(self, key: str, default: str | None = None) -> str:
        value = self.get(key, default) if default is not None else self.require(key)
        if not isinstance(value, str):
            raise self.error(f"expected a string, got {value!r}", key)
        return value

    def vector(self, key: str, n: int = 3, default: Any = None) -> tuple[float, ...]:
        value = self.get(key, default) if default is not None else self.require(key)
        return _vector(value, n, self, key)

    def rest(self) -> dict[str, Any]:
        """The keys not read yet (handed on to a family's own validator)."""
        out = {k: v for k, v in self.data.items() if k not in self.used}
        self.used.update(out)
        return out

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            valid = ", ".join(sorted(self.used))
            raise self.error(f"unknown key {unknown[0]!r} (valid here: {valid})")


def _vector(value: Any, n: int, table: _Table, key: str) -> tuple[float, ...]:
    if isinstance(value, int | float) and not isinstance(value, bool) and n == 3:
        value = [value] * 3
    if (
        not isinstance(value, list | tuple)
        or len(value) != n
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        raise table.error(f"expected {n} numbers, got {value!r}", key)
    if any(math.isnan(v) for v in value):
        raise table.error("NaN is not allowed", key)
    return tuple(float(v) for v in value)


def _resolve(base_dir: Path, name: str, table: _Table, key: str) -> Path:
    where = {"file": table.source, "element": f"{table.element}.{key}"}
    path = resolved(base_dir / name, **where)
    admit(path, **where)
    if not path.exists():
        raise table.error(f"file not found: {path}", key)
    return path


# ---- Transforms ----------------------------------------------------------------------


def _transform(value: Any, table: _Table, key: str = "transform") -> np.ndarray:
    """A list of operations applied in order (the first acts on the object first)."""
    if value is None:
        return np.eye(4)
    ops = value if isinstance(value, list) else [value]
    m = np.eye(4)
    for i, op in enumerate(ops):
        t = _Table(op, f"{table.element}.{key}[{i}]", table.source)
        step = np.eye(4)
        if t.has("matrix"):
            raw = t.get("matrix")
            if (
                not isinstance(raw, list)
                or len(raw) != 16
                or not all(isinstance(x, int | float) for x in raw)
            ):
                raise t.error("expected 16 numbers (row-major 4x4)", "matrix")
            step = np.asarray(raw, dtype=np.float64).reshape(4, 4)
        elif t.has("translate"):
            step = tf.translate(t.vector("translate"))
        elif t.has("scale"):
            step = tf.scale(t.vector("scale"))
        elif t.has("rotate"):
            axis = t.vector("rotate")
            angle = t.number("angle")
            if np.linalg.norm(axis) == 0.0:
                raise t.error("rotation axis has zero length", "rotate")
            step = tf.rotate(angle, axis)
        else:
            raise t.error("expected one of matrix, translate, scale, rotate (+ angle)")
        t.done()
        if not np.all(np.isfinite(step)):
            raise t.error("transform holds NaN or infinity")
        m = step @ m
    if abs(np.linalg.det(m[:3, :3])) < 1e-300:
        raise table.error("transform is singular", key)
    return m


# ---- Sections ------------------------------------------------------------------------


def _camera(data: Any, film: _Table, source: str | None) -> PerspectiveCamera:
    t = _Table(data, "camera", source)
    kind = t.string("type", "perspective")
    if kind not in ("perspective", "thinlens"):
        raise t.error(
            f"unknown camera type {kind!r} (use perspective or thinlens)", "type"
        )
    resolution = film.get("resolution", [512, 512])
    if (
        not isinstance(resolution, list)
        or len(resolution) != 2
        or not all(isinstance(r, int) and not isinstance(r, bool) for r in resolution)
        or min(resolution) <= 0
    ):
        raise film.error(
            f"expected two positive integers, got {resolution!r}", "resolution"
        )
    fov = t.number("fov", 45.0)
    fov_axis = t.string("fov_axis", "smaller")
    lens_radius = t.number("lens_radius", 0.0)
    focus = t.get("focus_distance")
    if focus is not None:
        focus = t.number("focus_distance")
    try:
        if t.has("matrix"):
            m = _transform({"matrix": t.get("matrix")}, t, "matrix")
            cam = PerspectiveCamera.from_matrix(
                m,
                fov=fov,
                fov_axis=fov_axis,
                resolution=(resolution[0], resolution[1]),
                lens_radius=lens_radius,
                focus_distance=focus,
            )
        else:
            cam = PerspectiveCamera(
                eye=t.vector("eye", default=[0.0, 0.0, 0.0]),
                look_at=t.vector("look_at", default=[0.0, 0.0, -1.0]),
                up=t.vector("up", default=[0.0, 1.0, 0.0]),
                fov=fov,
                fov_axis=fov_axis,
                resolution=(resolution[0], resolution[1]),
                lens_radius=lens_radius,
                focus_distance=focus,
            )
    except LuxelError as err:
        raise LuxelError(
            err.problem, file=source, element=err.element or "camera"
        ) from None
    t.done()
    return cam


def _material(name: str, data: Any, base_dir: Path, source: str | None) -> MaterialEntry:
    t = _Table(data, f"materials.{name}", source)
    kind = t.string("type")
    texture = None
    if t.has("texture"):
        path = _resolve(base_dir, t.string("texture"), t, "texture")
        texture = ImageTexture.from_file(path, srgb=t.boolean("texture_srgb", True))
        scale = t.vector("texture_scale", 2, (1.0, 1.0))
        offset = t.vector("texture_offset", 2, (0.0, 0.0))
        try:
            texture = replace(texture, uv_scale=scale, uv_offset=offset)
        except LuxelError as err:
            raise LuxelError(err.problem, file=source, element=t.element) from None
    bump = None
    if t.has("bump"):
        path = _resolve(base_dir, t.string("bump"), t, "bump")
        source_kind = t.string("bump_source", "height")
        if source_kind not in ("height", "derivative", "normal_map"):
            raise LuxelError(
                "bump_source must be height, derivative or normal_map, got "
                f"{source_kind!r}",
                file=source,
                element=t.element,
            )
        rgb = read_image(path, srgb=False)
        # Heights: the grey level (mean of RGB); derivative maps: R and G (luxel bake);
        # normal maps: 0.5 n + 0.5 in RGB, plain data (OpenGL's +y = +v).
        if source_kind == "height":
            texels = rgb.mean(axis=2)
        elif source_kind == "derivative":
            texels = rgb[..., :2]
        else:
            texels = 2.0 * rgb - 1.0
        try:
            bump = BumpMap(
                texels,
                scale=t.number(
                    "bump_scale", 1.0 if source_kind == "normal_map" else 0.05
                ),
                filter=t.string("bump_filter", "bilinear"),
                uv_scale=t.vector("bump_uv_scale", 2, (1.0, 1.0)),
                uv_offset=t.vector("bump_uv_offset", 2, (0.0, 0.0)),
                method=t.string("bump_method", "surface"),
            )
        except LuxelError as err:
            raise LuxelError(f"{err.problem} ({path.name})", file=source,
                             element=t.element) from None  # fmt: skip
    fields = t.rest()
    if kind not in MATERIALS:
        make_material(kind, fields, file=source, element=t.element)  # names the types
    textures = {}
    for key in [k for k, v in fields.items() if isinstance(v, dict)]:
        textures[key] = _param_texture(kind, key, fields.pop(key), base_dir, t)
    material = make_material(kind, fields, file=source, element=t.element)
    return MaterialEntry(material, texture, bump, textures)


def _param_texture(kind: str, key: str, data: Any, base_dir: Path, owner: _Table):
    """The texture a material parameter is given as: ``{ texture = "file.png", srgb,
    scale, offset }`` (an image) or ``{ checkerboard = [c0, c1], cells = [nu, nv] }``
    (procedural); only parameters the material declares texturable may be."""
    where = f"{owner.element}.{key}"
    plugin = MATERIALS[kind]
    if key not in plugin.layout or not plugin.layout[key].texturable:
        valid = ", ".join(p.name for p in plugin.layout.texturable)
        raise LuxelError(
            f"{key!r} cannot be a texture for material type {kind!r} "
            f"(texturable: {valid or 'none'})",
            file=owner.source,
            element=where,
        )
    t = _Table(data, where, owner.source)
    try:
        if t.has("texture"):
            path = _resolve(base_dir, t.string("texture"), t, "texture")
            # Colours are sRGB-encoded in 8-bit files; other parameters are plain data.
            srgb = t.boolean("srgb", plugin.layout[key].size == 3)
            tex = ImageTexture.from_file(path, srgb=srgb)
        elif t.has("checkerboard"):
            colors = t.require("checkerboard")
            if not isinstance(colors, list) or len(colors) != 2:
                raise t.error("must be two colours", "checkerboard")
            cells = t.vector("cells", 2, (2.0, 2.0))
            pair = [c if isinstance(c, list) else [c, c, c] for c in colors]
            try:
                tex = checkerboard_texture(pair[0], pair[1], cells[0], cells[1])
            except ValueError as err:
                raise t.error(str(err)) from None
        else:
            raise t.error("give 'texture' (an image file) or 'checkerboard'")
        tex = replace(
            tex,
            uv_scale=t.vector("scale", 2, (1.0, 1.0)),
            uv_offset=t.vector("offset", 2, (0.0, 0.0)),
        )
    except LuxelError as err:
        if err.file is not None:
            raise
        raise LuxelError(err.problem, file=owner.source, element=where) from None
    t.done()
    return tex


_SHAPE_TYPES = ("rectangle", "cube", "sphere", "mesh")


def _shapes(
    index: int, data: Any, scene: Scene, base_dir: Path, source: str | None
) -> list[Shape]:
    t = _Table(data, f"shapes[{index}]", source)
    name = t.string("name", f"shape{index}")
    t.element = f"shape {name!r}"
    kind = t.string("type")
    if kind not in _SHAPE_TYPES:
        raise t.error(
            f"unknown shape type {kind!r} (use {', '.join(_SHAPE_TYPES)})", "type"
        )
    m = _transform(t.get("transform"), t)
    emission = t.vector("emission") if t.has("emission") else None
    if emission is not None and min(emission) < 0.0:
        raise t.error("emission must be non-negative", "emission")
    common = dict(
        emission=emission,
        emission_scale=t.number("emission_scale", 1.0),
        twosided=t.boolean("twosided", False),
        flip_normals=t.boolean("flip_normals", False),
    )
    material = t.get("material")
    if material is not None and not isinstance(material, str):
        raise t.error("expected a material name", "material")
    out: list[Shape] = []
    if kind == "sphere":
        center = np.asarray(t.vector("center", default=[0.0, 0.0, 0.0]))
        radius = t.number("radius", 1.0)
        if radius <= 0.0:
            raise t.error("radius must be positive", "radius")
        lin = m[:3, :3]
        # Spheres stay analytic, so only similarity transforms keep them spheres.
        parts = tf.similarity_parts(lin)
        if parts is None or parts[2]:
            raise t.error(
                "a sphere's transform must be a rotation, uniform scale and translation",
                "transform",
            )
        k, rot, _ = parts
        world_center = lin @ center + m[:3, 3]
        out.append(
            Shape(
                name=name,
                material=_need_material(material, t),
                sphere_center=tuple(float(c) for c in world_center),
                sphere_radius=float(radius * k),
                sphere_world_to_object=rot.T.copy(),
                **common,
            )
        )
    elif kind in ("rectangle", "cube"):
        mesh = rectangle() if kind == "rectangle" else cube()
        out.append(
            Shape(
                name=name,
                material=_need_material(material, t),
                mesh=mesh.transformed(m),
                **common,
            )
        )
    else:
        path = _resolve(base_dir, t.string("file"), t, "file")
        for k, part in enumerate(once(("mesh", path), lambda: load_mesh(path))):
            mesh = TriangleMesh(
                part.positions, part.indices, part.normals, part.uvs, part.tangents
            )
            part_material = material
            if part_material is None:
                # The file's own material, as a diffuse base colour (and texture).
                part_material = f"{name}/{part.material.name if part.material else k}"
                if part_material not in scene.materials:
                    color = part.material.base_color if part.material else (0.5, 0.5, 0.5)
                    tex = None
                    if (
                        part.material is not None
                        and part.material.base_color_texels is not None
                    ):
                        tex = ImageTexture(  # as stored: 8-bit codes stay 8-bit
                            part.material.base_color_texels,
                            encoding=part.material.base_color_encoding,  # type: ignore[arg-type]
                        )
                    bump = None
                    if part.material is not None and (
                        part.material.normal_texture is not None
                    ):
                        # glTF normalTexture: a tangent-space normal map (MikkTSpace
                        # tangents where the file supplies none, as glTF asks).
                        bump = BumpMap(
                            part.material.normal_texture,
                            scale=part.material.normal_scale,
                        )
                    scene.materials[part_material] = MaterialEntry.textured(
                        Diffuse(reflectance=tuple(min(1.0, max(0.0, c)) for c in color)),
                        bump,
                        reflectance=tex,
                    )
            part_common = dict(common)
            if (
                emission is None
                and part.material is not None
                and max(part.material.emission) > 0.0
            ):
                # The file's emitters (OBJ Ke, glTF emissiveFactor) become area lights.
                part_common["emission"] = tuple(float(c) for c in part.material.emission)
            out.append(
                Shape(
                    name=f"{name}/{part.name}",
                    material=part_material,
                    mesh=mesh.transformed(m),
                    **part_common,
                )
            )
    t.done()
    return out


def _need_material(material: str | None, t: _Table) -> str:
    if material is None:
        raise t.error("missing required key", "material")
    return material


def _light(index: int, data: Any, base_dir: Path, source: str | None) -> Any:
    t = _Table(data, f"lights[{index}]", source)
    kind = t.string("type")
    try:
        if kind == "envmap":
            # Its image is a file beside the scene and its transform a matrix: read
            # here. Every other light is its class built from the table's keys.
            path = _resolve(base_dir, t.string("file"), t, "file")
            m = _transform(t.get("transform"), t)
            light = ImageEnvironment(
                image=read_image(path, srgb=True),
                scale=t.number("scale", 1.0),
                to_world=m[:3, :3].copy(),
            )
        else:
            # Area lights are emitting shapes ("emission" on a shape), not entries here.
            kinds = [p.name for p in LIGHTS if p.traits.get("role") != "area"]
            light = LIGHTS.make(kind, t.rest(), names=kinds, element=t.element)
    except LuxelError as err:
        if err.file is None:
            raise LuxelError(
                err.problem, file=source, element=err.element or t.element
            ) from None
        raise
    t.done()
    return light


# The TOML tokens that matter for nesting: strings and comments (whose brackets do not
# count) and the brackets themselves; everything else is skipped by finditer.
_NESTING_TOKENS = re.compile(
    r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:\\.|[^"\\\n])*"|\'[^\'\n]*\'|#[^\n]*|[\[\]{}]'
)


def _check_nesting(text: str, path: Path) -> None:
    """Refuse arrays and inline tables nested deeper than ``MAX_NESTING`` before
    ``tomllib``, which recurses once per level, reads them."""
    depth = 0
    for m in _NESTING_TOKENS.finditer(text):
        c = m.group()
        if c in "[{":
            depth += 1
            if depth > MAX_NESTING:
                line = text.count("\n", 0, m.start()) + 1
                raise LuxelError(
                    f"arrays or tables nested more than {MAX_NESTING} deep",
                    file=path,
                    element=f"line {line}",
                )
        elif c in "]}":
            depth = max(depth - 1, 0)


def scene_from_dict(
    data: Mapping[str, Any], *, base_dir: str | Path = ".", source: str | None = None
) -> Scene:
    """Build a :class:`Scene` from the native format's structure (parsed TOML or a dict).

    Parameters
    ----------
    data : mapping
        The scene, as documented in ``docs/scene-format.md``.
    base_dir : path
        Directory that relative file names (meshes, textures) are resolved against.
    source : str, optional
        File name used in error messages.
    """
    base_dir = Path(base_dir)
    root = _Table(data, "scene", source)
    film = _Table(root.get("film", {}), "film", source)
    camera = _camera(root.get("camera", {}), film, source)
    filt = film.get("filter", "tent")
    if isinstance(filt, str):
        filt = {"type": filt}
    ft = _Table(filt, "film.filter", source)
    filter_obj = make_filter(
        ft.string("type"), ft.rest(), file=source, element=ft.element
    )
    ft.done()
    settings = RenderSettings(exposure=film.number("exposure", 0.0))
    film.done()

    sampler = _Table(root.get("sampler", {}), "sampler", source)
    settings.sampler = sampler.string("type", "independent")
    if settings.sampler not in SAMPLERS:
        raise sampler.error(
            f"unknown sampler {settings.sampler!r} (use {', '.join(SAMPLERS)})", "type"
        )
    settings.spp = sampler.integer("spp", 16)
    if settings.spp <= 0:
        raise sampler.error("spp must be positive", "spp")
    settings.seed = sampler.integer("seed", 0)
    sampler.done()

    integ = _Table(root.get("integrator", {}), "integrator", source)
    settings.integrator = integ.string("type", "path")
    if settings.integrator not in INTEGRATORS:
        raise integ.error(
            f"unknown integrator {settings.integrator!r} (use {', '.join(INTEGRATORS)})",
            "type",
        )
    settings.light_sampler = integ.string("light_sampler", "bvh")
    if settings.light_sampler not in LIGHT_SAMPLERS:
        raise integ.error(
            f"unknown light sampler {settings.light_sampler!r} "
            f"(use {', '.join(LIGHT_SAMPLERS)})",
            "light_sampler",
        )
    options = integ.rest()
    known = INTEGRATORS[settings.integrator].OPTIONS
    for key, value in options.items():
        if key not in known:
            valid = ", ".join(["type", *known.names])
            raise integ.error(f"unknown key {key!r} (valid here: {valid})")
        try:
            # Each option's own type and rule, so the file and key are named; rules
            # between options are checked when the render resolves them.
            options[key] = known[key].validate(value)
        except (TypeError, ValueError) as err:
            raise integ.error(str(err), key) from None
    settings.integrator_options = options
    integ.done()

    scene = Scene(camera=camera, filter=filter_obj, settings=settings, source=source)
    materials = root.get("materials", {})
    if not isinstance(materials, Mapping):
        raise root.error("expected a table of named materials", "materials")
    for name, mdata in materials.items():
        scene.materials[name] = _material(name, mdata, base_dir, source)
    shapes = root.get("shapes", [])
    if not isinstance(shapes, list):
        raise root.error("expected an array of tables ([[shapes]])", "shapes")
    for i, sdata in enumerate(shapes):
        scene.shapes.extend(_shapes(i, sdata, scene, base_dir, source))
    lights = root.get("lights", [])
    if not isinstance(lights, list):
        raise root.error("expected an array of tables ([[lights]])", "lights")
    for i, ldata in enumerate(lights):
        scene.lights.append(_light(i, ldata, base_dir, source))
    root.done()
    if not scene.shapes and not scene.lights:
        raise LuxelError("the scene is empty (no shapes, no lights)", file=source)
    return scene
