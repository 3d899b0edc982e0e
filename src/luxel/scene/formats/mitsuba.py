"""Mitsuba 3 XML scenes (``luxel render scene.xml -D spp=64``).

:func:`load_mitsuba` reads a Mitsuba 3 scene file into a
:class:`~luxel.scene.model.Scene`.
Every element and parameter is checked: an unknown plugin, parameter or value is a
:class:`~luxel.errors.LuxelError` naming the file, the line and the element
(``scene.xml: line 27: bsdf 'LeftWallBSDF' (diffuse): unknown parameter 'reflectanse'``);
what luxel can only approximate gives a one-line :class:`~luxel.errors.LuxelWarning`
saying what was substituted.

Sections
    1. Reading XML: line numbers, ``<include>``, ``<default>`` and ``$name``.
    2. Values: property tags and transforms.
    3. Plugins: parsed nodes, ``<ref>``, parameter bookkeeping.
    4. Sensor, film, sampler, integrator.
    5. BSDFs and textures.
    6. Shapes and emitters.
    7. :func:`load_mitsuba`.

Structure
    ``<scene version="3.x">`` (2.x is accepted; 0.x files use another syntax and are
    rejected). ``<default name value>`` declares a parameter; ``defines`` (``-D``)
    override them, and ``$name`` is replaced in every attribute value. A define that is
    neither a default nor used as ``$name`` is an error listing the defaults.
    ``<include filename>`` inlines another scene file's children. ``<ref id>`` refers
    to a BSDF or texture declared anywhere with that ``id``. Relative file names are
    resolved as Mitsuba's file resolver does: against the folders ``<path value>``
    elements name (relative to their file; the latest first, for what follows them),
    then the scene file's folder; luxel also tries the including file's folder.

Properties
    ``float integer boolean string`` (``value``), ``rgb`` (``"r, g, b"``, ``"r g b"`` or
    one value), ``spectrum`` (one value: uniform; ``"400:0.1, 500:0.2"``: converted by
    :func:`luxel.util.spectrum.spectrum_to_rgb`, with a warning), ``point``/``vector``
    (``value`` or ``x y z``), ``transform``: ``lookat`` (origin target up),
    ``translate`` (x y z or value), ``rotate`` (axis, value or x y z, and angle in
    degrees), ``scale`` (value, or x y z), ``matrix`` (16 values, row-major). Operations
    compose in document order, each applied after the previous: M = op_k ... op_1.

Plugins
    =================  ===================================================================
    element            types (what luxel builds)
    =================  ===================================================================
    ``sensor``         ``perspective``, ``thinlens`` (fov, fov_axis, focal_length,
                       aperture_radius, focus_distance, to_world) -> PerspectiveCamera
    ``film``           ``hdrfilm`` (width 768, height 576, rfilter)
    ``rfilter``        ``box`` (radius 0.5), ``tent`` (radius 1), ``gaussian`` (stddev
                       0.5, radius 4 stddev, the default); others: Gaussian, warned
    ``sampler``        ``independent``, ``stratified``; ``multijitter`` -> stratified;
                       ``orthogonal``, ``ldsampler``, ``sobol`` -> sobol (sample_count 4,
                       seed 0)
    ``integrator``     ``path`` (max_depth, rr_depth), ``direct``, ``depth``, ``aov`` with
                       one ``depth``, ``sh_normal``/``geo_normal`` or ``albedo`` output;
                       ``volpath``, ``volpathmis``, ``ptracer``, ``prb`` -> path, warned;
                       ``ao`` (not in Mitsuba 3's core; shading_samples, ray_length)
    ``shape``          ``obj``, ``ply`` (filename, face_normals, flip_tex_coords),
                       ``rectangle``, ``cube``, ``disk``, ``sphere`` (center, radius);
                       ``to_world``, ``flip_normals``; ``serialized`` is rejected
    ``bsdf``           ``diffuse``, ``twosided`` (unwrapped: luxel's reflective materials
                       are two-sided), ``conductor``, ``roughconductor``, ``dielectric``,
                       ``roughdielectric`` (Walter et al.'s rough interface, GGX or
                       Beckmann), ``thindielectric``,
                       ``plastic`` (Mitsuba's model), ``roughplastic`` (Blinn-Phong,
                       warned), ``blendbsdf`` (weight, as luxel's ``mix``: the same
                       mean, other noise),
                       ``bumpmap``/``normalmap``/``mask`` (the nested BSDF, warned)
    ``texture``        ``bitmap`` (filename, raw, filter_type, to_uv scale and offset),
                       ``checkerboard`` (color0, color1, to_uv scale)
    ``emitter``        ``area`` (radiance), ``point`` (intensity, position or to_world),
                       ``spot``, ``constant`` (radiance), ``envmap`` (filename, scale,
                       to_world), ``directional`` (irradiance, direction or to_world)
    =================  ===================================================================

Conventions
    Mitsuba's sensor ``to_world`` is luxel's camera matrix convention
    (:meth:`PerspectiveCamera.from_matrix`), its canonical rectangle, cube and disk are
    luxel's, and its ``envmap`` mapping is luxel's :class:`ImageEnvironment` mapping
    (``u = atan2(x, -z) / 2 pi``, ``v = acos(y) / pi``, row 0 up), so all three convert
    unchanged. Mitsuba looks textures up with ``v = 0`` at the image top, luxel at the
    bottom: imported uvs become ``(u, 1 - v)`` (an OBJ read with Mitsuba's default
    ``flip_tex_coords = true`` therefore keeps its file uvs), and checkerboards are
    built upside down, so every texel lands where Mitsuba puts it.
"""

from __future__ import annotations

import math
import re
import xml.parsers.expat
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

import numpy as np

from luxel.cameras import PerspectiveCamera
from luxel.errors import LuxelError, warn
from luxel.film.filters import BoxFilter, GaussianFilter, TentFilter
from luxel.io.access import admit, once, resolved
from luxel.io.images import read_image
from luxel.io.meshes import load_mesh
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
from luxel.scene.formats.mitsuba_data import MITSUBA_CONDUCTORS
from luxel.scene.model import MaterialEntry, RenderSettings, Scene, Shape
from luxel.shapes.mesh import TriangleMesh, cube, disk, rectangle
from luxel.textures import ImageTexture
from luxel.util import transform as tf
from luxel.util.limits import MAX_INCLUDES, MAX_NESTING

__all__ = ["load_mitsuba"]

RGB = tuple[float, float, float]

# Mitsuba's hdrfilm defaults (plugin reference, "hdrfilm").
_DEFAULT_RESOLUTION = (768, 576)
# Mitsuba's samplers default to 4 samples per pixel (plugin reference, "independent").
_DEFAULT_SPP = 4
# 35 mm film diagonal in mm: Mitsuba converts ``focal_length`` to a diagonal fov.
_FILM_DIAGONAL_MM = math.sqrt(36.0**2 + 24.0**2)
# Blinn exponent standing in for a smooth (delta) plastic coating.
_SMOOTH_PLASTIC_EXPONENT = 1000.0
# Mitsuba's plastic default interior IOR (polypropylene).
_PLASTIC_IOR = 1.49

_PROPERTY_TAGS = (
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "spectrum",
    "point",
    "vector",
    "transform",
)
_PLUGIN_TAGS = (
    "bsdf",
    "texture",
    "emitter",
    "shape",
    "sensor",
    "film",
    "sampler",
    "rfilter",
    "integrator",
    "medium",
    "phase",
    "volume",
)
_PARAM_RE = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*)")


# ---- 1. Reading XML ------------------------------------------------------------------


@dataclass
class _Where:
    """Where an element was written."""

    file: str
    line: int


class _Reader:
    """Parses XML files with expat, remembering each element's file and line."""

    def __init__(self) -> None:
        self.where: dict[int, _Where] = {}

    def parse(self, path: Path, *, file: str, at: _Where | None = None) -> ET.Element:
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            if at is None:
                raise LuxelError("file not found", file=file) from None
            raise _error(at, f"file not found: {path}") from None
        except OSError as err:
            raise LuxelError(f"cannot read file ({err.strerror})", file=file) from None
        builder = ET.TreeBuilder()
        parser = xml.parsers.expat.ParserCreate()
        depth = 0

        def start(tag: str, attrs: dict[str, str]) -> None:
            nonlocal depth
            depth += 1
            if depth > MAX_NESTING:  # the loader recurses per level: bound it here
                raise LuxelError(
                    f"elements nested more than {MAX_NESTING} deep",
                    file=file,
                    element=f"line {parser.CurrentLineNumber}",
                )
            elem = builder.start(tag, attrs)
            self.where[id(elem)] = _Where(file, parser.CurrentLineNumber)

        def end(tag: str) -> None:
            nonlocal depth
            depth -= 1
            builder.end(tag)

        parser.StartElementHandler = start
        parser.EndElementHandler = end
        try:
            parser.Parse(data, True)
        except (LookupError, ValueError) as err:  # an unknown or unusable encoding
            raise LuxelError(f"malformed XML: {err}", file=file) from None
        except xml.parsers.expat.ExpatError as err:
            raise LuxelError(
                f"malformed XML: {xml.parsers.expat.errors.messages[err.code]}",
                file=file,
                element=f"line {err.lineno}",
            ) from None
        return builder.close()


def _error(at: _Where | None, problem: str, element: str | None = None) -> LuxelError:
    if at is None:
        return LuxelError(problem, element=element)
    where = f"line {at.line}" if element is None else f"line {at.line}: {element}"
    return LuxelError(problem, file=at.file, element=where)


def _warn(at: _Where, problem: str, element: str | None = None) -> None:
    where = f"line {at.line}" if element is None else f"line {at.line}: {element}"
    warn(problem, file=at.file, element=where)


# ---- 2. Values ----------------------------------------------------------------------


@dataclass
class _Spectrum:
    """A spectrum as written: (wavelength nm, value) pairs."""

    wavelengths: tuple[float, ...]
    values: tuple[float, ...]


@dataclass
class _Prop:
    kind: str  # the property tag
    value: Any
    at: _Where


def _floats(text: str, at: _Where, what: str) -> list[float]:
    parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise _error(at, f"{what}: expected numbers, got {text!r}") from None
    if any(not math.isfinite(v) for v in values):
        raise _error(at, f"{what}: NaN or infinity in {text!r}")
    return values


def _vec3(elem: ET.Element, at: _Where, what: str, default: float = 0.0) -> np.ndarray:
    """``value="x y z"`` or ``x= y= z=`` attributes (missing ones take ``default``)."""
    if "value" in elem.attrib:
        v = _floats(elem.attrib["value"], at, what)
        if len(v) == 1:
            v = v * 3
        if len(v) != 3:
            raise _error(at, f"{what}: expected 3 numbers, got {elem.attrib['value']!r}")
        return np.asarray(v)
    out = []
    for key in ("x", "y", "z"):
        text = elem.attrib.get(key)
        out.append(default if text is None else _floats(text, at, f"{what}.{key}")[0])
    return np.asarray(out)


def _lookat(origin: np.ndarray, target: np.ndarray, up: np.ndarray | None) -> np.ndarray:
    """Mitsuba's ``Transform4f::look_at``: columns (left, up, forward, origin)."""
    d = target - origin
    d = d / np.linalg.norm(d)
    if up is None or np.linalg.norm(np.cross(up, d)) < 1e-9:
        # Any up perpendicular to the view (Mitsuba's coordinate_system).
        up = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    left = np.cross(up, d)
    left /= np.linalg.norm(left)
    new_up = np.cross(d, left)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = left, new_up, d, origin
    return m


def _transform(elem: ET.Element, where: Callable[[ET.Element], _Where]) -> np.ndarray:
    """A ``<transform>``'s operations composed in document order: M = op_k ... op_1."""
    m = np.eye(4)
    for op in elem:
        at = where(op)
        tag = op.tag
        if tag == "translate":
            step = tf.translate(_vec3(op, at, "translate"))
        elif tag == "scale":
            step = tf.scale(_vec3(op, at, "scale", default=1.0))
        elif tag == "rotate":
            if "angle" not in op.attrib:
                raise _error(at, "rotate: missing 'angle'")
            angle = _floats(op.attrib["angle"], at, "rotate.angle")[0]
            if "axis" in op.attrib:
                axis = np.asarray(_floats(op.attrib["axis"], at, "rotate.axis"))
            else:
                axis = _vec3(op, at, "rotate")
            if axis.shape != (3,) or np.linalg.norm(axis) == 0.0:
                raise _error(at, "rotate: the axis must be 3 numbers, not all zero")
            step = tf.rotate(angle, axis)
        elif tag == "matrix":
            v = _floats(op.attrib.get("value", ""), at, "matrix")
            if len(v) == 9:
                step = np.eye(4)
                step[:3, :3] = np.reshape(v, (3, 3))
            elif len(v) == 16:
                step = np.reshape(np.asarray(v), (4, 4))
            else:
                raise _error(at, f"matrix: expected 16 numbers (row-major), got {len(v)}")
        elif tag == "lookat":
            try:
                origin = np.asarray(_floats(op.attrib["origin"], at, "lookat.origin"))
                target = np.asarray(_floats(op.attrib["target"], at, "lookat.target"))
            except KeyError as err:
                raise _error(at, f"lookat: missing {err.args[0]!r}") from None
            up = op.attrib.get("up")
            upv = None if up is None else np.asarray(_floats(up, at, "lookat.up"))
            if (
                origin.shape != (3,)
                or target.shape != (3,)
                or (upv is not None and upv.shape != (3,))
            ):
                raise _error(at, "lookat: origin, target and up take 3 numbers each")
            if np.allclose(origin, target):
                raise _error(at, "lookat: origin and target coincide")
            step = _lookat(origin, target, upv)
        else:
            raise _error(
                at,
                f"unknown transform operation <{tag}> (use translate, rotate, scale, "
                "matrix, lookat)",
            )
        m = step @ m
    return m


def _property(elem: ET.Element, where: Callable[[ET.Element], _Where]) -> _Prop:
    at = where(elem)
    kind = elem.tag
    name = elem.attrib.get("name")
    what = f"{kind} {name!r}"
    if kind == "transform":
        return _Prop(kind, _transform(elem, where), at)
    if kind in ("point", "vector"):
        return _Prop(kind, _vec3(elem, at, what), at)
    if kind == "spectrum" and "filename" in elem.attrib:
        raise _error(at, f"{what}: spectra from files are not supported")
    if "value" not in elem.attrib:
        raise _error(at, f"{what}: missing 'value'")
    text = elem.attrib["value"]
    if kind == "string":
        return _Prop(kind, text, at)
    if kind == "boolean":
        low = text.strip().lower()
        if low not in ("true", "false"):
            raise _error(at, f"{what}: expected true or false, got {text!r}")
        return _Prop(kind, low == "true", at)
    if kind == "integer":
        try:
            return _Prop(kind, int(text.strip()), at)
        except ValueError:
            raise _error(at, f"{what}: expected an integer, got {text!r}") from None
    if kind == "float":
        v = _floats(text, at, what)
        if len(v) != 1:
            raise _error(at, f"{what}: expected one number, got {text!r}")
        return _Prop(kind, v[0], at)
    if kind == "rgb":
        v = _floats(text, at, what)
        if len(v) == 1:
            v = v * 3
        if len(v) != 3:
            raise _error(at, f"{what}: expected 1 or 3 numbers, got {text!r}")
        return _Prop(kind, (v[0], v[1], v[2]), at)
    # spectrum: one value (uniform) or wavelength:value pairs.
    if ":" not in text:
        v = _floats(text, at, what)
        if len(v) != 1:
            raise _error(at, f"{what}: expected one value or 'nm:value' pairs")
        return _Prop(kind, v[0], at)
    lam, val = [], []
    for pair in (p for p in re.split(r"[,\s]+", text.strip()) if p):
        a, _, b = pair.partition(":")
        try:
            lam.append(float(a))
            val.append(float(b))
        except ValueError:
            raise _error(at, f"{what}: bad 'nm:value' pair {pair!r}") from None
    if len(lam) < 2 or any(y <= x for x, y in zip(lam, lam[1:], strict=False)):
        raise _error(at, f"{what}: wavelengths must be at least two, increasing")
    return _Prop(kind, _Spectrum(tuple(lam), tuple(val)), at)


# ---- 3. Plugins ---------------------------------------------------------------------


@dataclass(eq=False)
class _Node:
    """A plugin element: its properties and nested plugins (or references)."""

    tag: str
    type: str
    id: str | None
    name: str | None
    at: _Where
    props: dict[str, _Prop] = field(default_factory=dict)
    children: list[_Node | _Ref] = field(default_factory=list)

    @property
    def label(self) -> str:
        ident = f" {self.id!r}" if self.id else ""
        return f"{self.tag}{ident} ({self.type})"

    def error(self, problem: str, at: _Where | None = None) -> LuxelError:
        return _error(at or self.at, problem, self.label)

    def warn(self, problem: str) -> None:
        _warn(self.at, problem, self.label)


@dataclass(eq=False)
class _Ref:
    id: str
    name: str | None
    at: _Where


class _Params:
    """A plugin's parameters, checked off as they are read; leftovers are errors."""

    def __init__(self, node: _Node, ids: dict[str, _Node]) -> None:
        self.node = node
        self.ids = ids
        self.used: set[str] = set()
        self.used_children: set[int] = set()

    def error(self, problem: str, name: str | None = None) -> LuxelError:
        prop = self.node.props.get(name) if name else None
        at = prop.at if prop is not None else None
        what = f"parameter {name!r}: {problem}" if name else problem
        return self.node.error(what, at)

    def has(self, name: str) -> bool:
        return name in self.node.props or self._named_child(name) is not None

    def _get(self, name: str, kinds: tuple[str, ...]) -> _Prop | None:
        prop = self.node.props.get(name)
        if prop is None:
            return None
        self.used.add(name)
        if prop.kind not in kinds:
            raise self.error(f"expected {' or '.join(kinds)}, got <{prop.kind}>", name)
        return prop

    def float(self, name: str, default: float | None = None) -> float:
        prop = self._get(name, ("float", "integer"))
        if prop is None:
            if default is None:
                raise self.error("missing", name)
            return default
        return float(prop.value)

    def integer(self, name: str, default: int) -> int:
        prop = self._get(name, ("integer",))
        return default if prop is None else int(prop.value)

    def boolean(self, name: str, default: bool) -> bool:
        prop = self._get(name, ("boolean",))
        return default if prop is None else bool(prop.value)

    def string(self, name: str, default: str | None = None) -> str:
        prop = self._get(name, ("string",))
        if prop is None:
            if default is None:
                raise self.error("missing", name)
            return default
        return str(prop.value)

    def point(self, name: str) -> np.ndarray | None:
        prop = self._get(name, ("point", "vector"))
        return None if prop is None else np.asarray(prop.value, dtype=np.float64)

    def transform(self, name: str = "to_world") -> np.ndarray:
        prop = self._get(name, ("transform",))
        return np.eye(4) if prop is None else prop.value

    def color(self, name: str, default: float | RGB, *, kind: str = "reflectance") -> RGB:
        """An ``rgb``, ``spectrum`` or ``float`` parameter as linear RGB."""
        if self._named_child(name) is not None:
            raise self.error("a texture is not supported here, only a colour", name)
        prop = self._get(name, ("rgb", "spectrum", "float", "integer"))
        if prop is None:
            if isinstance(default, tuple):
                return default
            return (float(default),) * 3
        if prop.kind == "rgb":
            return prop.value
        value = prop.value
        if isinstance(value, _Spectrum):
            return _spectrum_rgb(value, kind, self.node, prop.at, name)
        return (float(value),) * 3

    def color_or_texture(
        self, name: str, default: float | RGB, loader: _Loader
    ) -> tuple[RGB, ImageTexture | None]:
        child = self._named_child(name)
        if child is None:
            return self.color(name, default), None
        return (0.5, 0.5, 0.5), loader.texture(child)

    def _named_child(self, name: str) -> _Node | None:
        for i, child in enumerate(self.node.children):
            if child.name == name:
                self.used_children.add(i)
                return self.resolve(child)
        return None

    def resolve(self, child: _Node | _Ref) -> _Node:
        if isinstance(child, _Ref):
            target = self.ids.get(child.id)
            if target is None:
                known = ", ".join(sorted(self.ids)) or "none"
                raise _error(
                    child.at, f"<ref id={child.id!r}>: no such id (known: {known})"
                )
            return target
        return child

    def children(self, tag: str) -> list[_Node]:
        """The unnamed (or any-named) nested plugins with this tag, refs resolved."""
        out = []
        for i, child in enumerate(self.node.children):
            if i in self.used_children:
                continue
            node = self.resolve(child)
            if node.tag == tag:
                self.used_children.add(i)
                out.append(node)
        return out

    def child(self, tag: str) -> _Node | None:
        found = self.children(tag)
        if len(found) > 1:
            raise self.node.error(f"more than one nested {tag}", found[1].at)
        return found[0] if found else None

    def ignore(self, *names: str) -> None:
        """Parameters that do not change luxel's image (output formats and the like)."""
        self.used.update(names)

    def warn_ignored(self, *names: str) -> None:
        for name in names:
            if name in self.node.props:
                self.used.add(name)
                self.node.warn(f"parameter {name!r} is ignored by luxel")

    def done(self) -> None:
        unknown = [n for n in self.node.props if n not in self.used]
        if unknown:
            raise self.node.error(
                f"unknown parameter {unknown[0]!r}", self.node.props[unknown[0]].at
            )
        for i, child in enumerate(self.node.children):
            if i not in self.used_children:
                node = self.resolve(child)
                what = f"<{node.tag}>" + (f" {child.name!r}" if child.name else "")
                raise self.node.error(f"unexpected nested {what}", child.at)


def _spectrum_rgb(spec: _Spectrum, kind: str, node: _Node, at: _Where, name: str) -> RGB:
    try:
        from luxel.util.spectrum import spectrum_to_rgb
    except ImportError:
        raise _error(
            at, f"parameter {name!r}: spectra need luxel.util.spectrum", node.label
        ) from None
    rgb = spectrum_to_rgb(
        np.asarray(spec.wavelengths), np.asarray(spec.values), kind=kind
    )
    out = (float(rgb[0]), float(rgb[1]), float(rgb[2]))
    _warn(
        at,
        f"parameter {name!r}: spectrum converted to RGB {_fmt(out)} (luxel renders RGB)",
        node.label,
    )
    return out


def _fmt(v: Any) -> str:
    return "(" + ", ".join(f"{float(x):.4g}" for x in v) + ")"


# ---- 4-6. The scene's plugins --------------------------------------------------------


class _Loader:
    def __init__(self, path: Path, defines: dict[str, str] | None) -> None:
        self.path = path
        self.source = str(path)
        self.base_dir = path.parent
        self.search: list[Path] = []  # <path> folders, in the order declared
        self.includes = 0  # read so far, repeats counted
        self.reader = _Reader()
        self.defines = dict(defines or {})
        self.ids: dict[str, _Node] = {}
        self.materials: dict[str, MaterialEntry] = {}
        self.material_names: dict[int, str] = {}
        self.textures: dict[int, ImageTexture] = {}
        self._open_bsdfs: list[_Node] = []  # the BSDFs being read, outermost first

    def where(self, elem: ET.Element) -> _Where:
        return self.reader.where.get(id(elem), _Where(self.source, 0))

    # -- reading: includes, defaults, substitution --

    def read(self) -> ET.Element:
        root = self.reader.parse(self.path, file=self.source)
        self._check_root(root)
        self._expand_includes(root, self.path, [self.path.resolve()])
        self._substitute(root)
        return root

    def _check_root(self, root: ET.Element) -> None:
        at = self.where(root)
        if root.tag != "scene":
            raise _error(at, f"expected <scene> as the root element, got <{root.tag}>")
        version = root.attrib.get("version")
        if version is None:
            raise _error(at, '<scene> needs a version attribute (version="3.0.0")')
        major = version.split(".")[0]
        if not major.isdigit() or int(major) < 2:
            raise _error(
                at,
                f"scene version {version!r} is not supported (luxel reads Mitsuba 2 and "
                "3 scenes; upgrade older files with Mitsuba's converter)",
            )

    def _expand_includes(self, elem: ET.Element, file: Path, stack: list[Path]) -> None:
        out: list[ET.Element] = []
        changed = False
        for child in list(elem):
            if child.tag == "path" and elem.tag == "scene":
                self._search_path(child, file)
                continue  # read here, in document order: it affects what follows
            if child.tag != "include":
                self._expand_includes(child, file, stack)
                out.append(child)
                continue
            changed = True
            at = self.where(child)
            name = child.attrib.get("filename")
            if name is None:
                raise _error(at, "<include> needs a filename")
            path = self._resolve(name, at, file.parent)
            if path in stack:
                chain = [p.name for p in stack[stack.index(path) :]]
                raise _error(at, f"include cycle: {' -> '.join([*chain, path.name])}")
            if len(stack) > 32:
                raise _error(at, "includes nested more than 32 deep")
            self.includes += 1
            if self.includes > MAX_INCLUDES:  # a few lines can include 7^8 files
                raise _error(at, f"more than {MAX_INCLUDES} includes in all")
            inner = self.reader.parse(path, file=str(path), at=at)
            self._check_root(inner)
            self._expand_includes(inner, path, [*stack, path])
            out.extend(inner)
        if changed or len(out) != len(elem):
            for child in list(elem):
                elem.remove(child)
            elem.extend(out)

    def _search_path(self, elem: ET.Element, file: Path) -> None:
        """``<path value="../../common"/>``: a folder searched for the files named
        after it, before the scene's own (Mitsuba's file resolver, to which each
        ``<path>`` is prepended), relative to the file the element is in."""
        at = self.where(elem)
        value = elem.attrib.get("value")
        if value is None:
            raise _error(at, "<path> needs a value (a folder)")
        folder = resolved(file.parent / value, file=at.file, element=f"line {at.line}")
        if not folder.is_dir():
            raise _error(at, f"<path> folder not found: {folder}")
        self.search.append(folder)

    def _substitute(self, root: ET.Element) -> None:
        defaults: dict[str, str] = {}
        used: set[str] = set()
        for elem in root.iter():
            for value in elem.attrib.values():
                used.update(_PARAM_RE.findall(value))
        for elem in root.findall("default"):
            at = self.where(elem)
            if "name" not in elem.attrib or "value" not in elem.attrib:
                raise _error(at, "<default> needs a name and a value")
            defaults[elem.attrib["name"]] = elem.attrib["value"]
        for name in self.defines:
            if name not in defaults and name not in used:
                listed = ", ".join(f"{k}={v}" for k, v in defaults.items()) or "none"
                raise LuxelError(
                    f"unknown parameter {name!r} given with -D (the scene's defaults: "
                    f"{listed})",
                    file=self.source,
                )
        values = {**defaults, **self.defines}
        for elem in root.iter():
            for key, value in elem.attrib.items():
                if "$" not in value:
                    continue

                def replace(m: re.Match[str], elem: ET.Element = elem) -> str:
                    name = m.group(1)
                    if name not in values:
                        listed = ", ".join(sorted(defaults)) or "none"
                        raise _error(
                            self.where(elem),
                            f"${name} is neither a <default> nor given with -D "
                            f"(defaults: {listed})",
                        )
                    return values[name]

                elem.attrib[key] = _PARAM_RE.sub(replace, value)

    def _resolve(self, name: str, at: _Where, *also: Path) -> Path:
        # Mitsuba's file resolver: the <path> folders, most recent first, then the
        # scene's folder; luxel also tries the including file's folder.
        for base in (*reversed(self.search), self.base_dir, *also, Path(at.file).parent):
            path = resolved(base / name, file=at.file, element=f"line {at.line}")
            if path.exists():
                return admit(path, file=at.file, element=f"line {at.line}")
        raise _error(at, f"file not found: {(self.base_dir / name).resolve()}")

    # -- plugin nodes --

    def node(self, elem: ET.Element) -> _Node:
        at = self.where(elem)
        extra = sorted(set(elem.attrib) - {"type", "id", "name"})
        if extra:
            raise _error(at, f"<{elem.tag}>: unknown attribute {extra[0]!r}")
        if "type" not in elem.attrib:
            raise _error(at, f"<{elem.tag}> needs a type")
        node = _Node(
            elem.tag,
            elem.attrib["type"],
            elem.attrib.get("id"),
            elem.attrib.get("name"),
            at,
        )
        for child in elem:
            cat = self.where(child)
            if child.tag in _PROPERTY_TAGS and "type" not in child.attrib:
                name = child.attrib.get("name")
                if name is None:
                    raise _error(cat, f"<{child.tag}> needs a name", node.label)
                if name in node.props:
                    raise _error(cat, f"parameter {name!r} given twice", node.label)
                node.props[name] = _property(child, self.where)
            elif child.tag in _PLUGIN_TAGS or child.tag == "spectrum":
                node.children.append(self.node(child))
            elif child.tag == "ref":
                if "id" not in child.attrib:
                    raise _error(cat, "<ref> needs an id", node.label)
                node.children.append(
                    _Ref(child.attrib["id"], child.attrib.get("name"), cat)
                )
            else:
                raise _error(cat, f"unknown element <{child.tag}>", node.label)
        if node.id is not None:
            if node.id in self.ids:
                raise _error(at, f"id {node.id!r} is used twice", node.label)
            self.ids[node.id] = node
        return node

    def params(self, node: _Node) -> _Params:
        return _Params(node, self.ids)

    # -- 4. sensor, film, sampler, integrator --

    def sensor(
        self, node: _Node | None, settings: RenderSettings
    ) -> tuple[PerspectiveCamera, Any]:
        if node is None:
            settings.spp = _DEFAULT_SPP
            filt = GaussianFilter(radius=2.0, sigma=0.5)
            return PerspectiveCamera(resolution=_DEFAULT_RESOLUTION), filt
        p = self.params(node)
        if node.type not in ("perspective", "thinlens"):
            raise node.error(
                f"unknown sensor type {node.type!r} (use perspective, thinlens)"
            )
        film = p.child("film")
        resolution, filt = self.film(film)
        self.sampler(p.child("sampler"), settings)
        if p.has("focal_length"):
            if p.has("fov"):
                raise p.error("give fov or focal_length, not both", "fov")
            text = p.string("focal_length").strip().removesuffix("mm")
            try:
                f_mm = float(text)
            except ValueError:
                raise p.error(
                    "expected millimetres such as '50mm'", "focal_length"
                ) from None
            fov = math.degrees(2.0 * math.atan(_FILM_DIAGONAL_MM / (2.0 * f_mm)))
            fov_axis = "diagonal"
        else:
            fov = p.float("fov", 45.0) if node.type == "perspective" else p.float("fov")
            fov_axis = p.string("fov_axis", "x")
        if fov_axis not in ("x", "y", "diagonal", "smaller", "larger"):
            raise p.error(f"unknown fov_axis {fov_axis!r}", "fov_axis")
        lens_radius, focus = 0.0, None
        if node.type == "thinlens":
            lens_radius = p.float("aperture_radius")
            focus = p.float("focus_distance")
        p.warn_ignored("near_clip", "far_clip", "principal_point_offset_x")
        p.warn_ignored("principal_point_offset_y", "shutter_open", "shutter_close")
        m = p.transform()
        p.done()
        try:
            camera = PerspectiveCamera.from_matrix(
                m,
                fov,
                fov_axis=fov_axis,  # type: ignore[arg-type]
                resolution=resolution,
                lens_radius=lens_radius,
                focus_distance=focus,
            )
        except LuxelError as err:
            raise node.error(f"{err.element or 'camera'}: {err.problem}") from None
        return camera, filt

    def film(self, node: _Node | None) -> tuple[tuple[int, int], Any]:
        if node is None:
            return _DEFAULT_RESOLUTION, GaussianFilter(radius=2.0, sigma=0.5)
        if node.type != "hdrfilm":
            raise node.error(f"unknown film type {node.type!r} (use hdrfilm)")
        p = self.params(node)
        width = p.integer("width", _DEFAULT_RESOLUTION[0])
        height = p.integer("height", _DEFAULT_RESOLUTION[1])
        if width <= 0 or height <= 0:
            raise node.error(f"width and height must be positive, got {width}x{height}")
        p.ignore("file_format", "pixel_format", "component_format", "banner")
        p.warn_ignored("crop_offset_x", "crop_offset_y", "crop_width", "crop_height")
        p.warn_ignored("sample_border", "high_quality_edges", "compensate")
        filt = self.rfilter(p.child("rfilter"))
        p.done()
        return (width, height), filt

    def rfilter(self, node: _Node | None) -> Any:
        if node is None:
            return GaussianFilter(radius=2.0, sigma=0.5)  # hdrfilm's default
        p = self.params(node)
        if node.type == "box":
            filt: Any = BoxFilter(radius=p.float("radius", 0.5))
        elif node.type == "tent":
            filt = TentFilter(radius=p.float("radius", 1.0))
        elif node.type == "gaussian":
            sigma = p.float("stddev", 0.5)
            # Mitsuba's Gaussian: radius 4 stddev, minus its value there (as luxel's).
            filt = GaussianFilter(radius=4.0 * sigma, sigma=sigma)
        elif node.type in ("mitchell", "catmullrom", "lanczos"):
            p.ignore("B", "C", "lobes")
            node.warn(
                "reconstruction filter approximated by a Gaussian (radius 2, stddev 0.5)"
            )
            filt = GaussianFilter(radius=2.0, sigma=0.5)
        else:
            raise node.error(
                f"unknown rfilter type {node.type!r} (use box, tent, gaussian)"
            )
        p.done()
        return filt

    def sampler(self, node: _Node | None, settings: RenderSettings) -> None:
        if node is None:
            settings.spp = _DEFAULT_SPP
            return
        p = self.params(node)
        kinds = {
            "independent": "independent",
            "stratified": "stratified",
            "multijitter": "stratified",
            "orthogonal": "sobol",
            "ldsampler": "sobol",
            "sobol": "sobol",
        }
        if node.type not in kinds:
            raise node.error(
                f"unknown sampler type {node.type!r} (use {', '.join(kinds)})"
            )
        settings.sampler = kinds[node.type]
        settings.spp = p.integer("sample_count", _DEFAULT_SPP)
        if settings.spp <= 0:
            raise p.error("must be positive", "sample_count")
        settings.seed = p.integer("seed", 0)
        if node.type in ("stratified", "multijitter", "orthogonal"):
            if not p.boolean("jitter", True):
                node.warn(
                    "jitter = false is ignored: luxel's samples are always jittered"
                )
        if node.type == "orthogonal":
            p.ignore("strength")
        p.done()

    def integrator(self, node: _Node | None, settings: RenderSettings) -> None:
        if node is None:
            return
        p = self.params(node)
        options: dict[str, Any] = {}
        kind = node.type
        if kind in ("volpath", "volpathmis", "ptracer", "prb", "prb_basic", "prbvolpath"):
            node.warn("rendered with luxel's path tracer (no participating media)")
            p.ignore("samples_per_pass", "timeout")
            kind = "path"
        if kind == "path":
            if p.has("max_depth"):
                options["max_depth"] = p.integer("max_depth", -1)
            if p.has("rr_depth"):
                options["rr_depth"] = p.integer("rr_depth", 5)
            if options.get("max_depth", -1) < -1 or options.get("rr_depth", 1) < 1:
                raise node.error("max_depth must be >= -1 and rr_depth >= 1")
        elif kind == "direct":
            for name in ("emitter_samples", "bsdf_samples", "shading_samples"):
                if p.has(name) and p.integer(name, 1) != 1:
                    node.warn(
                        f"{name} is not supported: luxel's direct takes one light and "
                        "one BSDF sample per camera sample (raise the spp instead)"
                    )
        elif kind == "depth":
            pass
        elif kind == "aov":
            kind, options = self._aov(p)
        elif kind == "ao":
            # Not a Mitsuba 3 core plugin (Mitsuba 0.6 had one): luxel's ``ao``.
            if p.has("shading_samples"):
                options["samples"] = p.integer("shading_samples", 16)
            length = p.float("ray_length", -1.0)
            if length > 0.0:
                options["max_distance"] = length
        else:
            raise node.error(
                f"unknown integrator type {kind!r} (use path, direct, depth, aov, ao, "
                "volpath)"
            )
        if p.boolean("hide_emitters", False):
            node.warn("hide_emitters is not supported: emitters stay visible")
        p.ignore("samples_per_pass", "timeout")
        p.done()
        settings.integrator = kind
        settings.integrator_options = options

    def _aov(self, p: _Params) -> tuple[str, dict[str, Any]]:
        spec = p.string("aovs")
        outputs = [s.split(":")[-1].strip() for s in spec.split(",") if s.strip()]
        simple = {"depth": "depth", "sh_normal": "normal", "geo_normal": "normal"}
        simple["albedo"] = "albedo"
        if len(outputs) != 1 or outputs[0] not in simple or p.children("integrator"):
            raise p.error(
                "luxel renders an aov integrator only with one output, one of "
                f"{', '.join(simple)}, and no nested integrator",
                "aovs",
            )
        kind = simple[outputs[0]]
        # Mitsuba writes normals as they are, in [-1, 1].
        return kind, {"raw": True} if kind == "normal" else {}

    # -- 5. BSDFs and textures --

    def material(self, node: _Node, fallback_name: str) -> str:
        """The name of ``node``'s material in the scene, built once per BSDF."""
        name = self.material_names.get(id(node))
        if name is not None:
            return name
        name = node.id or fallback_name
        base, k = name, 1
        while name in self.materials:
            k += 1
            name = f"{base}#{k}"
        self.materials[name] = self.bsdf(node)
        self.material_names[id(node)] = name
        return name

    def bsdf(self, node: _Node) -> MaterialEntry:
        if node.tag != "bsdf":
            raise node.error(f"expected a bsdf, got <{node.tag}>")
        # BSDFs nest (twosided, bumpmap, mask) and <ref> reaches any of them by id: a
        # BSDF that contains itself, through refs, is a cycle, named here.
        if any(n is node for n in self._open_bsdfs):
            chain = [n.id or n.type for n in self._open_bsdfs] + [node.id or node.type]
            start = next(i for i, n in enumerate(self._open_bsdfs) if n is node)
            raise node.error(f"reference cycle: {' -> '.join(chain[start:])}")
        self._open_bsdfs.append(node)
        try:
            p = self.params(node)
            kind = node.type
            try:
                entry = self._bsdf(node, p, kind)
            except LuxelError as err:
                if err.file is None:
                    raise node.error(err.problem) from None
                raise
            p.done()
        finally:
            self._open_bsdfs.pop()
        return entry

    def _bsdf(self, node: _Node, p: _Params, kind: str) -> MaterialEntry:
        if kind == "diffuse":
            rgb, tex = p.color_or_texture("reflectance", 0.5, self)
            return MaterialEntry.textured(Diffuse(reflectance=rgb), reflectance=tex)
        if kind in ("twosided", "bumpmap", "normalmap", "mask"):
            nested = p.children("bsdf")
            if not nested:
                raise node.error("needs a nested bsdf")
            if kind == "twosided" and len(nested) > 1:
                node.warn("a different back-side BSDF is not supported: using the front")
            if kind in ("bumpmap", "normalmap"):
                p.children("texture")
                p.ignore("scale", "flip_invalid_normals")
                for i, _ in enumerate(node.children):
                    p.used_children.add(i)
                node.warn(f"{kind} ignored: the nested BSDF is used without it")
            if kind == "mask":
                p.children("texture")
                for i, _ in enumerate(node.children):
                    p.used_children.add(i)
                p.ignore("opacity")
                node.warn("opacity mask ignored: the nested BSDF is used fully opaque")
            entry = self.bsdf(nested[0])
            if kind == "twosided" and isinstance(entry.material, Dielectric):
                raise node.error("a twosided dielectric makes no sense")
            return entry
        if kind in ("conductor", "roughconductor"):
            return self._conductor(node, p, kind)
        if kind in ("dielectric", "thindielectric", "roughdielectric"):
            int_ior = self._ior(p, "int_ior", "bk7")
            ext_ior = self._ior(p, "ext_ior", "air")
            refl, refl_tex = p.color_or_texture("specular_reflectance", 1.0, self)
            trans, trans_tex = p.color_or_texture("specular_transmittance", 1.0, self)
            cls = ThinDielectric if kind == "thindielectric" else Dielectric
            rough = self._rough_lobe(p) if kind == "roughdielectric" else {}
            return MaterialEntry.textured(
                cls(
                    int_ior=int_ior,
                    ext_ior=ext_ior,
                    specular_reflectance=refl,
                    specular_transmittance=trans,
                    **rough,
                ),
                specular_reflectance=refl_tex,
                specular_transmittance=trans_tex,
            )
        if kind in ("plastic", "roughplastic"):
            return self._plastic(node, p, kind)
        if kind == "blendbsdf":
            # (1 - weight) f_0 + weight f_1: luxel's mix picks f_1 with probability
            # `weight` at each hit, the same image on average (only the noise differs).
            nested = p.children("bsdf")
            if len(nested) != 2:
                raise node.error(f"a blendbsdf holds two BSDFs, found {len(nested)}")
            base = node.id or "blendbsdf"
            names = tuple(self.material(n, f"{base}.{i}") for i, n in enumerate(nested))
            w, w_tex = p.color_or_texture("weight", 0.5, self)
            if w_tex is not None:
                return MaterialEntry.textured(Mix(materials=names), amount=w_tex)
            return MaterialEntry(Mix(materials=names, amount=min(max(w[0], 0.0), 1.0)))
        raise node.error(
            f"unknown bsdf type {kind!r} (luxel reads diffuse, twosided, conductor, "
            "roughconductor, dielectric, thindielectric, roughdielectric, plastic, "
            "roughplastic, blendbsdf, bumpmap, normalmap, mask)"
        )

    @staticmethod
    def _rough_lobe(p: _Params) -> dict[str, Any]:
        """A rough Mitsuba BSDF's microfacet parameters as luxel's fields: Mitsuba's
        defaults (Beckmann, alpha 0.1) and its separable masking G1 x G1."""
        lobe: dict[str, Any] = {"masking": "separable"}
        distribution = lobe["distribution"] = p.string("distribution", "beckmann")
        if distribution not in ("beckmann", "ggx"):
            raise p.error(f"unknown distribution {distribution!r}", "distribution")
        p.ignore("sample_visible")
        if p.has("alpha_u") or p.has("alpha_v"):
            lobe["alpha_x"] = p.float("alpha_u", 0.1)
            lobe["alpha_y"] = p.float("alpha_v", 0.1)
        else:
            lobe["alpha"] = p.float("alpha", 0.1)
        return lobe

    def _ior(self, p: _Params, name: str, default: str) -> float | str:
        prop = p.node.props.get(name)
        if prop is None:
            return default
        if prop.kind == "string":
            return p.string(name)
        return p.float(name)

    def _conductor(self, node: _Node, p: _Params, kind: str) -> MaterialEntry:
        preset = p.string("material", "none")
        spec, tex = p.color_or_texture("specular_reflectance", 1.0, self)
        eta = p.color("eta", 0.0) if p.has("eta") else None
        k = p.color("k", 0.0) if p.has("k") else None
        lobe = {"distribution": "ggx", "masking": "separable"}
        if kind == "roughconductor":
            lobe = self._rough_lobe(p)
        alpha_x = lobe.get("alpha_x", lobe.get("alpha", 0.0))
        alpha_y = lobe.get("alpha_y", lobe.get("alpha", 0.0))
        if eta is None and k is None and preset == "none":
            # Mitsuba's "none": eta 0, k 1, a perfect mirror.
            if alpha_x == 0.0 and alpha_y == 0.0:
                return MaterialEntry.textured(Mirror(reflectance=spec), reflectance=tex)
            # luxel needs eta > 0; with eta = 1e-4, k = 1, F = 1 to 4 digits.
            eta, k = (1e-4,) * 3, (1.0,) * 3
        if preset != "none" and eta is None:
            # Mitsuba's own RGB values for its named metals (mitsuba_data), so that
            # the colours are Mitsuba's; an eta of 0 (a clamped channel) becomes 1e-4,
            # as for "none".
            if preset not in MITSUBA_CONDUCTORS:
                raise p.error(
                    f"unknown conductor material {preset!r} (Mitsuba 3 has: "
                    f"{', '.join(MITSUBA_CONDUCTORS)}, none; or give eta and k)",
                    "material",
                )
            m_eta, m_k = MITSUBA_CONDUCTORS[preset]
            eta = tuple(max(c, 1e-4) for c in m_eta)
            k = m_k if k is None else k
        if eta is not None and k is None or k is not None and eta is None:
            raise node.error("give both eta and k, or neither")
        return MaterialEntry.textured(
            Conductor(
                eta=eta,
                k=k,
                alpha=alpha_x,
                alpha_x=alpha_x,
                alpha_y=alpha_y,
                specular_reflectance=spec,
                distribution=lobe["distribution"],
                masking=lobe["masking"],
            ),
            specular_reflectance=tex,
        )

    def _plastic(self, node: _Node, p: _Params, kind: str) -> MaterialEntry:
        kd, tex = p.color_or_texture("diffuse_reflectance", 0.5, self)
        int_ior = self._ior(p, "int_ior", "polypropylene")
        ext_ior = self._ior(p, "ext_ior", "air")
        if kind == "plastic":  # Mitsuba's model, exactly (luxel.materials.plastic)
            spec, spec_tex = p.color_or_texture("specular_reflectance", 1.0, self)
            return MaterialEntry.textured(
                Plastic(
                    diffuse_reflectance=kd,
                    specular_reflectance=spec,
                    int_ior=int_ior,
                    ext_ior=ext_ior,
                    nonlinear=p.boolean("nonlinear", False),
                ),
                diffuse_reflectance=tex,
                specular_reflectance=spec_tex,
            )
        spec = p.color("specular_reflectance", 1.0)
        p.ignore("nonlinear", "sample_visible")
        eta = _ior_value(int_ior, _PLASTIC_IOR) / _ior_value(ext_ior, 1.0)
        f0 = ((eta - 1.0) / (eta + 1.0)) ** 2
        ks = tuple(min(1.0, f0 * s) for s in spec)
        kd = tuple(
            max(0.0, min(d * (1.0 - f0), 1.0 - s)) for d, s in zip(kd, ks, strict=True)
        )
        if kind == "roughplastic":
            distribution = p.string("distribution", "beckmann")
            if distribution not in ("beckmann", "ggx"):
                raise p.error(f"unknown distribution {distribution!r}", "distribution")
            alpha = max(p.float("alpha", 0.1), 1e-3)
            # Walter et al. 2007, eq. 33: the Phong exponent matching Beckmann's alpha.
            exponent = 2.0 / (alpha * alpha) - 2.0
        else:
            exponent = _SMOOTH_PLASTIC_EXPONENT
        node.warn(
            f"{kind} approximated by blinn_phong (diffuse={_fmt(kd)}, "
            f"specular={_fmt(ks)}, exponent={exponent:.4g})"
        )
        material = BlinnPhong(diffuse=kd, specular=ks, exponent=max(exponent, 0.0))
        return MaterialEntry.textured(material, diffuse=tex)

    @staticmethod
    def _bitmap_uv(node: _Node, m: np.ndarray):
        """luxel's uv mapping for a bitmap's ``to_uv`` (scale and translation in 2D).

        Mitsuba looks up ``(u', v') = (su u + tu, sv v + tv)`` with v down the image;
        in luxel's v up (``v_l = 1 - v``) that is ``(su u + tu, sv v_l + 1 - sv - tv)``.
        """
        su, sv, tu, tv = float(m[0, 0]), float(m[1, 1]), float(m[0, 3]), float(m[1, 3])
        if abs(m[0, 1]) > 1e-12 or abs(m[1, 0]) > 1e-12:
            node.warn(
                "to_uv rotation or shear ignored on a bitmap (scale and offset kept)"
            )
        return (su, sv), (tu, 1.0 - sv - tv)

    def texture(self, node: _Node) -> ImageTexture:
        if node.tag != "texture":
            raise node.error(f"expected a texture, got <{node.tag}>")
        cached = self.textures.get(id(node))
        if cached is not None:
            return cached
        p = self.params(node)
        if node.type == "bitmap":
            path = self._resolve(p.string("filename"), p.node.props["filename"].at)
            raw = p.boolean("raw", False)
            filter_type = p.string("filter_type", "bilinear")
            if filter_type not in ("bilinear", "nearest"):
                raise p.error("expected bilinear or nearest", "filter_type")
            wrap = p.string("wrap_mode", "repeat")
            if wrap != "repeat":
                node.warn(f"wrap_mode {wrap!r} rendered as 'repeat'")
            uv_scale, uv_offset = self._bitmap_uv(node, p.transform("to_uv"))
            p.ignore("format")
            try:
                tex = ImageTexture.from_file(
                    path,
                    srgb=not raw,
                    filter=filter_type,
                    uv_scale=uv_scale,
                    uv_offset=uv_offset,
                )
            except LuxelError as err:
                raise node.error(err.problem) from None
        elif node.type == "checkerboard":
            tex = self._checkerboard(node, p)
        else:
            raise node.error(
                f"unknown texture type {node.type!r} (use bitmap, checkerboard)"
            )
        p.done()
        self.textures[id(node)] = tex
        return tex

    def _checkerboard(self, node: _Node, p: _Params) -> ImageTexture:
        try:
            from luxel.textures.procedural import checkerboard_texture
        except ImportError:
            raise node.error("needs luxel.textures.procedural") from None
        color0 = p.color("color0", 0.4)
        color1 = p.color("color1", 0.2)
        m = p.transform("to_uv")
        if not np.allclose(m - np.diag(np.diag(m)), 0.0):
            raise p.error("only a scale is supported in a checkerboard's to_uv", "to_uv")
        cells = []
        for s in (m[0, 0], m[1, 1]):
            c = 2.0 * s  # Mitsuba's checkerboard has 2 x 2 cells per unit of uv
            if c <= 0.0 or abs(c - round(c)) > 1e-6:
                raise p.error(
                    f"the scale must give a whole number of cells (2 x scale), got {c:g}",
                    "to_uv",
                )
            cells.append(int(round(c)))
        try:
            tex = checkerboard_texture(color0, color1, cells[0], cells[1])
        except ValueError as err:
            raise p.error(str(err), "to_uv") from None
        # Mitsuba counts v down the image, luxel up: flip rows so cells land alike.
        return ImageTexture(np.flipud(tex.texels), tex.filter)

    # -- 6. shapes and emitters --

    def shape(self, node: _Node, index: int, scene: Scene) -> None:
        p = self.params(node)
        name = node.id or f"shape{index}"
        m = p.transform()
        flip = p.boolean("flip_normals", False)
        bsdf = p.child("bsdf")
        emitters = p.children("emitter")
        if bsdf is None:
            # Mitsuba 3's default BSDF: diffuse 0.5, black on an emitter (an area
            # light without a BSDF reflects nothing; the Shape constructor in
            # Mitsuba's render library).
            emits = any(e.type == "area" for e in emitters)
            material = "default-emitter" if emits else "default"
            if material not in self.materials:
                grey = 0.0 if emits else 0.5
                self.materials[material] = MaterialEntry(Diffuse(reflectance=(grey,) * 3))
        else:
            material = self.material(bsdf, f"{name}.bsdf")
        emission = None
        for emitter in emitters:
            if emitter.type != "area":
                raise emitter.error("only an area emitter can be attached to a shape")
            if emission is not None:
                raise emitter.error("a shape holds one area emitter")
            ep = self.params(emitter)
            emission = ep.color("radiance", 1.0, kind="emission")
            ep.done()
        common: dict[str, Any] = dict(name=name, material=material, flip_normals=flip)
        common["emission"] = emission
        kind = node.type
        if kind == "sphere":
            center = p.point("center")
            center = np.zeros(3) if center is None else center
            radius = p.float("radius", 1.0)
            if radius <= 0.0:
                raise p.error("must be positive", "radius")
            lin = m[:3, :3]
            parts = tf.similarity_parts(lin, rtol=1e-5)
            if parts is None or parts[2]:
                raise p.error("a sphere's to_world must be a similarity", "to_world")
            k, rot, _ = parts
            p.done()
            scene.shapes.append(
                Shape(
                    sphere_center=tuple(float(c) for c in lin @ center + m[:3, 3]),
                    sphere_radius=float(radius * k),
                    sphere_world_to_object=rot.T.copy(),
                    **common,
                )
            )
            return
        if kind in ("rectangle", "cube", "disk"):
            mesh = {"rectangle": rectangle, "cube": cube, "disk": disk}[kind]()
        elif kind in ("obj", "ply"):
            mesh = self._mesh_file(node, p, kind)
        elif kind == "serialized":
            raise node.error("unsupported: serialized (convert the mesh to PLY or OBJ)")
        else:
            raise node.error(
                f"unknown shape type {kind!r} (use obj, ply, rectangle, cube, disk, "
                "sphere)"
            )
        p.done()
        if mesh.uvs is not None:
            # Mitsuba's v runs down the image, luxel's up.
            uvs = mesh.uvs.copy()
            uvs[:, 1] = 1.0 - uvs[:, 1]
            mesh = TriangleMesh(mesh.positions, mesh.indices, mesh.normals, uvs)
        if abs(np.linalg.det(m[:3, :3])) < 1e-300:
            raise p.error("transform is singular", "to_world")
        scene.shapes.append(Shape(mesh=mesh.transformed(m), **common))

    def _mesh_file(self, node: _Node, p: _Params, kind: str) -> TriangleMesh:
        at = p.node.props["filename"].at if "filename" in p.node.props else node.at
        path = self._resolve(p.string("filename"), at)
        if path.suffix.lower() != f".{kind}":
            raise p.error(f"expected a .{kind} file", "filename")
        face_normals = p.boolean("face_normals", False)
        # OBJ: Mitsuba flips v by default; undoing that flip below restores the file's.
        flip_tex = p.boolean("flip_tex_coords", kind == "obj") if kind == "obj" else False
        try:
            parts = once(("mesh", path), lambda: load_mesh(path))
        except LuxelError as err:
            raise node.error(err.problem) from None
        offsets = np.cumsum([0] + [len(q.positions) for q in parts])
        positions = np.concatenate([q.positions for q in parts])
        indices = np.concatenate(
            [q.indices + o for q, o in zip(parts, offsets, strict=False)]
        )
        normals = None
        if not face_normals and all(q.normals is not None for q in parts):
            normals = np.concatenate([q.normals for q in parts])  # type: ignore[misc]
        uvs = None
        if all(q.uvs is not None for q in parts):
            uvs = np.concatenate([q.uvs for q in parts]).copy()  # type: ignore[misc]
            if flip_tex:
                uvs[:, 1] = 1.0 - uvs[:, 1]  # as Mitsuba reads it
        return TriangleMesh(positions, indices, normals, uvs)

    def emitter(self, node: _Node) -> Any:
        p = self.params(node)
        kind = node.type
        if kind == "area":
            raise node.error("an area emitter must be nested in a shape")
        if kind == "point":
            position = p.point("position")
            m = p.transform()
            if position is None:
                position = m[:3, 3]
            elif p.has("to_world"):
                raise node.error("give position or to_world, not both")
            light: Any = PointLight(
                position=tuple(position),
                intensity=p.color("intensity", 1.0, kind="emission"),
            )
        elif kind == "constant":
            light = ConstantEnvironment(
                radiance=p.color("radiance", 1.0, kind="emission")
            )
        elif kind == "envmap":
            path = self._resolve(p.string("filename"), p.node.props["filename"].at)
            rot = _rotation(p.transform(), node)
            try:
                light = ImageEnvironment(
                    image=read_image(path, srgb=True),
                    scale=p.float("scale", 1.0),
                    to_world=rot,
                )
            except LuxelError as err:
                raise node.error(err.problem) from None
        elif kind == "directional":
            try:
                from luxel.lights import DirectionalLight  # type: ignore[attr-defined]
            except ImportError:
                raise node.error("needs luxel.lights.DirectionalLight") from None
            direction = p.point("direction")
            if direction is None:
                direction = p.transform()[:3, :3] @ np.array([0.0, 0.0, 1.0])
            elif p.has("to_world"):
                raise node.error("give direction or to_world, not both")
            if np.linalg.norm(direction) == 0.0:
                raise p.error("must not be zero", "direction")
            light = DirectionalLight(
                direction=tuple(direction / np.linalg.norm(direction)),
                irradiance=p.color("irradiance", 1.0, kind="emission"),
            )
        elif kind == "spot":
            try:
                from luxel.lights import SpotLight  # type: ignore[attr-defined]
            except ImportError:
                raise node.error("needs luxel.lights.SpotLight") from None
            m = p.transform()
            cutoff = p.float("cutoff_angle", 20.0)
            beam = p.float("beam_width", cutoff * 0.75)
            node.warn(
                "spot falloff between beam_width and cutoff_angle follows pbrt-v4's "
                "smoothstep, not Mitsuba's linear ramp"
            )
            p.ignore("texture")
            light = SpotLight(
                position=tuple(m[:3, 3]),
                direction=tuple(m[:3, :3] @ np.array([0.0, 0.0, 1.0])),
                intensity=p.color("intensity", 1.0, kind="emission"),
                cone_angle=cutoff,
                falloff_start=beam,
            )
        else:
            raise node.error(
                f"unknown emitter type {kind!r} (use area, point, spot, constant, "
                "envmap, directional)"
            )
        p.done()
        return light


def _ior_value(ior: float | str, fallback: float) -> float:
    if isinstance(ior, str):
        from luxel.materials.dielectric import IOR_TABLE

        return float(IOR_TABLE.get(ior, fallback))
    return float(ior)


def _rotation(m: np.ndarray, node: _Node) -> np.ndarray:
    r = m[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-5) or np.linalg.det(r) < 0.0:
        raise node.error("an environment's to_world must be a rotation")
    return r.copy()


# ---- 7. Loading -----------------------------------------------------------------------


def load_mitsuba(path: str | Path, *, defines: dict[str, str] | None = None) -> Scene:
    """Read a Mitsuba 3 XML scene.

    Parameters
    ----------
    path : path-like
        The ``.xml`` file.
    defines : dict of str to str, optional
        Values for the scene's ``<default>`` parameters (``-D name=value``).

    Raises
    ------
    LuxelError
        A missing or malformed file, an unknown define, plugin, parameter or value;
        the message names the file, the line and the element.
    """
    loader = _Loader(Path(path), defines)
    root = loader.read()
    nodes: list[_Node] = []
    for elem in root:
        if elem.tag == "default":
            continue
        if elem.tag not in _PLUGIN_TAGS:
            raise _error(loader.where(elem), f"unknown element <{elem.tag}>")
        nodes.append(loader.node(elem))

    def single(tag: str) -> _Node | None:
        found = [n for n in nodes if n.tag == tag]
        if len(found) > 1:
            raise found[1].error(f"more than one {tag}: luxel renders one")
        return found[0] if found else None

    settings = RenderSettings()
    loader.integrator(single("integrator"), settings)
    camera, filt = loader.sensor(single("sensor"), settings)
    scene = Scene(camera=camera, filter=filt, settings=settings, source=loader.source)
    for i, node in enumerate(nodes):
        if node.tag == "shape":
            loader.shape(node, i, scene)
        elif node.tag == "emitter":
            scene.lights.append(loader.emitter(node))
        elif node.tag == "bsdf":
            loader.material(node, node.id or f"bsdf{i}")
        elif node.tag == "texture":
            loader.texture(node)
        elif node.tag in ("medium", "phase", "volume"):
            raise node.error("participating media are not supported")
        elif node.tag in ("film", "sampler", "rfilter"):
            raise node.error(f"<{node.tag}> belongs inside the <sensor>")
    # Materials no shape uses are kept: ``luxel info`` lists them, compile ignores them.
    scene.materials.update(loader.materials)
    if not scene.shapes and not scene.lights:
        raise LuxelError(
            "the scene is empty (no shapes, no emitters)", file=loader.source
        )
    return scene
