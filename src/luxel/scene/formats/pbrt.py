"""pbrt-v4 scene import: ``luxel render scene.pbrt``.

:func:`load_pbrt` reads a pbrt-v4 scene file (https://pbrt.org/fileformat-v4) into a
:class:`~luxel.scene.model.Scene`. The tokenizer is
:mod:`luxel.scene.formats.pbrt_tokens`.

Sections: parameters (typed lists) - graphics state - directives - shapes - materials
and textures - lights - camera, film and settings - octahedral environment maps.

Conventions
    pbrt post-multiplies the current transformation matrix (CTM): ``Translate`` then
    ``Shape`` moves the shape. ``Transform``/``ConcatTransform`` list the matrix
    column by column. At ``Camera`` the CTM is world-to-camera; pbrt's camera space is
    left-handed with +x to the image right, luxel's (Mitsuba's) has +x to the image
    left, so the camera-to-world matrix is ``inverse(CTM)`` with its first column
    negated. ``fov`` spans the shorter image axis (``fov_axis = "smaller"``).
    pbrt's ``maxdepth`` counts bounces; luxel's ``max_depth`` counts segments (+1).

Supported (anything else is a :class:`~luxel.errors.LuxelError` naming the file, the line
and the directive; approximations are one-line :class:`~luxel.errors.LuxelWarning`)
    ==================  ================================================================
    directive           types and parameters
    ==================  ================================================================
    Camera              perspective: fov, lensradius, focaldistance
    Film                rgb, gbuffer (others as rgb, warned): xresolution, yresolution,
                        filename (the output when luxel render has no -o)
    Sampler             independent, stratified (xsamples*ysamples), sobol, zsobol,
                        halton, paddedsobol, pmj02bn -> sobol; pixelsamples, seed
    PixelFilter         box, gaussian (sigma), triangle -> tent; xradius
    Integrator          path, volpath (warned) -> path, ambientocclusion -> ao,
                        simplepath/randomwalk -> randomwalk; maxdepth -> max_depth + 1
    Shape               trianglemesh, plymesh, sphere, disk, bilinearmesh (as triangles)
    Material            diffuse, conductor (eta/k, or reflectance), dielectric
                        (smooth or rough, GGX), thindielectric, diffusetransmission,
                        mix (one of two materials per hit, as pbrt-v4),
                        coateddiffuse (smooth coat: as plastic; rough: as
                        blinn_phong); "normalmap" on any of them
                        interface / "" (no surface)
    Texture             imagemap, checkerboard, scale, constant
    LightSource         point, spot, distant, infinite (L, or an equal-area octahedral
                        image resampled to luxel's equirectangular map)
    AreaLightSource     diffuse: L, scale, twosided
    ==================  ================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from luxel.cameras import PerspectiveCamera
from luxel.errors import LuxelError, warn
from luxel.film.filters import make_filter
from luxel.io.access import admit, once, resolved
from luxel.io.images import read_image
from luxel.io.meshes import load_mesh
from luxel.lights import LIGHT_SAMPLERS, ConstantEnvironment, ImageEnvironment, PointLight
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
from luxel.materials.conductor import METALS
from luxel.materials.microfacet import SMOOTH_ALPHA
from luxel.scene.formats.pbrt_tokens import Token, tokenize
from luxel.scene.model import MaterialEntry, RenderSettings, Scene, Shape
from luxel.shapes.mesh import TriangleMesh, disk
from luxel.textures import ImageTexture
from luxel.textures.bump import BumpMap
from luxel.util import transform as tf
from luxel.util.limits import MAX_INCLUDES, MAX_SCENE_TRIANGLES
from luxel.util.memory import BYTES_PER_TRIANGLE
from luxel.util.memory import check as check_memory

__all__ = [
    "load_pbrt",
    "parse_pbrt",
    "Param",
    "equal_area_square_to_sphere",
    "equal_area_sphere_to_square",
    "octahedral_to_equirect",
]

RGB = tuple[float, float, float]

# ---- Parameters ------------------------------------------------------------------

_NUMERIC = {
    "float": 1,
    "integer": 1,
    "point2": 2,
    "vector2": 2,
    "point3": 3,
    "point": 3,
    "vector3": 3,
    "vector": 3,
    "normal": 3,
    "normal3": 3,
    "rgb": 3,
    "color": 3,
    "blackbody": 1,
}
_TYPES = (*_NUMERIC, "bool", "string", "texture", "spectrum")
# Representative wavelengths (nm) at which IOR spectra are sampled for R, G, B: the
# dominant wavelengths of the sRGB primaries, rounded (CIE 1931).
_RGB_WAVELENGTHS = (610.0, 550.0, 465.0)
# pbrt-v4's named glass spectra, as a single index at 550 nm (Schott catalogue values).
_NAMED_IOR = {
    "glass-BK7": 1.5168,
    "glass-BAF10": 1.6700,
    "glass-FK51A": 1.4866,
    "glass-LASF9": 1.8503,
    "glass-F5": 1.6034,
    "glass-F10": 1.6200,
    "glass-F11": 1.6200,
    "glass-SF5": 1.6727,
    "glass-SF10": 1.7283,
    "glass-SF11": 1.7847,
}


@dataclass
class Param:
    """One typed parameter: ``"float fov" [ 35 ]`` is Param("float", "fov", [35.0])."""

    type: str
    name: str
    values: list[Any]
    line: int
    used: bool = False

    @property
    def decl(self) -> str:
        return f"{self.type} {self.name}"


class _Params:
    """A directive's parameter list; each lookup marks the parameter used."""

    def __init__(self, plist: list[Param], where: str, file: str) -> None:
        self.by_name: dict[str, Param] = {}
        self.where = where
        self.file = file
        for p in plist:
            if p.name in self.by_name:
                raise self._error(p, "given twice")
            self.by_name[p.name] = p

    def _error(self, p: Param, problem: str) -> LuxelError:
        return LuxelError(
            f'parameter "{p.decl}": {problem}', file=self.file, element=self.where
        )

    def warn(self, problem: str) -> None:
        warn(problem, file=self.file, element=self.where)

    def has(self, name: str) -> bool:
        return name in self.by_name

    def get(self, name: str, *types: str) -> Param | None:
        p = self.by_name.get(name)
        if p is None:
            return None
        p.used = True
        if types and p.type not in types:
            raise self._error(p, f"expected type {' or '.join(types)}")
        return p

    def _one(self, name: str, types: tuple[str, ...], default: Any) -> Any:
        p = self.get(name, *types)
        if p is None:
            return default
        if len(p.values) != 1:
            raise self._error(p, f"expected one value, got {len(p.values)}")
        return p.values[0]

    def real(self, name: str, default: float) -> float:
        return float(self._one(name, ("float",), default))

    def integer(self, name: str, default: int) -> int:
        return int(self._one(name, ("integer",), default))

    def boolean(self, name: str, default: bool) -> bool:
        return bool(self._one(name, ("bool",), default))

    def string(self, name: str, default: str) -> str:
        return str(self._one(name, ("string",), default))

    def floats(self, name: str, *types: str) -> np.ndarray | None:
        p = self.get(name, *types)
        return None if p is None else np.asarray(p.values, dtype=np.float64)

    def point(self, name: str, default: tuple[float, ...]) -> np.ndarray:
        v = self.floats(name, "point3", "point", "vector3", "vector", "normal")
        if v is None:
            return np.asarray(default, dtype=np.float64)
        if v.size != 3:
            raise self._error(self.by_name[name], f"expected 3 numbers, got {v.size}")
        return v

    def spectrum(self, name: str, default: RGB, kind: str) -> RGB:
        """An rgb, blackbody or spectrum (or float, as grey) parameter as linear RGB."""
        p = self.get(name, "rgb", "color", "spectrum", "blackbody", "float")
        if p is None:
            return default
        return _spectrum_rgb(p, kind, self)

    def unused(self) -> None:
        for p in self.by_name.values():
            if not p.used:
                self.warn(f'parameter "{p.decl}" is not supported and was ignored')


def _spectrum_rgb(p: Param, kind: str, params: _Params) -> RGB:
    v = p.values
    if p.type in ("rgb", "color"):
        if len(v) != 3:
            raise params._error(p, f"expected 3 numbers, got {len(v)}")
        return (float(v[0]), float(v[1]), float(v[2]))
    if p.type == "float":
        if len(v) != 1:
            raise params._error(p, f"expected one value, got {len(v)}")
        return (float(v[0]),) * 3  # type: ignore[return-value]
    if p.type == "blackbody" or (p.type == "spectrum" and _is_blackbody(v)):
        kelvin = float(v[0])
        rgb = _blackbody(kelvin)
        if p.type == "blackbody" and len(v) == 2:  # pbrt-v3: [ T scale ]
            rgb = tuple(c * float(v[1]) for c in rgb)  # type: ignore[assignment]
        return rgb
    # "spectrum": wavelength/value pairs, or a named spectrum.
    if len(v) == 1 and isinstance(v[0], str):
        name = v[0]
        if name.startswith("stdillum-") or name == "illum-acesD60":
            params.warn(
                f'named spectrum "{name}" replaced by white (1, 1, 1): luxel renders '
                "in linear sRGB, whose white point is D65"
            )
            return (1.0, 1.0, 1.0)
        if name in _NAMED_IOR:
            x = _NAMED_IOR[name]
            params.warn(f'named spectrum "{name}" replaced by its index {x} at 550 nm')
            return (x, x, x)
        raise params._error(p, f'named spectrum "{name}" is not supported')
    if len(v) < 2 or len(v) % 2 or not all(isinstance(x, float) for x in v):
        raise params._error(p, "expected wavelength/value pairs or a spectrum name")
    wl = np.asarray(v[0::2], dtype=np.float64)
    val = np.asarray(v[1::2], dtype=np.float64)
    if kind == "ior":
        r, g, b = (float(np.interp(w, wl, val)) for w in _RGB_WAVELENGTHS)
        rgb = (r, g, b)
        params.warn(
            f'spectrum "{p.name}" sampled at 610/550/465 nm as RGB '
            f"({rgb[0]:.4g}, {rgb[1]:.4g}, {rgb[2]:.4g})"
        )
        return rgb  # type: ignore[return-value]
    try:
        from luxel.util.spectrum import spectrum_to_rgb
    except ImportError:
        mean = float(np.mean(val))
        params.warn(
            f'spectrum "{p.name}" replaced by its mean value {mean:.4g} (grey): no '
            "spectral conversion available"
        )
        return (mean, mean, mean)
    r, g, b = (
        float(c)
        for c in spectrum_to_rgb(
            wl, val, kind="emission" if kind == "emission" else "reflectance"
        )
    )
    rgb = (r, g, b)
    params.warn(
        f'spectrum "{p.name}" converted to linear sRGB '
        f"({rgb[0]:.4g}, {rgb[1]:.4g}, {rgb[2]:.4g})"
    )
    return rgb  # type: ignore[return-value]


def _is_blackbody(v: list[Any]) -> bool:
    return len(v) == 2 and isinstance(v[0], str) and v[0] == "blackbody"


def _blackbody(kelvin: float) -> RGB:
    from luxel.util.spectrum import blackbody_rgb

    return tuple(float(c) for c in blackbody_rgb(kelvin))  # type: ignore[return-value]


# ---- Graphics state ----------------------------------------------------------------


@dataclass
class _AreaLight:
    L: RGB
    scale: float
    twosided: bool


@dataclass
class _State:
    ctm: np.ndarray = field(default_factory=lambda: np.eye(4))
    material: str | None = None  # key into the scene's materials; "" = interface
    area_light: _AreaLight | None = None
    reverse: bool = False

    def copy(self) -> _State:
        return _State(self.ctm.copy(), self.material, self.area_light, self.reverse)


@dataclass
class _Texture:
    """A parsed texture: a constant colour, or an image (and its constant factor)."""

    rgb: RGB | None = None
    image: ImageTexture | None = None


_NO_ARGS = (
    "AttributeBegin",
    "AttributeEnd",
    "TransformBegin",
    "TransformEnd",
    "WorldBegin",
    "ReverseOrientation",
    "Identity",
    "ObjectEnd",
)
_ONE_STRING = (
    "Include",
    "Import",
    "ObjectBegin",
    "ObjectInstance",
    "NamedMaterial",
    "CoordinateSystem",
    "CoordSysTransform",
    "ColorSpace",
)
_TYPED = (
    "Camera",
    "Film",
    "Sampler",
    "PixelFilter",
    "Integrator",
    "Shape",
    "Material",
    "LightSource",
    "AreaLightSource",
    "MakeNamedMaterial",
    "Attribute",
    "MakeNamedMedium",
    "Accelerator",
)
_NUMBERS = {
    "Translate": 3,
    "Scale": 3,
    "Rotate": 4,
    "LookAt": 9,
    "Transform": 16,
    "ConcatTransform": 16,
    "TransformTimes": 2,
}
DIRECTIVES = (
    *_NO_ARGS,
    *_ONE_STRING,
    *_TYPED,
    *_NUMBERS,
    "Texture",
    "Option",
    "MediumInterface",
    "ActiveTransform",
)


@dataclass
class Directive:
    """One parsed directive: its name, positional arguments and parameters."""

    name: str
    args: list[Any]
    params: list[Param]
    line: int
    file: str


# ---- Parsing tokens into directives ------------------------------------------------


class _Stream:
    def __init__(self, tokens: list[Token], file: str) -> None:
        self.tokens = tokens
        self.i = 0
        self.file = file

    def peek(self) -> Token | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def next(self) -> Token:
        t = self.tokens[self.i]
        self.i += 1
        return t

    def error(self, problem: str, line: int) -> LuxelError:
        return LuxelError(problem, file=self.file, element=f"line {line}")

    def expect_string(self, directive: Token) -> str:
        t = self.peek()
        if t is None or t.kind != "string":
            raise self.error(
                f"{directive.value} expects a quoted string", self._line(t, directive)
            )
        self.i += 1
        return str(t.value)

    def _line(self, t: Token | None, fallback: Token) -> int:
        return fallback.line if t is None else t.line

    def numbers(self, directive: Token, count: int) -> list[float]:
        bracket = self.peek() is not None and self.peek().kind == "["  # type: ignore[union-attr]
        if bracket:
            self.i += 1
        out: list[float] = []
        while len(out) < count:
            t = self.peek()
            if t is None or t.kind != "number":
                raise self.error(
                    f"{directive.value} expects {count} numbers, got {len(out)}",
                    self._line(t, directive),
                )
            out.append(float(t.value))
            self.i += 1
        if bracket:
            t = self.peek()
            if t is None or t.kind != "]":
                raise self.error(
                    f"{directive.value} expects {count} numbers and ']'",
                    self._line(t, directive),
                )
            self.i += 1
        return out

    def params(self) -> list[Param]:
        out: list[Param] = []
        while (t := self.peek()) is not None and t.kind == "string":
            self.i += 1
            out.append(self._param(t))
        return out

    def _param(self, decl: Token) -> Param:
        words = str(decl.value).split()
        if len(words) != 2:
            raise self.error(
                f'malformed parameter declaration "{decl.value}" (expected "type name")',
                decl.line,
            )
        ptype, name = words
        if ptype not in _TYPES:
            raise self.error(
                f'unknown parameter type "{ptype}" in "{decl.value}"', decl.line
            )
        raw: list[Token] = []
        t = self.peek()
        if t is None:
            raise self.error(f'parameter "{decl.value}" has no value', decl.line)
        if t.kind == "[":
            self.i += 1
            while True:
                t = self.peek()
                if t is None:
                    raise self.error(
                        f"parameter \"{decl.value}\": missing ']'", decl.line
                    )
                self.i += 1
                if t.kind == "]":
                    break
                if t.kind == "[":
                    raise self.error(f"parameter \"{decl.value}\": nested '['", t.line)
                raw.append(t)
        elif t.kind in ("number", "string") or (
            t.kind == "word" and t.value in ("true", "false")
        ):
            self.i += 1
            raw.append(t)
        else:
            raise self.error(f'parameter "{decl.value}" has no value', decl.line)
        return Param(ptype, name, self._values(ptype, decl, raw), decl.line)

    def _values(self, ptype: str, decl: Token, raw: list[Token]) -> list[Any]:
        def bad(what: str, t: Token) -> LuxelError:
            return self.error(
                f'parameter "{decl.value}": expected {what}, got {t.text}', t.line
            )

        if ptype in _NUMERIC:
            for t in raw:
                if t.kind != "number":
                    raise bad("numbers", t)
                if ptype == "integer" and not t.is_integer_text:
                    raise bad("integers", t)
            vals: list[Any] = [
                int(t.value) if ptype == "integer" else float(t.value) for t in raw
            ]
            if ptype == "integer" and any(not -(1 << 31) <= v < (1 << 31) for v in vals):
                raise self.error(
                    f'parameter "{decl.value}": integers beyond 32 bits (pbrt-v4 reads '
                    "int32)",
                    decl.line,
                )
            n = _NUMERIC[ptype]
            if ptype not in ("float", "integer", "blackbody") and len(vals) % n:
                raise self.error(
                    f'parameter "{decl.value}": expected a multiple of {n} numbers, '
                    f"got {len(vals)}",
                    decl.line,
                )
            return vals
        if ptype == "bool":
            out = []
            for t in raw:
                if t.kind == "number" or t.value not in ("true", "false"):
                    raise bad("true or false", t)
                out.append(t.value == "true")
            return out
        if ptype in ("string", "texture"):
            for t in raw:
                if t.kind != "string":
                    raise bad("quoted strings", t)
            return [str(t.value) for t in raw]
        # spectrum: numbers (wavelength/value pairs) or one name / file
        if all(t.kind == "number" for t in raw):
            return [float(t.value) for t in raw]
        if len(raw) == 1 and raw[0].kind == "string":
            return [str(raw[0].value)]
        raise bad("wavelength/value pairs or a spectrum name", raw[0])


def _is_scene_file(path: Path) -> bool:
    """Whether ``path`` is named as a pbrt scene file (``.pbrt``), whose text an error
    may quote."""
    return path.suffix.lower() == ".pbrt"


def parse_pbrt(text: str, file: str | Path = "<string>") -> list[Directive]:
    """Parse pbrt-v4 text into directives (``Include`` is left to the loader).

    Raises
    ------
    LuxelError
        Malformed input, naming the file and line.
    """
    file = str(file)
    s = _Stream(tokenize(text, file), file)
    out: list[Directive] = []
    while (t := s.peek()) is not None:
        s.i += 1
        if t.kind != "word":
            raise s.error(f"expected a directive, got {t.text}", t.line)
        name = str(t.value)
        if name not in DIRECTIVES:
            raise s.error(f'unknown directive "{name}"', t.line)
        args: list[Any] = []
        params: list[Param] = []
        if name in _NUMBERS:
            args = s.numbers(t, _NUMBERS[name])
        elif name in _ONE_STRING:
            args = [s.expect_string(t)]
        elif name in _TYPED:
            args = [s.expect_string(t)]
            params = s.params()
        elif name == "Texture":
            args = [s.expect_string(t), s.expect_string(t), s.expect_string(t)]
            params = s.params()
        elif name == "Option":
            params = s.params()
            if len(params) != 1:
                raise s.error('Option expects one "type name" value', t.line)
        elif name == "MediumInterface":
            args = [s.expect_string(t)]
            if (n := s.peek()) is not None and n.kind == "string":
                args.append(s.expect_string(t))
        elif name == "ActiveTransform":
            n = s.peek()
            if (
                n is None
                or n.kind != "word"
                or n.value not in ("All", "StartTime", "EndTime")
            ):
                raise s.error("ActiveTransform expects All, StartTime or EndTime", t.line)
            s.i += 1
            args = [n.value]
        out.append(Directive(name, args, params, t.line, file))
    return out


# ---- The loader --------------------------------------------------------------------


def load_pbrt(path: str | Path) -> Scene:
    """Read a pbrt-v4 scene file into a :class:`Scene`.

    Raises
    ------
    LuxelError
        The file is missing, malformed, or uses a feature luxel does not support; the
        message names the file, the line and the directive.
    """
    with np.errstate(over="raise", divide="raise", invalid="raise"):  # _directive
        return _Loader(Path(path)).load()


class _Loader:
    def __init__(self, path: Path) -> None:
        self.main = path
        self.state = _State()
        self.stack: list[tuple[str, _State, int]] = []
        self.named_cs: dict[str, np.ndarray] = {}
        self.textures: dict[str, _Texture] = {}
        self.materials: dict[str, MaterialEntry | None] = {}  # None = interface
        self.shapes: list[Shape] = []
        self.lights: list[Any] = []
        self.objects: dict[str, list[Shape]] = {}
        self.current_object: list[Shape] | None = None
        self.camera: tuple[np.ndarray, _Params, Directive] | None = None  # c2w, ...
        self.film = (1280, 720)
        self.filter = make_filter("gaussian", {"radius": 1.5, "sigma": 0.5})
        self.settings = RenderSettings(
            integrator="path", integrator_options={"max_depth": 6}, sampler="sobol"
        )
        self.active = "All"
        self.counter = 0
        self.triangles = 0  # in the scene so far, instanced copies included
        self.including = [self.main.resolve()]  # the files being read, outermost first
        self.includes = 0  # read so far, repeats counted

    # ---- Driver --------------------------------------------------------------------

    def load(self) -> Scene:
        self._file(self.main)
        if self.stack:
            kind, _, line = self.stack[-1]
            warn(f"{kind} at line {line} has no matching end", file=self.main)
        scene = Scene(
            camera=self._camera(),
            filter=self.filter,
            settings=self.settings,
            source=str(self.main),
        )
        used = {s.material for s in self.shapes}
        todo = list(used)
        while todo:  # the materials a mix chooses from are used too
            entry = self.materials.get(todo.pop())
            for name in getattr(entry.material if entry else None, "materials", ()):
                if name not in used:
                    used.add(name)
                    todo.append(name)
        for name, entry in self.materials.items():
            if entry is not None and name in used:
                scene.materials[name] = entry
        scene.shapes = self.shapes
        scene.lights = self.lights
        if not scene.shapes and not scene.lights:
            raise LuxelError("the scene is empty (no shapes, no lights)", file=self.main)
        return scene

    def _file(self, path: Path, directive: Directive | None = None) -> None:
        if directive is not None:
            admit(path, file=directive.file, element=self._where(directive))
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            if directive is None:
                raise LuxelError("file not found", file=path) from None
            raise LuxelError(
                f"file not found: {path}",
                file=directive.file,
                element=f'line {directive.line}: {directive.name} "{directive.args[0]}"',
            ) from None
        except (OSError, UnicodeDecodeError) as err:
            raise LuxelError(f"cannot read file ({err})", file=path) from None
        try:
            directives = list(parse_pbrt(text, path))
        except LuxelError as err:
            if directive is None or _is_scene_file(path):
                raise
            # An Include of something that is not a scene file (a key, /etc/passwd):
            # the syntax error would quote its text, so say only where it failed.
            raise LuxelError(
                f"{err.element or 'its text'} is not pbrt-v4 syntax (an included file "
                "that is not a .pbrt file: its contents are not shown)",
                file=path,
                element=f"included from {directive.file}, line {directive.line}",
            ) from None
        for d in directives:
            self._directive(d)

    def _where(self, d: Directive) -> str:
        kind = f' "{d.args[0]}"' if d.args and isinstance(d.args[0], str) else ""
        return f"line {d.line}: {d.name}{kind}"

    def _error(self, d: Directive, problem: str) -> LuxelError:
        return LuxelError(problem, file=d.file, element=self._where(d))

    def _warn(self, d: Directive, problem: str) -> None:
        warn(problem, file=d.file, element=self._where(d))

    def _resolve(self, d: Directive, name: str) -> Path:
        """A file named in ``d``: relative to its file, else to the main file."""
        where = {"file": d.file, "element": self._where(d)}
        p = resolved(name, **where) if Path(name).is_absolute() else None
        if p is None:
            here = resolved(Path(d.file).parent / name, **where)
            main = resolved(self.main.parent / name, **where)
            p = here if here.exists() or not main.exists() else main
        return admit(p, **where)

    def _directive(self, d: Directive) -> None:
        handler = getattr(self, f"_d_{d.name}", None)
        if handler is None:
            raise self._error(d, f"directive {d.name} is not supported")
        # Numbers within range can still multiply out of it (transform chains, huge
        # meshes) or make a matrix singular: one line naming the directive, not a
        # warning and a NaN scene or a traceback (load_pbrt makes numpy raise).
        try:
            handler(d)
        except FloatingPointError as err:
            raise self._error(d, f"numbers out of floating-point range ({err})") from None
        except np.linalg.LinAlgError:
            raise self._error(
                d, "a singular transform (a zero scale?) where an inverse is needed"
            ) from None

    # ---- Transforms ----------------------------------------------------------------

    def _apply(self, d: Directive, m: np.ndarray, *, replace: bool = False) -> None:
        if self.active == "EndTime":
            return  # motion blur: luxel keeps the start-time transform
        if not np.all(np.isfinite(m)):
            raise self._error(d, "transform holds NaN or infinity")
        self.state.ctm = m if replace else self.state.ctm @ m

    def _d_Identity(self, d: Directive) -> None:
        self._apply(d, np.eye(4), replace=True)

    def _d_Translate(self, d: Directive) -> None:
        self._apply(d, tf.translate(d.args))

    def _d_Scale(self, d: Directive) -> None:
        self._apply(d, tf.scale(d.args))

    def _d_Rotate(self, d: Directive) -> None:
        if np.linalg.norm(d.args[1:]) == 0.0:
            raise self._error(d, "rotation axis has zero length")
        self._apply(d, tf.rotate(d.args[0], d.args[1:]))

    def _d_LookAt(self, d: Directive) -> None:
        eye, look, up = (np.asarray(d.args[i : i + 3]) for i in (0, 3, 6))
        direction = look - eye
        if np.linalg.norm(direction) == 0.0:
            raise self._error(d, "eye and look-at point coincide")
        direction = direction / np.linalg.norm(direction)
        if np.linalg.norm(up) == 0.0:
            raise self._error(d, "up vector has zero length")
        right = np.cross(up / np.linalg.norm(up), direction)
        if np.linalg.norm(right) < 1e-9:
            raise self._error(d, "up vector and viewing direction are parallel")
        right = right / np.linalg.norm(right)
        new_up = np.cross(direction, right)
        world_from_camera = np.eye(4)
        world_from_camera[:3, 0] = right
        world_from_camera[:3, 1] = new_up
        world_from_camera[:3, 2] = direction
        world_from_camera[:3, 3] = eye
        self._apply(d, np.linalg.inv(world_from_camera))

    def _d_Transform(self, d: Directive) -> None:
        self._apply(d, np.asarray(d.args).reshape(4, 4).T, replace=True)

    def _d_ConcatTransform(self, d: Directive) -> None:
        self._apply(d, np.asarray(d.args).reshape(4, 4).T)

    def _d_CoordinateSystem(self, d: Directive) -> None:
        self.named_cs[d.args[0]] = self.state.ctm.copy()

    def _d_CoordSysTransform(self, d: Directive) -> None:
        name = d.args[0]
        if name not in self.named_cs:
            raise self._error(d, f'unknown coordinate system "{name}"')
        self.state.ctm = self.named_cs[name].copy()

    def _d_ActiveTransform(self, d: Directive) -> None:
        if d.args[0] != "All":
            self._warn(
                d, "motion blur is not supported: the start-time transform is used"
            )
        self.active = d.args[0]

    def _d_TransformTimes(self, d: Directive) -> None:
        pass  # only meaningful with motion blur (see ActiveTransform)

    # ---- Blocks --------------------------------------------------------------------

    def _push(self, kind: str, d: Directive) -> None:
        self.stack.append((kind, self.state.copy(), d.line))

    def _pop(self, kind: str, d: Directive) -> None:
        if not self.stack:
            raise self._error(d, f"{d.name} without a matching {kind}")
        top, saved, line = self.stack.pop()
        if top != kind:
            raise self._error(d, f"{d.name} closes the {top} of line {line}")
        if kind == "TransformBegin":
            self.state.ctm = saved.ctm
        else:
            self.state = saved

    def _d_AttributeBegin(self, d: Directive) -> None:
        self._push("AttributeBegin", d)

    def _d_AttributeEnd(self, d: Directive) -> None:
        self._pop("AttributeBegin", d)

    def _d_TransformBegin(self, d: Directive) -> None:
        self._push("TransformBegin", d)

    def _d_TransformEnd(self, d: Directive) -> None:
        self._pop("TransformBegin", d)

    def _d_ReverseOrientation(self, d: Directive) -> None:
        self.state.reverse = not self.state.reverse

    def _d_WorldBegin(self, d: Directive) -> None:
        self.state.ctm = np.eye(4)
        self.named_cs["world"] = np.eye(4)

    def _d_Include(self, d: Directive) -> None:
        path = Path(d.file).parent / d.args[0]
        real = resolved(path, file=d.file, element=self._where(d))
        self.includes += 1
        if self.includes > MAX_INCLUDES:  # a few lines can include 7^8 files
            raise self._error(d, f"more than {MAX_INCLUDES} includes in all")
        if real in self.including:
            chain = [p.name for p in self.including[self.including.index(real) :]]
            raise self._error(d, f"include cycle: {' -> '.join([*chain, real.name])}")
        if len(self.including) > 32:
            raise self._error(d, "includes nested more than 32 deep")
        self.including.append(real)
        self._file(path, d)
        self.including.pop()

    _d_Import = _d_Include

    def _d_ObjectBegin(self, d: Directive) -> None:
        if self.current_object is not None:
            raise self._error(d, "ObjectBegin inside another object")
        self._push("AttributeBegin", d)
        self.current_object = self.objects.setdefault(d.args[0], [])

    def _d_ObjectEnd(self, d: Directive) -> None:
        if self.current_object is None:
            raise self._error(d, "ObjectEnd without ObjectBegin")
        self.current_object = None
        self._pop("AttributeBegin", d)

    def _d_ObjectInstance(self, d: Directive) -> None:
        name = d.args[0]
        if self.current_object is not None:
            # pbrt-v4 refuses it too; here it would also let an object instance itself
            # (a list that grows while it is copied) or multiply nested fan-outs.
            inside = next(k for k, v in self.objects.items() if v is self.current_object)
            cycle = " (an object instancing itself)" if name == inside else ""
            raise self._error(
                d, f'ObjectInstance inside the definition of object "{inside}"{cycle}: '
                "pbrt-v4 does not nest instances",
            )  # fmt: skip
        if name not in self.objects:
            raise self._error(d, f'unknown object "{name}"')
        # luxel flattens instances into copies: count them before copying, so that a
        # file instancing a large object many times is an error, not an OOM kill.
        self.triangles += sum(
            s.mesh.triangle_count for s in self.objects[name] if s.mesh is not None
        )
        where = dict(file=d.file, element=self._where(d))
        if self.triangles > MAX_SCENE_TRIANGLES:
            raise LuxelError(
                f"instancing makes {self.triangles:,} triangles, more than luxel renders "
                f"({MAX_SCENE_TRIANGLES:,})",
                **where,
            )
        check_memory(self.triangles * BYTES_PER_TRIANGLE,
                     f"the scene's {self.triangles:,} triangles (instances are copied)",
                     **where)  # fmt: skip
        m = self.state.ctm
        self.counter += 1
        for s in self.objects[name]:  # counted above, so not through _add
            self.shapes.append(_transform_shape(s, m, f"{s.name}#{self.counter}"))

    # ---- Options and ignored directives --------------------------------------------

    def _d_ColorSpace(self, d: Directive) -> None:
        if d.args[0].lower() != "srgb":
            self._warn(d, "colour space ignored: RGB values are read as linear sRGB")

    def _d_Option(self, d: Directive) -> None:
        p = d.params[0]
        warn(
            f'Option "{p.decl}" is ignored', file=d.file, element=f"line {d.line}: Option"
        )

    def _d_Attribute(self, d: Directive) -> None:
        if d.params:
            self._warn(d, "default parameters set by Attribute are ignored")

    def _d_MakeNamedMedium(self, d: Directive) -> None:
        self._warn(d, "participating media are not supported: medium ignored")

    def _d_MediumInterface(self, d: Directive) -> None:
        pass  # media are reported where they are made (MakeNamedMedium)

    def _d_Accelerator(self, d: Directive) -> None:
        pass  # luxel always builds its own BVH

    # ---- Camera, film, sampler, filter, integrator ---------------------------------

    def _params(self, d: Directive) -> _Params:
        return _Params(d.params, self._where(d), d.file)

    def _d_Camera(self, d: Directive) -> None:
        if d.args[0] != "perspective":
            raise self._error(d, "unsupported camera type (luxel has perspective)")
        ctm = self.state.ctm
        # A singular camera transform (Scale 0 0 0 before Camera) has no inverse: there
        # is no camera space to render from.
        # An inverse beyond the camera's coordinate limit (1e30) counts as none.
        with np.errstate(all="ignore"):  # cond of a singular matrix is inf
            try:
                inverse = np.linalg.inv(ctm)
                singular = not (np.linalg.cond(ctm[:3, :3]) < 1e12
                                and np.abs(inverse).max() < 1e30)  # fmt: skip
            except np.linalg.LinAlgError:
                singular = True
        if singular:
            raise self._error(d, "the camera transform is singular (a zero scale?)")
        self.camera = (inverse.copy(), self._params(d), d)  # world from camera
        self.named_cs["camera"] = inverse

    def _camera(self) -> PerspectiveCamera:
        if self.camera is None:
            c2w, params, d = np.eye(4), _Params([], "Camera", str(self.main)), None
        else:
            c2w, params, d = self.camera  # inverted (and checked) by _d_Camera
        fov = params.real("fov", 90.0)
        lens = params.real("lensradius", 0.0)
        focus = params.real("focaldistance", 1e6)
        for name in ("screenwindow", "frameaspectratio"):
            if params.has(name):
                params.get(name)
                params.warn(f'"{name}" is not supported: the full frame is used')
        params.unused()
        c2w[:3, 0] = -c2w[:3, 0]  # pbrt's image-right +x -> luxel's image-left +x
        if np.linalg.det(c2w[:3, :3]) < 0.0:
            params.warn(
                "the camera transform is right-handed, so pbrt would render this view "
                "mirrored left-right; luxel renders it unmirrored"
            )
            c2w[:3, 0] = -c2w[:3, 0]
        try:
            return PerspectiveCamera.from_matrix(
                c2w,
                fov=fov,
                fov_axis="smaller",
                resolution=self.film,
                lens_radius=lens,
                focus_distance=focus,
            )
        except LuxelError as err:
            raise LuxelError(
                err.problem,
                file=d.file if d else self.main,
                element=params.where,
            ) from None

    def _d_Film(self, d: Directive) -> None:
        p = self._params(d)
        if d.args[0] not in ("rgb", "gbuffer"):
            self._warn(d, "film type rendered as an RGB film")
        x, y = p.integer("xresolution", 1280), p.integer("yresolution", 720)
        if x <= 0 or y <= 0:
            raise self._error(d, f"resolution must be positive, got {x} x {y}")
        self.film = (x, y)
        # The CLI writes here when no -o is given (pbrt's own behaviour).
        self.settings.output = p.string("filename", "") or None
        p.unused()

    def _d_Sampler(self, d: Directive) -> None:
        p = self._params(d)
        kind = d.args[0]
        spp = p.integer("pixelsamples", 16)
        if kind == "independent":
            self.settings.sampler = "independent"
        elif kind == "stratified":
            self.settings.sampler = "stratified"
            spp = p.integer("xsamples", 4) * p.integer("ysamples", 4)
            p.boolean("jitter", True)
        elif kind in ("sobol", "zsobol", "halton", "paddedsobol", "pmj02bn"):
            self.settings.sampler = "sobol"
            p.string("randomization", "")
        else:
            raise self._error(d, "unsupported sampler")
        if spp <= 0:
            raise self._error(d, f"sample count must be positive, got {spp}")
        self.settings.spp = spp
        self.settings.seed = p.integer("seed", 0)
        p.unused()

    def _d_PixelFilter(self, d: Directive) -> None:
        p = self._params(d)
        kind = d.args[0]
        defaults = {"box": 0.5, "gaussian": 1.5, "triangle": 2.0}
        if kind not in defaults:
            self._warn(d, "unsupported filter replaced by a Gaussian (radius 1.5)")
            kind = "gaussian"
        xr = p.real("xradius", defaults[kind])
        yr = p.real("yradius", xr)
        if yr != xr:
            self._warn(d, f"yradius {yr:g} differs from xradius; xradius {xr:g} is used")
        fields: dict[str, Any] = {"radius": xr}
        if kind == "gaussian":
            fields["sigma"] = p.real("sigma", 0.5)
        name = {"triangle": "tent"}.get(kind, kind)
        self.filter = make_filter(name, fields, file=d.file, element=self._where(d))
        p.unused()

    def _d_Integrator(self, d: Directive) -> None:
        p = self._params(d)
        kind = d.args[0]
        if kind in ("path", "volpath"):
            if kind == "volpath":
                self._warn(d, "volpath rendered by luxel's path (no participating media)")
            name = "path"
            options: dict[str, Any] = {"max_depth": p.integer("maxdepth", 5) + 1}
            p.boolean("regularize", False)
            self.settings.light_sampler = self._light_sampler(
                d, p.string("lightsampler", "bvh")
            )
        elif kind in ("simplepath", "randomwalk"):
            name = "randomwalk"
            options = {"max_depth": p.integer("maxdepth", 5) + 1}
        elif kind == "ambientocclusion":
            name = "ao"
            options = {
                "sampling": "cosine" if p.boolean("cossample", True) else "uniform",
                "max_distance": p.real("maxdistance", math.inf),
            }
        else:
            raise self._error(d, "unsupported integrator")
        self.settings.integrator = name
        self.settings.integrator_options = options
        p.unused()

    def _light_sampler(self, d: Directive, kind: str) -> str:
        """luxel's light sampler for pbrt-v4's ``lightsampler`` (its default "bvh")."""
        if kind in LIGHT_SAMPLERS:
            return kind
        if kind == "uniform":
            self._warn(d, 'lightsampler "uniform" rendered with "power"')
            return "power"
        raise self._error(d, f"unsupported lightsampler {kind!r}")

    # ---- Materials and textures ----------------------------------------------------

    def _d_Material(self, d: Directive) -> None:
        self.counter += 1
        name = f"{d.args[0]}@line{d.line}#{self.counter}"
        self.materials[name] = self._material(d, d.args[0], self._params(d))
        self.state.material = name

    def _d_MakeNamedMaterial(self, d: Directive) -> None:
        p = self._params(d)
        kind = p.string("type", "")
        if not p.has("type"):
            raise self._error(d, 'named material needs "string type"')
        self.materials[d.args[0]] = self._material(d, kind, p)

    def _d_NamedMaterial(self, d: Directive) -> None:
        if d.args[0] not in self.materials:
            raise self._error(d, f'unknown material "{d.args[0]}"')
        self.state.material = d.args[0]

    def _color(
        self, d: Directive, p: _Params, name: str, default: RGB
    ) -> tuple[RGB, ImageTexture | None]:
        """A colour parameter that may be a texture: (rgb, texture or None)."""
        q = p.by_name.get(name)
        if q is None:
            return default, None
        if q.type != "texture":
            return p.spectrum(name, default, "reflectance"), None
        tex = self._named_texture(d, q, self._where(d))
        if tex.image is not None:
            return default, tex.image
        return tex.rgb or default, None

    def _float(self, d: Directive, p: _Params, name: str, default: float) -> float:
        """A float parameter that may name a constant float texture."""
        t = p.by_name.get(name)
        if t is not None and t.type == "texture":
            tex = self._named_texture(d, t, self._where(d))
            if tex.image is not None or tex.rgb is None:
                self._warn(d, f'textured "{name}" replaced by its default {default:g}')
                return default
            return tex.rgb[0]
        return p.real(name, default)

    def _material(self, d: Directive, kind: str, p: _Params) -> MaterialEntry | None:
        if p.has("displacement"):
            p.get("displacement")
            self._warn(d, '"displacement" is not supported and was ignored')
        bump = self._normal_map(d, p) if p.has("normalmap") else None
        try:
            entry = self._build_material(d, kind, p)
        except LuxelError as err:
            if err.file is None:
                raise self._error(d, err.problem) from None
            raise
        p.unused()
        if entry is not None and bump is not None:
            entry = replace(entry, bump=bump)
        return entry

    def _normal_map(self, d: Directive, p: _Params) -> BumpMap | None:
        """pbrt-v4's ``"string normalmap"``: a tangent-space normal map read with the
        linear encoding, n = 2 rgb - 1, x along dp/du and z along the shading normal,
        the image's top row at v = 1 (pbrt-v4 ``NormalMap``): luxel's normal-map
        convention (``textures.bump``), at scale 1."""
        path = self._resolve(d, p.string("normalmap", ""))
        if not path.exists():
            self._warn(d, f"normal map not found ({path}); the material is left smooth")
            return None
        return BumpMap(2.0 * read_image(path, srgb=False) - 1.0, 1.0)

    def _roughness(self, d: Directive, p: _Params) -> tuple[float, float]:
        r = self._float(d, p, "roughness", 0.0)
        ru = self._float(d, p, "uroughness", r)
        rv = self._float(d, p, "vroughness", r)
        if p.boolean("remaproughness", True):
            # pbrt-v4 TrowbridgeReitzDistribution::RoughnessToAlpha
            return math.sqrt(max(ru, 0.0)), math.sqrt(max(rv, 0.0))
        return ru, rv

    def _build_material(
        self, d: Directive, kind: str, p: _Params
    ) -> MaterialEntry | None:
        if kind in ("interface", ""):
            return None
        if kind == "diffuse":
            rgb, tex = self._color(d, p, "reflectance", (0.5, 0.5, 0.5))
            return MaterialEntry.textured(Diffuse(reflectance=rgb), reflectance=tex)
        if kind == "conductor":
            ax, ay = self._roughness(d, p)
            fields: dict[str, Any] = {"alpha": ax, "alpha_x": ax, "alpha_y": ay}
            if p.has("reflectance"):
                return self._conductor_reflectance(d, p, fields)
            metal, eta, k = self._conductor_ior(d, p)
            if metal is not None:
                fields["material"] = metal
            else:
                fields.update(eta=eta, k=k)
            return MaterialEntry(Conductor(**fields))
        if kind == "mix":
            return self._mix(d, p)
        if kind == "thindielectric":
            return MaterialEntry(ThinDielectric(int_ior=self._eta(p), ext_ior=1.0))
        if kind == "diffusetransmission":
            scale = self._float(d, p, "scale", 1.0)
            r, r_tex = self._color(d, p, "reflectance", (0.25, 0.25, 0.25))
            t, t_tex = self._color(d, p, "transmittance", (0.25, 0.25, 0.25))
            if scale != 1.0 and (r_tex is not None or t_tex is not None):
                self._warn(d, f'"scale" {scale:g} not applied to the textured colours')
            r = tuple(min(1.0, c * scale) for c in r)
            t = tuple(min(1.0, c * scale) for c in t)
            return MaterialEntry.textured(
                DiffuseTransmission(reflectance=r, transmittance=t),
                reflectance=r_tex,
                transmittance=t_tex,
            )
        if kind == "dielectric":
            ax, ay = self._roughness(d, p)
            ior = self._eta(p)
            # pbrt-v4's DielectricBxDF: GGX (Trowbridge-Reitz), smooth below its
            # EffectivelySmooth threshold, which is luxel's SMOOTH_ALPHA.
            return MaterialEntry(
                Dielectric(int_ior=ior, ext_ior=1.0, alpha_x=ax, alpha_y=ay)
            )
        if kind == "coateddiffuse":
            rgb, tex = self._color(d, p, "reflectance", (0.5, 0.5, 0.5))
            ax, ay = self._roughness(d, p)
            coat_eta = self._float(d, p, "eta", 1.5)
            medium = p.has("albedo")
            for name in ("thickness", "albedo", "g", "maxdepth", "nsamples", "seed"):
                if p.has(name):
                    p.get(name)
            if max(ax, ay) < SMOOTH_ALPHA:
                # A smooth coat over a Lambertian base, every internal reflection
                # summed, is Mitsuba's plastic in its nonlinear form: the expectation of
                # pbrt-v4's random walk when the layer has no medium and no thickness.
                self._warn(
                    d,
                    "coateddiffuse with a smooth coat rendered as plastic (nonlinear; "
                    "pbrt-v4's thickness attenuation and 10-bounce walk left out"
                    + ("; the medium between the layers ignored)" if medium else ")"),
                )
                return MaterialEntry.textured(
                    Plastic(
                        diffuse_reflectance=rgb,
                        int_ior=coat_eta,
                        ext_ior=1.0,
                        nonlinear=True,
                    ),  # fmt: skip
                    diffuse_reflectance=tex,
                )
            f0 = ((coat_eta - 1.0) / (coat_eta + 1.0)) ** 2
            alpha = max(math.sqrt(ax * ay), 1e-3)
            # Blinn-Phong exponent matching a GGX/Beckmann width: n = 2 / alpha^2 - 2
            # (Walter et al. 2007, section 5.2), capped to stay representable.
            exponent = min(max(2.0 / alpha**2 - 2.0, 1.0), 1e4)
            diffuse = tuple(c * (1.0 - f0) for c in rgb)
            self._warn(
                d,
                f"coateddiffuse approximated by blinn_phong (diffuse = reflectance x "
                f"{1.0 - f0:.3f}, specular {f0:.3f} from eta {coat_eta:g}, exponent "
                f"{exponent:.4g} from alpha {alpha:.3g}; no layer interreflection)",
            )
            return MaterialEntry.textured(
                BlinnPhong(
                    diffuse=diffuse,  # type: ignore[arg-type]
                    specular=(f0, f0, f0),
                    exponent=exponent,
                ),
                diffuse=tex,
            )
        raise self._error(d, f'unsupported material type "{kind}"')

    def _mix(self, d: Directive, p: _Params) -> MaterialEntry:
        """pbrt-v4's ``mix``: one of two named materials per hit (``Mix``)."""
        q = p.get("materials", "string")
        if q is None or len(q.values) != 2:
            raise self._error(d, 'mix needs "string materials" naming two materials')
        names = tuple(str(v) for v in q.values)
        for name in names:
            if name not in self.materials:
                raise self._error(d, f'mix names unknown material "{name}"')
            if self.materials[name] is None:
                raise self._error(d, f'mix of the interface material "{name}"')
        t = p.by_name.get("amount")
        if t is not None and t.type == "texture":
            tex = self._named_texture(d, t, self._where(d))
            if tex.image is not None:
                return MaterialEntry.textured(Mix(materials=names), amount=tex.image)
            amount = (tex.rgb or (0.5,))[0]
        else:
            amount = p.real("amount", 0.5)
        return MaterialEntry(Mix(materials=names, amount=min(max(amount, 0.0), 1.0)))

    def _eta(self, p: _Params) -> float:
        """A dielectric's "eta" (float or spectrum; pbrt-v4's default 1.5)."""
        eta_p = p.by_name.get("eta")
        if eta_p is None or eta_p.type == "float":
            return p.real("eta", 1.5)  # one number, checked
        return _spectrum_rgb(p.get("eta", "spectrum"), "ior", p)[1]

    def _conductor_reflectance(
        self, d: Directive, p: _Params, fields: dict[str, Any]
    ) -> MaterialEntry:
        """pbrt-v4's artist-friendly conductor: eta = 1 and k = 2 sqrt(r) / sqrt(1 - r),
        the complex IOR whose Fresnel reflectance at normal incidence is r
        (``ConductorMaterial::GetBxDF``)."""
        rgb, tex = self._color(d, p, "reflectance", (1.0, 1.0, 1.0))
        for other in ("eta", "k"):
            if p.has(other):
                p.get(other)
                self._warn(d, f'"{other}" ignored: "reflectance" is given (as pbrt-v4)')
        if tex is None:
            r = [min(max(c, 0.0), 0.9999) for c in rgb]  # r = 1 would need k = inf
            k = tuple(2.0 * math.sqrt(c) / math.sqrt(1.0 - c) for c in r)
            return MaterialEntry(Conductor(eta=(1.0, 1.0, 1.0), k=k, **fields))
        # Per-texel eta and k are not texturable: the texture tints an almost perfect
        # reflector (F = 0.9999 at normal incidence), so pbrt's brightening toward
        # grazing angles is lost.
        self._warn(
            d,
            'textured conductor "reflectance" approximated by a tint of a perfect '
            "reflector (no Fresnel brightening at grazing angles)",
        )
        return MaterialEntry.textured(
            Conductor(eta=(1.0, 1.0, 1.0), k=(200.0, 200.0, 200.0), **fields),
            specular_reflectance=tex,
        )

    def _conductor_ior(
        self, d: Directive, p: _Params
    ) -> tuple[str | None, RGB | None, RGB | None]:
        names: dict[str, str | None] = {}
        values: dict[str, RGB | None] = {}
        for key in ("eta", "k"):
            q = p.get(key, "rgb", "spectrum", "float")
            default = f"metal-Cu-{key}"
            if q is None:
                names[key], values[key] = default, None
            elif (
                q.type == "spectrum"
                and len(q.values) == 1
                and isinstance(q.values[0], str)
            ):
                names[key], values[key] = q.values[0], None
            else:
                names[key], values[key] = None, _spectrum_rgb(q, "ior", p)
        metals = {}
        for key in ("eta", "k"):
            n = names[key]
            if n is None:
                continue
            parts = n.split("-")
            if len(parts) != 3 or parts[0] != "metal" or parts[2] != key:
                raise self._error(d, f'named spectrum "{n}" is not a metal {key}')
            if parts[1] not in METALS:
                raise self._error(
                    d,
                    f'no RGB preset for "{n}" (luxel has: {", ".join(METALS)})',
                )
            metals[key] = parts[1]
        if len(metals) == 2 and metals["eta"] == metals["k"]:
            metal = metals["eta"]
            if p.has("eta") or p.has("k"):
                self._warn(
                    d,
                    f'named spectra "metal-{metal}-eta"/"metal-{metal}-k" replaced by '
                    f'luxel\'s RGB preset Conductor(material="{metal}")',
                )
            return metal, None, None
        for key, metal in metals.items():
            preset = METALS[metal][0 if key == "eta" else 1]
            self._warn(
                d, f'named spectrum "metal-{metal}-{key}" replaced by RGB {preset}'
            )
            values[key] = preset
        return None, values["eta"], values["k"]

    def _d_Texture(self, d: Directive) -> None:
        name, ttype, cls = d.args
        p = _Params(d.params, f'line {d.line}: Texture "{name}" "{cls}"', d.file)
        if ttype not in ("spectrum", "float", "color"):
            raise self._error(d, f'unknown texture type "{ttype}" (spectrum or float)')
        kind = "reflectance"
        tex: _Texture
        if cls == "constant":
            tex = _Texture(rgb=self._tex_value(d, p, "value", (1.0, 1.0, 1.0), kind))
        elif cls == "imagemap":
            tex = self._imagemap(d, p, name)
        elif cls == "checkerboard":
            tex = self._checkerboard(d, p)
        elif cls == "scale":
            tex = self._scale(d, p, name)
        else:
            raise LuxelError(
                f'unsupported texture class "{cls}"', file=d.file, element=p.where
            )
        for key in ("mapping",):
            if p.has(key) and p.string(key, "uv") != "uv":
                p.warn(f'"{key}" other than uv is not supported: uv mapping is used')
        p.unused()
        self.textures[name] = tex

    def _tex_value(
        self, d: Directive, p: _Params, key: str, default: RGB, kind: str
    ) -> RGB:
        """A constant colour given directly or by naming a constant texture."""
        q = p.by_name.get(key)
        if q is not None and q.type == "texture":
            q.used = True
            t = self.textures.get(q.values[0])
            if t is None:
                raise LuxelError(
                    f'unknown texture "{q.values[0]}"', file=d.file, element=p.where
                )
            if t.rgb is None:
                p.warn(f'textured "{key}" replaced by {default}')
                return default
            return t.rgb
        return p.spectrum(key, default, kind)

    def _imagemap(self, d: Directive, p: _Params, name: str) -> _Texture:
        filename = p.string("filename", "")
        if not filename:
            raise LuxelError(
                'imagemap needs "string filename"', file=d.file, element=p.where
            )
        encoding = p.string("encoding", "sRGB")
        filt = p.string("filter", "bilinear")
        scale = p.real("scale", 1.0)
        invert = p.boolean("invert", False)
        p.string("wrap", "repeat")
        p.real("maxanisotropy", 8.0)
        # pbrt-v4's UVMapping: st = (su u + du, sv v + dv).
        uv_scale = (p.real("uscale", 1.0), p.real("vscale", 1.0))
        uv_offset = (p.real("udelta", 0.0), p.real("vdelta", 0.0))
        path = self._resolve(d, filename)
        if not path.exists():
            p.warn(
                f'image file not found ({path}); texture "{name}" replaced by a '
                "constant reflectance 0.5"
            )
            return _Texture(rgb=(0.5, 0.5, 0.5))
        filter_name: Literal["nearest", "bilinear"] = (
            "nearest" if filt == "point" else "bilinear"
        )
        if encoding in ("sRGB", "linear") and scale == 1.0 and not invert:
            # The file's own codes, kept at their precision (luxel.textures.image).
            img = ImageTexture.from_file(
                path,
                srgb=encoding == "sRGB",
                filter=filter_name,
                uv_scale=uv_scale,
                uv_offset=uv_offset,
            )
            return _Texture(image=img)
        if encoding == "sRGB":
            texels = read_image(path, srgb=True)
        elif encoding == "linear":
            texels = read_image(path, srgb=False)
        elif encoding.startswith("gamma "):
            try:
                g = float(encoding.split()[1])
            except ValueError:
                raise LuxelError(
                    f'bad encoding "{encoding}"', file=d.file, element=p.where
                ) from None
            texels = np.power(np.maximum(read_image(path, srgb=False), 0.0), g)
        else:
            raise LuxelError(
                f'unknown encoding "{encoding}" (sRGB, linear, "gamma g")',
                file=d.file,
                element=p.where,
            )
        if invert:
            texels = 1.0 - texels
        img = ImageTexture(
            np.asarray(texels * scale, dtype=np.float32),
            filter=filter_name,
            uv_scale=uv_scale,
            uv_offset=uv_offset,
        )
        return _Texture(image=img)

    def _checkerboard(self, d: Directive, p: _Params) -> _Texture:
        if p.integer("dimension", 2) != 2:
            raise LuxelError(
                "only 2D checkerboards are supported", file=d.file, element=p.where
            )
        c0 = self._tex_value(d, p, "tex1", (1.0, 1.0, 1.0), "reflectance")
        c1 = self._tex_value(d, p, "tex2", (0.0, 0.0, 0.0), "reflectance")
        cells = []
        for key in ("uscale", "vscale"):
            s = p.real(key, 1.0)
            n = max(1, round(s))
            if n != s:
                p.warn(f'"{key}" {s:g} rounded to {n} cells (luxel tiles whole cells)')
            cells.append(n)
        for key in ("udelta", "vdelta"):
            if p.real(key, 0.0) != 0.0:
                p.warn(f'"{key}" is not supported: the board starts at uv (0, 0)')
        from luxel.textures.procedural import checkerboard_texture

        try:
            img = checkerboard_texture(c0, c1, cells[0], cells[1])
        except ValueError as err:
            raise LuxelError(str(err), file=d.file, element=p.where) from None
        return _Texture(image=img)

    def _scale(self, d: Directive, p: _Params, name: str) -> _Texture:
        base = self._tex_ref(d, p, "tex", (1.0, 1.0, 1.0))
        factor = self._tex_ref(d, p, "scale", (1.0, 1.0, 1.0))
        if base.image is not None and factor.image is not None:
            p.warn(f'texture "{name}": product of two images replaced by "tex" alone')
            return base
        if base.image is not None or factor.image is not None:
            img = base.image if base.image is not None else factor.image
            c = factor.rgb if base.image is not None else base.rgb
            assert img is not None and c is not None
            return _Texture(
                image=replace(
                    img,
                    texels=np.asarray(img.linear() * np.asarray(c), dtype=np.float32),
                    encoding="float32",
                )
            )
        assert base.rgb is not None and factor.rgb is not None
        (r0, g0, b0), (r1, g1, b1) = base.rgb, factor.rgb
        return _Texture(rgb=(r0 * r1, g0 * g1, b0 * b1))

    def _tex_ref(self, d: Directive, p: _Params, key: str, default: RGB) -> _Texture:
        q = p.by_name.get(key)
        if q is not None and q.type == "texture":
            return self._named_texture(d, q, p.where)
        return _Texture(rgb=p.spectrum(key, default, "reflectance"))

    def _named_texture(self, d: Directive, q: Param, element: str) -> _Texture:
        """The texture a ``"texture"`` parameter names; an unknown name is an error."""
        q.used = True
        tex = self.textures.get(q.values[0])
        if tex is None:
            raise LuxelError(
                f'unknown texture "{q.values[0]}"', file=d.file, element=element
            )
        return tex

    # ---- Lights --------------------------------------------------------------------

    def _d_AreaLightSource(self, d: Directive) -> None:
        p = self._params(d)
        if d.args[0] != "diffuse":
            raise self._error(d, "unsupported area light (luxel has diffuse)")
        if p.has("filename"):
            raise self._error(d, "image-textured area lights are not supported")
        if p.has("power"):
            p.get("power")
            self._warn(d, '"power" is not supported: "L" and "scale" are used')
        L = p.spectrum("L", (1.0, 1.0, 1.0), "emission")
        self.state.area_light = _AreaLight(
            L, p.real("scale", 1.0), p.boolean("twosided", False)
        )
        p.unused()

    def _d_LightSource(self, d: Directive) -> None:
        p = self._params(d)
        kind = d.args[0]
        m = self.state.ctm
        scale = p.real("scale", 1.0)
        if p.has("power") or p.has("illuminance"):
            key = "power" if p.has("power") else "illuminance"
            p.get(key)
            self._warn(d, f'"{key}" is not supported: the radiometric values are used')
        if kind == "point":
            pos = tf.transform_points(m, p.point("from", (0, 0, 0))[None])[0]
            I = p.spectrum("I", (1.0, 1.0, 1.0), "emission")
            light: Any = PointLight(position=tuple(pos), intensity=I, scale=scale)
        elif kind == "spot":
            from luxel.lights import SpotLight

            frm, to = p.point("from", (0, 0, 0)), p.point("to", (0, 0, 1))
            pos = tf.transform_points(m, frm[None])[0]
            axis = tf.transform_vectors(m, (to - frm)[None])[0]
            if np.linalg.norm(axis) == 0.0:
                raise self._error(d, '"from" and "to" coincide')
            cone = p.real("coneangle", 30.0)
            delta = p.real("conedelta", 5.0)
            light = SpotLight(
                position=tuple(pos),
                direction=tuple(axis / np.linalg.norm(axis)),
                intensity=p.spectrum("I", (1.0, 1.0, 1.0), "emission"),
                cone_angle=cone,
                falloff_start=max(cone - delta, 0.0),
                scale=scale,
            )
        elif kind == "distant":
            from luxel.lights import DirectionalLight

            frm, to = p.point("from", (0, 0, 0)), p.point("to", (0, 0, 1))
            travel = tf.transform_vectors(m, (to - frm)[None])[0]
            if np.linalg.norm(travel) == 0.0:
                raise self._error(d, '"from" and "to" coincide')
            light = DirectionalLight(
                direction=tuple(travel / np.linalg.norm(travel)),
                irradiance=p.spectrum("L", (1.0, 1.0, 1.0), "emission"),
                scale=scale,
            )
        elif kind == "infinite":
            light = self._infinite(d, p, scale)
        else:
            raise self._error(d, "unsupported light type")
        p.unused()
        self.lights.append(light)

    def _infinite(self, d: Directive, p: _Params, scale: float) -> Any:
        if p.has("portal"):
            p.get("portal")
            self._warn(d, '"portal" is not supported: the whole map is sampled')
        filename = p.string("filename", "")
        if not filename:
            L = p.spectrum("L", (1.0, 1.0, 1.0), "emission")
            return ConstantEnvironment(radiance=L, scale=scale)
        if p.has("L"):
            raise self._error(d, 'give "L" or "filename", not both')
        path = self._resolve(d, filename)
        if not path.exists():
            raise self._error(d, f"file not found: {path}")
        image = read_image(path, srgb=True)
        if image.shape[0] != image.shape[1]:
            raise self._error(
                d,
                f"environment image is {image.shape[1]} x {image.shape[0]}: pbrt-v4 "
                "infinite lights take square equal-area octahedral images",
            )
        lin = self.state.ctm[:3, :3]
        lengths = np.linalg.norm(lin, axis=0)
        rot = lin / lengths
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-4) or np.linalg.det(rot) < 0:
            raise self._error(d, "the environment's transform must be a rotation")
        return ImageEnvironment(
            image=octahedral_to_equirect(image), scale=scale, to_world=rot
        )

    # ---- Shapes --------------------------------------------------------------------

    def _add(self, shape: Shape) -> None:
        if self.current_object is not None:
            self.current_object.append(shape)
        else:
            self.shapes.append(shape)

    def _material_for_shape(self, d: Directive) -> str | None:
        name = self.state.material
        if name is None:
            name = "pbrt-default"
            if name not in self.materials:
                self.materials[name] = MaterialEntry(Diffuse(reflectance=(0.5, 0.5, 0.5)))
        if self.materials[name] is None:  # interface
            if self.state.area_light is None:
                self._warn(d, "shape with an interface material (no surface) skipped")
                return None
            self._warn(d, "emitting shape with an interface material made black diffuse")
            name = "pbrt-interface-emitter"
            self.materials.setdefault(
                name, MaterialEntry(Diffuse(reflectance=(0.0, 0.0, 0.0)))
            )
        return name

    def _d_Shape(self, d: Directive) -> None:
        p = self._params(d)
        kind = d.args[0]
        if p.has("alpha"):
            p.get("alpha")
            self._warn(d, '"alpha" (cut-out) is not supported and was ignored')
        for key in ("emissionfilename", "displacement"):
            if p.has(key):
                p.get(key)
                self._warn(d, f'"{key}" is not supported and was ignored')
        material = self._material_for_shape(d)
        self.counter += 1
        name = f"{kind}@line{d.line}#{self.counter}"
        m = self.state.ctm
        light = self.state.area_light
        common: dict[str, Any] = {}
        if light is not None:
            common = dict(
                emission=light.L, emission_scale=light.scale, twosided=light.twosided
            )
        shapes: list[Shape] = []
        if kind == "sphere":
            radius = p.real("radius", 1.0)
            zmin, zmax = p.real("zmin", -radius), p.real("zmax", radius)
            phimax = p.real("phimax", 360.0)
            if zmin > -radius or zmax < radius or phimax < 360.0:
                self._warn(
                    d, "partial sphere (zmin/zmax/phimax) rendered as a full sphere"
                )
            if radius <= 0.0:
                raise self._error(d, f"radius must be positive, got {radius:g}")
            shapes.append(self._sphere(d, name, material or "", radius, m, common))
        elif kind in ("trianglemesh", "bilinearmesh"):
            mesh = self._inline_mesh(d, p, kind)
            shapes.append(Shape(name, material or "", self._orient(mesh, m), **common))
        elif kind == "plymesh":
            filename = p.string("filename", "")
            if not filename:
                raise self._error(d, 'plymesh needs "string filename"')
            path = self._resolve(d, filename)
            if not path.exists():
                raise self._error(d, f"file not found: {path}")
            parts = once(("mesh", path), lambda: load_mesh(path))
            for k, part in enumerate(parts):
                mesh = TriangleMesh(part.positions, part.indices, part.normals, part.uvs)
                shapes.append(
                    Shape(f"{name}/{k}", material or "", self._orient(mesh, m), **common)
                )
        elif kind == "disk":
            height = p.real("height", 0.0)
            radius = p.real("radius", 1.0)
            if p.real("innerradius", 0.0) > 0.0 or p.real("phimax", 360.0) < 360.0:
                self._warn(d, "partial disk (innerradius/phimax) rendered as a full disk")
            local = tf.translate((0.0, 0.0, height)) @ tf.scale((radius, radius, 1.0))
            shapes.append(
                Shape(
                    name,
                    material or "",
                    self._orient(disk().transformed(local), m),
                    **common,
                )
            )
        else:
            raise self._error(d, "unsupported shape type")
        p.unused()
        if material is None:
            return
        for s in shapes:
            self._add(s)

    def _sphere(
        self,
        d: Directive,
        name: str,
        material: str,
        radius: float,
        m: np.ndarray,
        common: dict[str, Any],
    ) -> Shape:
        parts = tf.similarity_parts(m[:3, :3])
        if parts is None:
            raise self._error(
                d,
                "a sphere's transform must be a rotation, uniform scale and translation",
            )
        k, rot, mirrored = parts
        return Shape(
            name=name,
            material=material,
            sphere_center=tuple(float(c) for c in m[:3, 3]),  # type: ignore[arg-type]
            sphere_radius=float(radius * k),
            sphere_world_to_object=rot.T.copy(),
            flip_normals=self.state.reverse != mirrored,
            **common,
        )

    def _inline_mesh(self, d: Directive, p: _Params, kind: str) -> TriangleMesh:
        P = p.floats("P", "point3", "point")
        if P is None:
            raise self._error(d, '"point3 P" is required')
        P = P.reshape(-1, 3)
        per = 3 if kind == "trianglemesh" else 4
        idx = p.floats("indices", "integer")
        if idx is None:
            if len(P) != per:
                raise self._error(d, '"integer indices" is required')
            idx = np.arange(per, dtype=np.float64)
        idx = idx.astype(np.int64)
        if idx.size % per:
            raise self._error(
                d, f'"integer indices" must be a multiple of {per}, got {idx.size}'
            )
        if idx.size and (idx.min() < 0 or idx.max() >= len(P)):
            raise self._error(d, f"index out of range (the mesh has {len(P)} vertices)")
        N = p.floats("N", "normal", "normal3")
        uv = p.floats("uv", "point2", "float")
        for key in ("S", "faceIndices"):
            if p.has(key):
                p.get(key)
        if N is not None:
            N = N.reshape(-1, 3)
            if len(N) != len(P):
                raise self._error(d, f'"N" has {len(N)} normals for {len(P)} vertices')
        if uv is not None:
            uv = uv.reshape(-1, 2)
            if len(uv) != len(P):
                raise self._error(d, f'"uv" has {len(uv)} entries for {len(P)} vertices')
        faces = idx.reshape(-1, per)
        if kind == "bilinearmesh":
            self._warn(d, "bilinear patches approximated by two triangles each")
            # pbrt-v4 patch vertices (p00, p10, p01, p11); normal = dpdu x dpdv.
            faces = np.concatenate([faces[:, [0, 1, 3]], faces[:, [0, 3, 2]]], axis=0)
        return TriangleMesh(P, faces, N, uv)

    def _orient(self, mesh: TriangleMesh, m: np.ndarray) -> TriangleMesh:
        """``mesh`` in world space with pbrt-v4's orientation rules (front side).

        With vertex normals, the front side is where they point (ReverseOrientation
        negates them): pbrt-v4 ``Triangle`` face-forwards its geometric normal to the
        shading normal. Without them it is the counter-clockwise side, mirrored by a
        handedness-swapping transform (``TriangleMesh.transformed`` does that) and by
        ReverseOrientation.
        """
        w = mesh.transformed(m)
        idx = w.indices
        normals = w.normals
        if normals is not None:
            if self.state.reverse:
                normals = -normals
            t = w.positions[idx]
            ng = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
            ns = normals[idx].sum(axis=1)
            back = np.einsum("ij,ij->i", ng, ns) < 0.0
            if back.any():
                idx = idx.copy()
                idx[back] = idx[back][:, ::-1]
        elif self.state.reverse:
            idx = idx[:, ::-1].copy()
        return TriangleMesh(w.positions, idx, normals, w.uvs)


def _transform_shape(s: Shape, m: np.ndarray, name: str) -> Shape:
    """A copy of an object's shape placed by the instance transform ``m``."""
    if s.mesh is not None:
        mesh = s.mesh.transformed(m)
        return Shape(
            name,
            s.material,
            mesh,
            emission=s.emission,
            emission_scale=s.emission_scale,
            twosided=s.twosided,
            flip_normals=s.flip_normals,
        )
    lin = m[:3, :3]
    parts = tf.similarity_parts(lin)
    if parts is None:
        raise LuxelError(
            "an instanced sphere's transform must be a rotation, uniform scale and "
            "translation",
            element=name,
        )
    k, rot, mirrored = parts
    c = lin @ np.asarray(s.sphere_center) + m[:3, 3]
    return Shape(
        name,
        s.material,
        sphere_center=tuple(float(x) for x in c),  # type: ignore[arg-type]
        sphere_radius=float(s.sphere_radius * k),  # type: ignore[operator]
        sphere_world_to_object=(s.sphere_world_to_object @ rot.T),
        emission=s.emission,
        emission_scale=s.emission_scale,
        twosided=s.twosided,
        flip_normals=s.flip_normals != mirrored,
    )


# ---- Equal-area octahedral maps (pbrt-v4 A.5, Clarberg 2008) -----------------------


def equal_area_square_to_sphere(uv: np.ndarray) -> np.ndarray:
    """pbrt-v4 ``EqualAreaSquareToSphere``: (n, 2) points in [0,1]^2 -> (n, 3) unit."""
    u = 2.0 * uv[:, 0] - 1.0
    v = 2.0 * uv[:, 1] - 1.0
    up, vp = np.abs(u), np.abs(v)
    signed = 1.0 - (up + vp)
    r = 1.0 - np.abs(signed)
    with np.errstate(invalid="ignore", divide="ignore"):
        phi = np.where(r == 0.0, 1.0, (vp - up) / np.where(r == 0.0, 1.0, r) + 1.0)
    phi = phi * math.pi / 4.0
    z = np.copysign(1.0 - r * r, signed)
    s = r * np.sqrt(np.maximum(2.0 - r * r, 0.0))
    x = np.copysign(np.cos(phi), u) * s
    y = np.copysign(np.sin(phi), v) * s
    return np.stack([x, y, z], axis=1)


def equal_area_sphere_to_square(d: np.ndarray) -> np.ndarray:
    """pbrt-v4 ``EqualAreaSphereToSquare``: (n, 3) unit vectors -> (n, 2) in [0,1]^2."""
    x, y, z = np.abs(d[:, 0]), np.abs(d[:, 1]), np.abs(d[:, 2])
    r = np.sqrt(np.maximum(1.0 - z, 0.0))
    a, b = np.maximum(x, y), np.minimum(x, y)
    with np.errstate(invalid="ignore", divide="ignore"):
        b = np.where(a == 0.0, 0.0, b / np.where(a == 0.0, 1.0, a))
    phi = np.arctan(b) * 2.0 / math.pi
    phi = np.where(x < y, 1.0 - phi, phi)
    v = phi * r
    u = r - v
    neg = d[:, 2] < 0.0
    u, v = np.where(neg, 1.0 - v, u), np.where(neg, 1.0 - u, v)
    u = np.copysign(u, d[:, 0])
    v = np.copysign(v, d[:, 1])
    return np.stack([0.5 * (u + 1.0), 0.5 * (v + 1.0)], axis=1)


def octahedral_to_equirect(image: np.ndarray, height: int | None = None) -> np.ndarray:
    """Resample a pbrt-v4 equal-area octahedral map to luxel's equirectangular layout.

    Parameters
    ----------
    image : (N, N, 3) float
        pbrt's map: pixel (x, y), row 0 first, covers directions
        ``equal_area_square_to_sphere((x + 0.5) / N, (y + 0.5) / N)`` in the light frame.
    height : int, optional
        Output height (width = 2 height); default N.

    Returns
    -------
    (height, 2 height, 3) float32
        The map in :mod:`luxel.lights.envmap`'s convention, with the light frame as the
        map frame (so ``to_world`` is the light's rotation). Bilinear lookup, clamped at
        the square's border.
    """
    n = image.shape[0]
    h = n if height is None else height
    w = 2 * h
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    phi = 2.0 * math.pi * u[None, :]
    theta = math.pi * v[:, None]
    d = np.stack(
        np.broadcast_arrays(
            np.sin(phi) * np.sin(theta), np.cos(theta), -np.cos(phi) * np.sin(theta)
        ),
        axis=-1,
    ).reshape(-1, 3)
    st = equal_area_sphere_to_square(d)
    fx = np.clip(st[:, 0] * n - 0.5, 0.0, n - 1.0)
    fy = np.clip(st[:, 1] * n - 0.5, 0.0, n - 1.0)
    x0 = np.minimum(np.floor(fx).astype(np.int64), n - 2 if n > 1 else 0)
    y0 = np.minimum(np.floor(fy).astype(np.int64), n - 2 if n > 1 else 0)
    x1, y1 = np.minimum(x0 + 1, n - 1), np.minimum(y0 + 1, n - 1)
    tx, ty = (fx - x0)[:, None], (fy - y0)[:, None]
    img = np.asarray(image, dtype=np.float64)
    out = (
        img[y0, x0] * (1 - tx) * (1 - ty)
        + img[y0, x1] * tx * (1 - ty)
        + img[y1, x0] * (1 - tx) * ty
        + img[y1, x1] * tx * ty
    )
    return out.reshape(h, w, 3).astype(np.float32)
