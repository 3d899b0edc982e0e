"""Hostile scene files for ``luxel.load``: luxel's TOML, pbrt-v4 and Mitsuba 3 XML.

Each strategy writes a scene that is valid in outline (camera, film, sampler,
integrator, materials, shapes, lights) with values drawn from hostile numbers and wrong
types, and files it names (meshes from :mod:`luxel_fuzz.meshes`, PNG and HDR images,
included scene files) that may be missing, folders, symbolic-link loops, devices or
named pipes.

Input classes
    TOML: every table and key of ``docs/scene-format.md`` with NaN, infinite,
    negative, 400-digit, wrong-type or wrong-length values; unknown tables, keys, types
    and names; materials that are missing or named by many shapes; one mesh file named
    by many shapes; texture tables (checkerboards of 10^5 x 10^5 cells), bump maps,
    transforms that are singular, non-finite or of unknown operations; arrays nested
    100,000 deep; duplicated keys; random bytes, BOMs, non-UTF-8.
    pbrt: every directive luxel reads, in and out of order, with parameters of the
    wrong type, size or name; unbalanced blocks, unterminated strings and brackets;
    ``trianglemesh`` with lying P and indices; ``plymesh`` and ``imagemap`` files;
    ``ObjectInstance`` of unknown objects, of an object inside itself and exponential
    instancing trees; ``Include`` cycles, self-includes and fan-out chains of files.
    Mitsuba: every plugin and property tag, ``version`` attributes, ``<default>`` and
    ``$name`` substitution (undefined, recursive), ``<ref>`` cycles, missing and
    duplicated ids, ``<include>`` cycles and fan-out chains, DOCTYPE entities (billion
    laughs, external SYSTEM entities), deep nesting, spectra with hostile samples.
"""

from __future__ import annotations

import json
import math

from hypothesis import strategies as st

from luxel_fuzz.common import (
    HOSTILE_INTS,
    int_text,
    knobs,
    mutate,
    number_text,
    reference,
    tiny_png,
)
from luxel_fuzz.known import enabled
from luxel_fuzz.meshes import mesh_files
from luxel_fuzz.sandbox import Case

__all__ = ["toml_cases", "pbrt_cases", "mitsuba_cases"]

_TINY_HDR = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 2\n" + bytes(
    [128, 128, 128, 129] * 2
)


def _one(draw, *options):
    """One of ``options``."""
    return draw(st.sampled_from(options))


def _image_file(draw, stem: str, hostile: bool = True) -> tuple[str, dict]:
    """A reference to a small image (PNG or HDR, sometimes broken) and its files."""
    ext = draw(st.sampled_from([".png", ".png", ".hdr"]))
    good = tiny_png() if ext == ".png" else _TINY_HDR
    content = draw(st.sampled_from([good, good, good[: len(good) // 2], b"garbage"]))
    return reference(draw, stem + ext, content, hostile=hostile)


def _mesh_file(draw, stem: str, hostile: bool) -> tuple[str, dict]:
    main, files = mesh_files(draw, stem)
    ref, more = reference(draw, main, None, hostile=hostile)
    return ref, (files if ref == main else more)


# ---- TOML ----------------------------------------------------------------------------


class Raw(str):
    """TOML text written verbatim (a hostile number such as 1e400 or 400 digits)."""


def _toml(value: object) -> str:
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return (
            "{ "
            + ", ".join(f"{json.dumps(str(k))} = {_toml(v)}" for k, v in value.items())
            + " }"
        )
    return json.dumps(str(value))


def _value(draw, k, kind: str, lo: float = -5, hi: float = 5):
    """A TOML value of ``kind`` (number, int, vec2, vec3, colour, bool, string), or for
    hostile knobs sometimes a wrong type, a wrong length or a hostile number."""

    def num():
        if k.numbers and draw(st.integers(0, 3)) == 0:
            return draw(
                st.sampled_from(
                    [
                        float("nan"),
                        float("inf"),
                        -float("inf"),
                        1e308,
                        -1.0,
                        0.0,
                        Raw("1e400"),
                        Raw("9" * 400),
                        Raw("-" + "9" * 400),
                        10**18,
                    ]
                )
            )
        return draw(st.floats(lo, hi, allow_nan=False))

    if k.numbers and draw(st.integers(0, 7)) == 0:
        return draw(
            st.sampled_from(
                ["x", True, [], {}, [[1, 2, 3]], [1, 2], [1, 2, 3, 4], {"a": 1}]
            )
        )
    if kind == "number":
        return num()
    if kind == "int":
        if k.numbers and draw(st.integers(0, 2)) == 0:
            return draw(
                st.sampled_from(
                    [*HOSTILE_INTS[:-1], Raw("9" * 400), 2.5, Raw("0x7fffffffffffffff")]
                )
            )
        return draw(st.integers(int(lo), int(hi)))
    if kind == "vec2":
        return [num(), num()]
    if kind in ("vec3", "colour"):
        if kind == "colour" and draw(st.booleans()):
            return num()
        return [num(), num(), num()]
    if kind == "bool":
        return draw(st.booleans())
    return draw(st.sampled_from(["a", "", "x" * 300]))


def _transform(draw, k) -> object:
    ops = []
    for _ in range(draw(st.integers(0, 3))):
        op = draw(
            st.sampled_from(
                ["translate", "scale", "rotate", "matrix"]
                + (["shear"] if k.structure else [])
            )
        )
        if op == "translate":
            ops.append({"translate": _value(draw, k, "vec3")})
        elif op == "scale":
            ops.append(
                {
                    "scale": _value(
                        draw, k, draw(st.sampled_from(["number", "vec3"])), 0, 3
                    )
                }
            )
        elif op == "rotate":
            ops.append(
                {
                    "rotate": _value(draw, k, "vec3", -1, 1),
                    "angle": _value(draw, k, "number", -360, 360),
                }
            )
        elif op == "matrix":
            n = 16 if not k.numbers else draw(st.sampled_from([16, 16, 9, 0]))
            m = [_value(draw, k, "number", -2, 2) for _ in range(n)]
            if draw(st.booleans()):
                m = [1.0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1][:n]
                if k.numbers and m:
                    m[0] = 0.0  # singular
            ops.append({"matrix": m})
        else:
            ops.append({"shear": 1})
    return ops[0] if len(ops) == 1 and draw(st.booleans()) else ops


_MATERIAL_KEYS = {
    "diffuse": {"reflectance": "colour"},
    "blinn_phong": {
        "diffuse": "colour",
        "specular": "number",
        "exponent": "number",
        "normalization": "string",
    },
    "mirror": {"reflectance": "colour"},
    "dielectric": {
        "int_ior": "number",
        "ext_ior": "number",
        "specular_transmittance": "colour",
    },
    "conductor": {
        "alpha": "number",
        "alpha_x": "number",
        "eta": "colour",
        "k": "colour",
        "material": "string",
    },
}


def _toml_material(draw, k, files: dict, i: int) -> dict:
    kind = draw(
        st.sampled_from(sorted(_MATERIAL_KEYS) + (["plastic", ""] if k.structure else []))
    )
    m: dict = {"type": kind}
    keys = _MATERIAL_KEYS.get(kind, {"reflectance": "colour"})
    for key in draw(st.lists(st.sampled_from(sorted(keys)), unique=True)):
        m[key] = _value(draw, k, keys[key], 0, 2)
    if "material" in m and draw(st.booleans()):
        m["material"] = draw(st.sampled_from(["Au", "Cu", "unobtainium"]))
    extra = draw(
        st.lists(
            st.sampled_from(["texture", "bump", "param-texture", "checker", "unknown"]),
            max_size=2,
            unique=True,
        )
    )
    if not k.structure:
        extra = [e for e in extra if e != "unknown"]
    for e in extra:
        ref, more = _image_file(draw, f"tex{i}{e[0]}", hostile=k.structure)
        files.update(more)
        if e == "texture":
            m["texture"] = ref
            if draw(st.booleans()):
                m["texture_scale"] = _value(draw, k, "vec2", -4, 4)
        elif e == "bump":
            m["bump"] = ref
            m["bump_scale"] = _value(draw, k, "number", 0, 1)
            if draw(st.booleans()):
                m["bump_source"] = draw(
                    st.sampled_from(["height", "derivative", "normal_map", "x"])
                )
            if draw(st.booleans()):
                m["bump_filter"] = draw(st.sampled_from(["bilinear", "bicubic", "x"]))
        elif e == "param-texture":
            key = next(iter(keys))
            m[key] = {"texture": ref, "scale": _value(draw, k, "vec2", -4, 4)}
        elif e == "checker":
            key = next(iter(keys))
            cells = [draw(st.integers(1, 16)), draw(st.integers(1, 16))]
            if k.numbers and draw(st.booleans()):
                cells = draw(
                    st.sampled_from(
                        [[100000, 100000], [0, 0], [-1, 2], [2**40, 1], [1.5, 2]]
                    )
                )
            m[key] = {
                "checkerboard": [[1, 1, 1], _value(draw, k, "colour", 0, 1)],
                "cells": cells,
            }
        else:
            m["unknown_key"] = 1
    return m


def _toml_doc(draw) -> tuple[str, dict]:
    k = draw(knobs())
    files: dict = {}
    doc: dict = {}
    if draw(st.booleans()):
        cam: dict = {}
        for key, kind in [
            ("eye", "vec3"),
            ("look_at", "vec3"),
            ("up", "vec3"),
            ("fov", "number"),
            ("lens_radius", "number"),
            ("focus_distance", "number"),
        ]:
            if draw(st.booleans()):
                cam[key] = _value(draw, k, kind, 0, 90 if key == "fov" else 5)
        if k.structure and draw(st.booleans()):
            cam["matrix"] = [_value(draw, k, "number") for _ in range(16)]
        if k.structure and draw(st.booleans()):
            cam["up"] = cam.get("look_at", [0, 0, -1])  # up along the view
        if draw(st.booleans()):
            cam["fov_axis"] = draw(st.sampled_from(["x", "y", "smaller", "diagonal"]))
        doc["camera"] = cam
    if draw(st.booleans()):
        film: dict = {
            "resolution": [_value(draw, k, "int", 1, 64), _value(draw, k, "int", 1, 64)]
        }
        if draw(st.booleans()):
            film["filter"] = draw(
                st.sampled_from(["box", "tent", "gaussian", "mitchell"])
            )
            if draw(st.booleans()):
                film["filter"] = {
                    "type": "gaussian",
                    "radius": _value(draw, k, "number", 0, 4),
                    "sigma": _value(draw, k, "number", 0, 2),
                }
        if draw(st.booleans()):
            film["exposure"] = _value(draw, k, "number")
        doc["film"] = film
    if draw(st.booleans()):
        doc["sampler"] = {
            "type": draw(
                st.sampled_from(["independent", "stratified", "sobol", "halton"])
            ),
            "spp": _value(draw, k, "int", 1, 64),
            "seed": _value(draw, k, "int", 0, 9),
        }
    if draw(st.booleans()):
        kind = draw(
            st.sampled_from(
                [
                    "path",
                    "direct",
                    "ao",
                    "albedo",
                    "depth",
                    "normal",
                    "randomwalk",
                    "irradiance_cache",
                    "bdpt",
                ]
            )
        )
        integ: dict = {"type": kind}
        for key, vk in [
            ("max_depth", "int"),
            ("rr_depth", "int"),
            ("samples", "int"),
            ("max_distance", "number"),
        ]:
            if draw(st.integers(0, 3)) == 0:
                integ[key] = _value(draw, k, vk, -1, 8)
        doc["integrator"] = integ
    n_mat = draw(st.integers(0 if k.structure else 1, 3))
    doc["materials"] = {f"m{i}": _toml_material(draw, k, files, i) for i in range(n_mat)}
    shapes = []
    mesh_ref = None
    for i in range(draw(st.integers(0 if k.structure else 1, 4))):
        kind = draw(
            st.sampled_from(
                ["rectangle", "cube", "sphere", "mesh"]
                + (["torus"] if k.structure else [])
            )
        )
        s: dict = {"type": kind, "name": f"s{i}"}
        if n_mat or k.structure:
            s["material"] = (
                f"m{draw(st.integers(0, max(n_mat - (0 if k.structure else 1), 0)))}"
            )
        if kind == "mesh":
            if mesh_ref is None or draw(st.booleans()):
                mesh_ref, more = _mesh_file(draw, f"mesh{i}", k.structure)
                files.update(more)
            s["file"] = mesh_ref
        if kind == "sphere":
            s["center"] = _value(draw, k, "vec3")
            s["radius"] = _value(draw, k, "number", 0, 3)
        if draw(st.booleans()):
            s["transform"] = _transform(draw, k)
        if draw(st.integers(0, 3)) == 0:
            s["emission"] = _value(draw, k, "colour", 0, 10)
            s["emission_scale"] = _value(draw, k, "number", 0, 10)
        shapes.append(s)
    if (
        k.structure
        and shapes
        and enabled("toml-repeated-shapes")
        and draw(st.integers(0, 3)) == 0
    ):
        # One shape many times: each is read and compiled on its own.
        shapes *= draw(st.sampled_from([50, 500]))
    if shapes:
        doc["shapes"] = shapes
    lights = []
    for _ in range(draw(st.integers(0, 2))):
        kind = draw(
            st.sampled_from(
                ["point", "spot", "directional", "constant", "envmap"]
                + (["laser"] if k.structure else [])
            )
        )
        light: dict = {"type": kind}
        if kind in ("point", "spot"):
            light["position"] = _value(draw, k, "vec3")
            light["intensity"] = _value(draw, k, "colour", 0, 10)
        if kind in ("spot", "directional"):
            light["direction"] = _value(draw, k, "vec3", -1, 1)
        if kind == "spot":
            light["cone_angle"] = _value(draw, k, "number", 0, 90)
        if kind == "envmap":
            ref, more = _image_file(draw, "env", hostile=k.structure)
            files.update(more)
            light["file"] = ref
        if kind == "constant":
            light["radiance"] = _value(draw, k, "colour", 0, 2)
        if draw(st.integers(0, 3)) == 0:
            light["scale"] = _value(draw, k, "number", 0, 5)
        lights.append(light)
    if lights:
        doc["lights"] = lights
    if k.structure and draw(st.integers(0, 3)) == 0:
        doc[
            draw(
                st.sampled_from(
                    ["camera", "film", "shapes", "materials", "lights", "unknown"]
                )
            )
        ] = draw(st.sampled_from([1, "x", [], {}, [1, 2], {"type": "x"}]))
    text = (
        "\n".join(f"{json.dumps(key)} = {_toml(value)}" for key, value in doc.items())
        + "\n"
    )
    if k.structure and draw(st.integers(0, 5)) == 0:
        depth = draw(st.sampled_from([50, 100_000]))
        text += "deep = " + "[" * depth + "]" * depth + "\n"
    if k.structure and draw(st.integers(0, 5)) == 0:
        text += text.splitlines()[0] + "\n"  # a duplicated key
    return text, files


@st.composite
def toml_cases(draw) -> Case:
    text, files = _toml_doc(draw)
    data = text.encode()
    k = draw(knobs())
    if k.bytes:
        data = mutate(draw, data)
    return Case("scene", "scene.toml", {"scene.toml": data, **files}, label="toml")


# ---- pbrt ----------------------------------------------------------------------------


def _pbrt_numbers(
    draw, k, n: int, lo: float = -5, hi: float = 5, integer: bool = False
) -> str:
    text = int_text(k, int(lo), int(hi)) if integer else number_text(k, lo, hi)
    return " ".join(draw(text) for _ in range(n))


def _pbrt_param(draw, k, decl: str, n: int, lo: float = 0, hi: float = 5) -> str:
    """``"type name" [ values ]``, its declaration or values sometimes wrong."""
    if k.structure and draw(st.integers(0, 9)) == 0:
        decl = draw(
            st.sampled_from(
                ["floot radius", "radius", "float", "point3 P Q", "spectrum x", ""]
            )
        )
    if k.numbers and draw(st.integers(0, 5)) == 0:
        n = draw(st.sampled_from([0, 1, 2, n + 1, 2 * n + 1]))
    values = _pbrt_numbers(draw, k, n, lo, hi, integer=decl.startswith("integer"))
    if k.structure and draw(st.integers(0, 9)) == 0:
        values = draw(st.sampled_from(['"wide"', "true", "[ 1 ]", '"a" 1']))
    return f'"{decl}" [ {values} ]'


def _pbrt_shape(draw, k, files: dict, stem: str) -> str:
    kind = draw(
        st.sampled_from(
            ["sphere", "trianglemesh", "plymesh", "disk", "bilinearmesh"]
            + (["curve", "nurbs"] if k.structure else [])
        )
    )
    if kind == "sphere":
        return f'Shape "sphere" {_pbrt_param(draw, k, "float radius", 1)}'
    if kind == "disk":
        return f'Shape "disk" {_pbrt_param(draw, k, "float radius", 1)}'
    if kind == "plymesh":
        main, more = mesh_files(draw, stem, "ply")
        ref, more2 = reference(draw, main, None, hostile=k.structure)
        files.update(more if ref == main else more2)
        return f'Shape "plymesh" "string filename" "{ref}"'
    per = 3 if kind == "trianglemesh" else 4
    nv = draw(st.integers(per, 8))
    p = _pbrt_param(draw, k, "point3 P", 3 * nv, -2, 2)
    text = f'Shape "{kind}" {p}'
    if kind == "trianglemesh":
        idx = [
            str(draw(st.integers(0, nv - 1))) for _ in range(3 * draw(st.integers(1, 4)))
        ]
        if k.numbers and draw(st.booleans()):
            idx[draw(st.integers(0, len(idx) - 1))] = draw(
                st.sampled_from([str(nv), "-1", "99999999999", "1" * 400, "1.5"])
            )
        if k.numbers and draw(st.booleans()):
            idx = idx[:-1]
        text += f' "integer indices" [ {" ".join(idx)} ]'
        if draw(st.booleans()):
            text += " " + _pbrt_param(draw, k, "normal N", 3 * nv, -1, 1)
        if draw(st.booleans()):
            text += " " + _pbrt_param(draw, k, "point2 uv", 2 * nv, 0, 1)
    return text


def _pbrt_world(draw, k, files: dict, depth: int = 0) -> list[str]:
    lines = []
    for i in range(draw(st.integers(1, 6))):
        kinds = [
            "shape",
            "shape",
            "material",
            "named",
            "texture",
            "light",
            "area",
            "attribute",
            "transform",
            "object",
            "include",
            "reverse",
            "coordsys",
        ]
        kind = draw(st.sampled_from(kinds + (["unknown"] if k.structure else [])))
        if kind == "shape":
            lines.append(_pbrt_shape(draw, k, files, f"p{depth}{i}"))
        elif kind == "material":
            m = draw(
                st.sampled_from(
                    ["diffuse", "conductor", "dielectric", "coateddiffuse", "interface"]
                    + (["measured"] if k.structure else [])
                )
            )
            param = draw(
                st.sampled_from(
                    ["rgb reflectance", "float roughness", "float eta", "spectrum eta"]
                )
            )
            size = 3 if param.startswith("rgb") else 1
            if param == "spectrum eta" and draw(st.booleans()):
                lines.append(
                    f'Material "{m}" "spectrum eta" '
                    f'"{_one(draw, "metal-Cu-eta", "glass-BK7", "nope")}"'
                )
            else:
                lines.append(f'Material "{m}" {_pbrt_param(draw, k, param, size, 0, 2)}')
        elif kind == "named":
            name = draw(st.sampled_from(["a", "b", ""]))
            lines.append(
                f'MakeNamedMaterial "{name}" "string type" "{_one(draw, "diffuse", "x")}"'
            )
            lines.append(f'NamedMaterial "{draw(st.sampled_from([name, "missing"]))}"')
        elif kind == "texture":
            ref, more = _image_file(draw, f"t{depth}{i}", hostile=k.structure)
            files.update(more)
            tex = draw(
                st.sampled_from(
                    ["imagemap", "checkerboard", "scale", "constant"]
                    + (["marble"] if k.structure else [])
                )
            )
            lines.append(
                f'Texture "t" "spectrum" "{tex}" "string filename" "{ref}" '
                + _pbrt_param(draw, k, "float uscale", 1, 0, 4)
            )
            lines.append('Material "diffuse" "texture reflectance" "t"')
        elif kind == "light":
            light = draw(
                st.sampled_from(
                    ["point", "spot", "distant", "infinite"]
                    + (["goniometric"] if k.structure else [])
                )
            )
            text = f'LightSource "{light}" {_pbrt_param(draw, k, "rgb L", 3, 0, 5)}'
            if light == "infinite" and draw(st.booleans()):
                ref, more = _image_file(draw, f"env{depth}{i}", hostile=k.structure)
                files.update(more)
                text = f'LightSource "infinite" "string filename" "{ref}"'
            lines.append(text)
        elif kind == "area":
            lines.append(
                f'AreaLightSource "diffuse" {_pbrt_param(draw, k, "rgb L", 3, 0, 10)}'
            )
        elif kind == "attribute" and depth < 3:
            inner = _pbrt_world(draw, k, files, depth + 1)
            end = (
                "AttributeEnd"
                if not (k.structure and draw(st.integers(0, 3)) == 0)
                else ""
            )
            lines += ["AttributeBegin", *inner, end]
        elif kind == "transform":
            op = draw(
                st.sampled_from(
                    [
                        "Translate 3",
                        "Scale 3",
                        "Rotate 4",
                        "Transform [16]",
                        "ConcatTransform [16]",
                        "LookAt 9",
                        "Identity 0",
                    ]
                )
            )
            name, n = op.split()
            if n.startswith("["):
                lines.append(f"{name} [ {_pbrt_numbers(draw, k, int(n[1:-1]))} ]")
            else:
                lines.append(f"{name} {_pbrt_numbers(draw, k, int(n))}")
        elif kind == "object" and depth < 2:
            lines += _pbrt_objects(draw, k, files, depth)
        elif kind == "include":
            lines.append(_pbrt_include(draw, k, files, depth))
        elif kind == "reverse":
            lines.append("ReverseOrientation")
        elif kind == "coordsys":
            system = _one(draw, "c", "camera", "nope")
            lines.append(f'CoordinateSystem "c" CoordSysTransform "{system}"')
        else:
            lines.append(
                draw(
                    st.sampled_from(
                        [
                            'Shpe "sphere"',
                            "MakeNamedMedium",
                            '"dangling string',
                            "[ 1 2",
                            'Shape "sphere" "float radius" [ 1',
                            "]",
                            "WorldBegin",
                        ]
                    )
                )
            )
    return lines


def _pbrt_objects(draw, k, files: dict, depth: int) -> list[str]:
    shape = _pbrt_shape(draw, k, files, f"o{depth}")
    kinds = ["plain", "unknown"] + (["self", "tree"] if k.structure else [])
    kind = draw(st.sampled_from([c for c in kinds if enabled(f"pbrt-object-{c}")]))
    if kind == "plain":
        return [
            'ObjectBegin "a"',
            shape,
            "ObjectEnd",
            'ObjectInstance "a"',
            'Translate 1 0 0 ObjectInstance "a"',
        ]
    if kind == "unknown":
        return ['ObjectInstance "nope"']
    if kind == "self":  # an object that instances itself while it is being defined
        return [
            'ObjectBegin "a"',
            shape,
            'ObjectInstance "a"',
            "ObjectEnd",
            'ObjectInstance "a"',
        ]
    # Object i instances object i - 1 m times: m^levels shapes.
    levels, m = draw(st.integers(2, 8)), draw(st.integers(2, 30))
    lines = ['ObjectBegin "o0"', shape, "ObjectEnd"]
    for level in range(1, levels):
        lines += [
            f'ObjectBegin "o{level}"',
            *[f'ObjectInstance "o{level - 1}"'] * m,
            "ObjectEnd",
        ]
    return lines + [f'ObjectInstance "o{levels - 1}"']


def _pbrt_include(draw, k, files: dict, depth: int) -> str:
    kinds = ["file"] + (
        ["missing", "self", "cycle", "fanout", "hostile"] if k.structure else []
    )
    kind = draw(st.sampled_from([c for c in kinds if enabled(f"pbrt-include-{c}")]))
    if kind == "file":
        files[f"inc{depth}.pbrt"] = (
            "\n".join(_pbrt_world(draw, k, files, 3)) + "\n"
        ).encode()
        return f'Include "inc{depth}.pbrt"'
    if kind == "missing":
        return 'Include "missing.pbrt"'
    if kind == "self":
        return 'Include "scene.pbrt"'
    if kind == "cycle":
        files["c1.pbrt"] = b'Include "c2.pbrt"\n'
        files["c2.pbrt"] = b'Shape "sphere"\nInclude "c1.pbrt"\n'
        return 'Include "c1.pbrt"'
    if kind == "fanout":
        # File i includes file i + 1 m times: m^levels reads of the last one.
        levels, m = draw(st.integers(2, 12)), draw(st.integers(2, 10))
        for level in range(levels):
            files[f"f{level}.pbrt"] = (f'Include "f{level + 1}.pbrt"\n' * m).encode()
        files[f"f{levels}.pbrt"] = b'Shape "sphere" "float radius" [ 0.1 ]\n'
        return 'Include "f0.pbrt"'
    ref, more = reference(draw, "x.pbrt", None)
    files.update(more)
    return f'Include "{ref}"'


@st.composite
def pbrt_cases(draw) -> Case:
    k = draw(knobs())
    files: dict = {}
    head = []
    if draw(st.booleans()):
        head.append(f"LookAt {_pbrt_numbers(draw, k, 9)}")
    if draw(st.booleans()):
        camera = draw(
            st.sampled_from(["perspective"] + (["orthographic"] if k.structure else []))
        )
        head.append(f'Camera "{camera}" {_pbrt_param(draw, k, "float fov", 1, 1, 90)}')
    if draw(st.booleans()):
        head.append(
            f'Film "rgb" {_pbrt_param(draw, k, "integer xresolution", 1, 1, 64)} '
            f"{_pbrt_param(draw, k, 'integer yresolution', 1, 1, 64)}"
        )
    if draw(st.booleans()):
        head.append(
            f'Sampler "{draw(st.sampled_from(["halton", "stratified", "independent"]))}" '
            f"{_pbrt_param(draw, k, 'integer pixelsamples', 1, 1, 64)}"
        )
    if draw(st.booleans()):
        head.append(
            f'Integrator "{_one(draw, "path", "volpath", "ambientocclusion")}" '
            f"{_pbrt_param(draw, k, 'integer maxdepth', 1, 0, 8)}"
        )
    if draw(st.booleans()):
        head.append(
            f'PixelFilter "{draw(st.sampled_from(["gaussian", "box", "triangle"]))}" '
            f"{_pbrt_param(draw, k, 'float xradius', 1, 0, 3)}"
        )
    world = _pbrt_world(draw, k, files)
    lines = (
        head
        + (["WorldBegin"] if not (k.structure and draw(st.integers(0, 4)) == 0) else [])
        + world
    )
    if k.structure and draw(st.integers(0, 3)) == 0:
        # Directives out of order, now and then: always would break every block.
        lines = draw(st.permutations(lines))
    data = ("\n".join(lines) + "\n").encode()
    if k.bytes:
        data = mutate(draw, data)
    return Case("scene", "scene.pbrt", {"scene.pbrt": data, **files}, label="pbrt")


# ---- Mitsuba -----------------------------------------------------------------------


def _attr_value(draw, k, lo: float = 0, hi: float = 5, n: int = 1) -> str:
    return ", ".join(draw(number_text(k, lo, hi)) for _ in range(n))


def _prop(draw, k, tag: str, name: str, lo: float = 0, hi: float = 5) -> str:
    if k.structure and draw(st.integers(0, 9)) == 0:
        tag = draw(
            st.sampled_from(
                [
                    "float",
                    "integer",
                    "rgb",
                    "string",
                    "boolean",
                    "spectrum",
                    "vector",
                    "blob",
                ]
            )
        )
    if tag == "rgb":
        value = _attr_value(
            draw,
            k,
            lo,
            hi,
            draw(st.sampled_from([3, 3, 1] + ([2, 4] if k.numbers else []))),
        )
    elif tag == "spectrum":
        value = draw(
            st.sampled_from(
                [
                    "0.5",
                    "400:0.1, 500:0.2, 600:0.3",
                    "400:nan, 500:1",
                    "500:1e400",
                    "x:y",
                    "",
                ]
            )
        )
    elif tag == "boolean":
        value = draw(
            st.sampled_from(["true", "false"] + (["maybe", ""] if k.structure else []))
        )
    elif tag == "string":
        value = draw(st.sampled_from(["a", "", "$undefined"]))
    elif tag == "integer":
        value = draw(int_text(k, int(lo), int(hi)))
    else:
        value = _attr_value(draw, k, lo, hi, 3 if tag in ("vector", "point") else 1)
    return f'<{tag} name="{name}" value="{value}"/>'


def _xml_transform(draw, k) -> str:
    ops = []
    for _ in range(draw(st.integers(0, 3))):
        op = draw(
            st.sampled_from(
                ["translate", "scale", "rotate", "matrix", "lookat"]
                + (["shear"] if k.structure else [])
            )
        )
        if op == "translate":
            ops.append(
                f'<translate x="{draw(number_text(k))}" y="{draw(number_text(k))}" '
                f'z="{draw(number_text(k))}"/>'
            )
        elif op == "scale":
            ops.append(f'<scale value="{draw(number_text(k, 0, 3))}"/>')
        elif op == "rotate":
            ops.append(f'<rotate x="1" angle="{draw(number_text(k, -360, 360))}"/>')
        elif op == "matrix":
            n = 16 if not k.numbers else draw(st.sampled_from([16, 16, 9, 15]))
            ops.append(
                f'<matrix value="{_attr_value(draw, k, -2, 2, n).replace(",", "")}"/>'
            )
        elif op == "lookat":
            ops.append(
                f'<lookat origin="{_attr_value(draw, k, -5, 5, 3)}" '
                f'target="{_attr_value(draw, k, -5, 5, 3)}" up="0, 1, 0"/>'
            )
        else:
            ops.append("<shear/>")
    return f'<transform name="to_world">{"".join(ops)}</transform>'


def _xml_bsdf(draw, k, files: dict, ids: list, depth: int = 0, top: bool = False) -> str:
    kinds = [
        "diffuse",
        "conductor",
        "roughconductor",
        "dielectric",
        "plastic",
        "twosided",
        "bumpmap",
    ]
    if ids and not top:
        kinds.append("ref")
    kind = draw(st.sampled_from(kinds + (["hair"] if k.structure else [])))
    if kind == "ref":
        target = draw(st.sampled_from(ids + (["missing"] if k.structure else [])))
        return f'<ref id="{target}"/>'
    ident = f"b{len(ids)}"
    if k.structure and draw(st.integers(0, 3)) == 0:
        ident = "b0"  # a duplicate id
    ids.append(ident)
    inner = ""
    if kind in ("twosided", "bumpmap") and depth < 3:
        inner = _xml_bsdf(draw, k, files, ids, depth + 1)
    elif kind == "diffuse":
        if draw(st.booleans()):
            inner = _prop(draw, k, "rgb", "reflectance", 0, 1)
        else:
            ref, more = _image_file(draw, f"bsdf{len(ids)}", hostile=k.structure)
            files.update(more)
            tex = draw(st.sampled_from(["bitmap", "checkerboard"]))
            inner = (
                f'<texture type="{tex}" name="reflectance">'
                f'<string name="filename" value="{ref}"/></texture>'
            )
    elif kind in ("conductor", "roughconductor"):
        metal = draw(st.sampled_from(["Au", "Cu"] + (["x"] if k.structure else [])))
        inner = f'<string name="material" value="{metal}"/>'
        if kind == "roughconductor" and draw(st.booleans()):
            inner += _prop(draw, k, "float", "alpha", 0, 1)
    elif kind == "dielectric":
        inner = _prop(draw, k, "float", "int_ior", 1, 3)
    return f'<bsdf type="{kind}" id="{ident}">{inner}</bsdf>'


def _xml_shape(draw, k, files: dict, ids: list, i: int) -> str:
    kind = draw(
        st.sampled_from(
            ["rectangle", "cube", "sphere", "disk", "obj", "ply"]
            + (["serialized", "x"] if k.structure else [])
        )
    )
    inner = ""
    if kind in ("obj", "ply"):
        main, more = mesh_files(draw, f"x{i}", kind)
        ref, more2 = reference(draw, main, None, hostile=k.structure)
        files.update(more if ref == main else more2)
        inner += f'<string name="filename" value="{ref}"/>'
    if kind == "sphere":
        inner += _prop(draw, k, "float", "radius", 0, 3)
    if draw(st.booleans()):
        inner += _xml_transform(draw, k)
    inner += _xml_bsdf(draw, k, files, ids)
    if draw(st.integers(0, 3)) == 0:
        inner += (
            f'<emitter type="area">{_prop(draw, k, "rgb", "radiance", 0, 10)}</emitter>'
        )
    return f'<shape type="{kind}">{inner}</shape>'


def _xml_include(draw, k, files: dict) -> str:
    kinds = ["file"] + (
        ["missing", "self", "cycle", "fanout", "hostile"] if k.structure else []
    )
    kind = draw(st.sampled_from([c for c in kinds if enabled(f"mitsuba-include-{c}")]))
    if kind == "file":
        files["inc.xml"] = b'<scene version="3.0.0"><shape type="sphere"/></scene>'
        return '<include filename="inc.xml"/>'
    if kind == "missing":
        return '<include filename="missing.xml"/>'
    if kind == "self":
        return '<include filename="scene.xml"/>'
    if kind == "cycle":
        files["c1.xml"] = b'<scene version="3.0.0"><include filename="c2.xml"/></scene>'
        files["c2.xml"] = b'<scene version="3.0.0"><include filename="c1.xml"/></scene>'
        return '<include filename="c1.xml"/>'
    if kind == "fanout":
        levels, m = draw(st.integers(2, 12)), draw(st.integers(2, 10))
        for level in range(levels):
            files[f"f{level}.xml"] = (
                '<scene version="3.0.0">'
                + f'<include filename="f{level + 1}.xml"/>' * m
                + "</scene>"
            ).encode()
        files[f"f{levels}.xml"] = b'<scene version="3.0.0"><shape type="sphere"/></scene>'
        return '<include filename="f0.xml"/>'
    ref, more = reference(draw, "x.xml", None)
    files.update(more)
    return f'<include filename="{ref}"/>'


@st.composite
def mitsuba_cases(draw) -> Case:
    k = draw(knobs())
    files: dict = {}
    ids: list = []
    parts = []
    defaults = {}
    if draw(st.booleans()):
        defaults["spp"] = draw(int_text(k, 1, 64))
        if k.structure and draw(st.booleans()):
            defaults["a"], defaults["b"] = (
                "$b",
                "$a",
            )  # substitution that refers to itself
        parts += [f'<default name="{n}" value="{v}"/>' for n, v in defaults.items()]
    if draw(st.booleans()):
        spp = "$spp" if "spp" in defaults else draw(int_text(k, 1, 64))
        sensor = (
            f'<sensor type="{_one(draw, "perspective", "thinlens", "orthographic")}">'
            f"{_prop(draw, k, 'float', 'fov', 1, 90)}"
            f"{_xml_transform(draw, k) if draw(st.booleans()) else ''}"
            f'<sampler type="{_one(draw, "independent", "stratified", "sobol", "x")}">'
            f'<integer name="sample_count" value="{spp}"/></sampler>'
            f'<film type="hdrfilm">{_prop(draw, k, "integer", "width", 1, 64)}'
            f"{_prop(draw, k, 'integer', 'height', 1, 64)}"
            f'<rfilter type="{_one(draw, "gaussian", "box", "tent", "lanczos")}"/>'
            "</film></sensor>"
        )
        parts.append(sensor)
    if draw(st.booleans()):
        kind = draw(
            st.sampled_from(["path", "direct", "depth", "aov", "volpath", "ao", "bdpt"])
        )
        parts.append(
            f'<integrator type="{kind}">'
            f"{_prop(draw, k, 'integer', 'max_depth', -1, 8)}</integrator>"
        )
    for _ in range(draw(st.integers(0, 2))):
        parts.append(_xml_bsdf(draw, k, files, ids, top=True))
    for i in range(draw(st.integers(0 if k.structure else 1, 3))):
        parts.append(_xml_shape(draw, k, files, ids, i))
    for _ in range(draw(st.integers(0, 2))):
        kind = draw(
            st.sampled_from(
                ["point", "constant", "envmap", "directional", "spot", "area"]
            )
        )
        inner = _prop(
            draw,
            k,
            "rgb",
            "intensity" if kind in ("point", "spot") else "radiance",
            0,
            10,
        )
        if kind == "envmap":
            ref, more = _image_file(draw, "env", hostile=k.structure)
            files.update(more)
            inner = f'<string name="filename" value="{ref}"/>'
        parts.append(f'<emitter type="{kind}">{inner}</emitter>')
    if draw(st.integers(0, 3)) == 0:
        parts.append(_xml_include(draw, k, files))
    if k.structure and len(ids) >= 2 and draw(st.booleans()):
        # A reference cycle between two twosided BSDFs.
        parts.append(
            '<bsdf type="twosided" id="ca"><ref id="cb"/></bsdf>'
            '<bsdf type="twosided" id="cb"><ref id="ca"/></bsdf>'
            '<shape type="sphere"><ref id="ca"/></shape>'
        )
    if k.structure and draw(st.integers(0, 3)) == 0:
        parts = draw(st.permutations(parts))
    version = draw(
        st.sampled_from(
            ["3.0.0", "2.1.0"]
            + (["0.6.0", "3", "", "x.y.z", "99999999999.0.0"] if k.structure else [])
        )
    )
    prolog = ""
    if k.structure and draw(st.integers(0, 3)) == 0:
        prolog = draw(
            st.sampled_from(
                [
                    # Billion laughs: expat's amplification limit should refuse it.
                    '<!DOCTYPE s [<!ENTITY a "aaaaaaaaaa">'
                    + "".join(
                        f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">'
                        for i in range(8)
                    )
                    + "]>",
                    '<!DOCTYPE s [<!ENTITY x SYSTEM "/etc/hostname">]>',
                    '<?xml version="1.0" encoding="latin-1"?>',
                    '<?xml version="1.0" encoding="nope"?>',
                ]
            )
        )
        if "ENTITY" in prolog and "SYSTEM" in prolog:
            parts.append('<string name="x" value="&x;"/>')
        elif "ENTITY" in prolog:
            parts.append('<shape type="sphere"><string name="x" value="&i;"/></shape>')
    text = f'{prolog}<scene version="{version}">\n' + "\n".join(parts) + "\n</scene>\n"
    data = text.encode()
    if k.bytes:
        data = mutate(draw, data)
    return Case("scene", "scene.xml", {"scene.xml": data, **files}, label="mitsuba")
