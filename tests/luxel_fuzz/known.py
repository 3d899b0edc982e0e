"""Faults the fuzz suite found, with minimal reproducers: fixed ones kept as regression
tests, pending ones tolerated while their fix is under way.

Each :class:`Known` entry names a fault by the case's label (``png``, ``checkpoint``,
``toml``, ...), the outcome, the exception (or warning) type and the luxel module it
came from, and carries minimal reproducers. :data:`FOUND` holds the faults found and
fixed: the fuzz test file of each reader runs their reproducers as ordinary tests
(``test_found_faults_stay_fixed``). :data:`KNOWN` holds faults found and not yet fixed:
their reproducers run as ``xfail(strict=True)`` tests, which fail, as XPASS, the day the
fault is fixed (then the entry moves to :data:`FOUND`), and meanwhile
:func:`luxel_fuzz.check` counts an input that hits one as known instead of failing, so
the fuzz tests keep running every other input. ``docs/robustness.md`` lists what the
long runs found.

:data:`SLOW` lists input classes that hung a reader before their fix (include fan-out,
instancing trees): each input costs up to a second even now, so the CI profile does not
generate them and the long run does (``LUXEL_FUZZ_PROFILE=long``, or
``LUXEL_FUZZ_ALL=1`` for the tests).
"""

from __future__ import annotations

import io
import json
import os
import struct
import zipfile
from dataclasses import dataclass, field

import numpy as np

from luxel_fuzz.common import png_chunk
from luxel_fuzz.sandbox import Case, Link, Outcome

__all__ = ["FOUND", "KNOWN", "SLOW", "Known", "enabled", "known"]


@dataclass(frozen=True)
class Known:
    #: The case label(s) it shows in (``Case.label``).
    labels: tuple[str, ...]
    outcome: str
    #: Exception or warning type ("" for timeouts and crashes).
    type: str
    #: Module prefixes of luxel it comes from, as the worker reports them (``where``);
    #: empty: any (numpy's own warnings, timeouts).
    modules: tuple[str, ...]
    #: What is wrong, for the report.
    reason: str
    #: Minimal inputs that show it.
    cases: tuple[Case, ...] = field(default=(), compare=False)
    #: Seconds its reproducers may take, where the fixed reader's right answer takes
    #: longer than ``check_known``'s default (None: the default).
    seconds: float | None = None

    def matches(self, case: Case, out: Outcome) -> bool:
        return (
            case.label in self.labels
            and out.outcome == self.outcome
            and (out.type or out.wrapped or "") == self.type
            and (not self.modules or out.where.startswith(self.modules))
        )


# ---- reproducers ---------------------------------------------------------------------


def _png_bomb(side: int = 9000) -> bytes:
    """A ``side`` x ``side`` 8-bit grey PNG of zeros: ~80 KB for 81 M pixels."""
    from luxel_fuzz.images import _PNG_SIGNATURE, _zero_stream

    ihdr = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)
    return (
        _PNG_SIGNATURE
        + png_chunk(b"IHDR", ihdr)
        + png_chunk(b"IDAT", _zero_stream(side, side, 8, 0))
        + png_chunk(b"IEND", b"")
    )


def _npz(**entries) -> bytes:
    """A checkpoint as ``save_checkpoint`` writes it, with ``entries`` replaced."""
    meta = json.dumps({"version": 2, "fingerprint": {}, "argv": None})
    arrays = {
        "sums": np.zeros((1, 1, 3)),
        "weights": np.ones((1, 1)),
        "bad": np.zeros((1, 1), np.int64),
        "done": np.int64(1),
        "meta": np.array(meta),
    }
    arrays.update(entries)
    out = io.BytesIO()
    np.savez(out, **{k: v for k, v in arrays.items() if not isinstance(v, bytes)})
    data = out.getvalue()
    raw = {k: v for k, v in arrays.items() if isinstance(v, bytes)}
    if raw:  # entries given as the bytes of a .npy member
        out = io.BytesIO()
        with zipfile.ZipFile(io.BytesIO(data)) as src, zipfile.ZipFile(out, "w") as dst:
            for info in src.infolist():
                dst.writestr(info.filename, src.read(info.filename))
            for name, member in raw.items():
                dst.writestr(name + ".npy", member)
        data = out.getvalue()
    return data


def _npy_file(arr: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.save(out, arr)
    return out.getvalue()


def _npy_header(header: str) -> bytes:
    text = header.encode("latin1")
    text += b" " * (-(len(text) + 11) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text


def _patch(data: bytes, magic: bytes, offset: int, fmt: str, value: int) -> bytes:
    """``data`` with the field at ``offset`` of the first ``magic`` record replaced."""
    b = bytearray(data)
    struct.pack_into(fmt, b, data.index(magic) + offset, value)
    return bytes(b)


def _deflated_corrupt() -> bytes:
    """A deflated checkpoint whose 'meta' member (read first) is not a deflate stream."""
    with zipfile.ZipFile(io.BytesIO(_npz())) as z:
        members = {i.filename: z.read(i.filename) for i in z.infolist()}
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, member in members.items():
            z.writestr(name, member)
    data = bytearray(out.getvalue())
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as z:
        info = z.getinfo("meta.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start] = 0xFF  # a deflate block of the reserved type 3
    return bytes(data)


def _pbrt_include_fanout(levels: int = 8, m: int = 7) -> dict:
    files = {
        f"f{i}.pbrt": f'Include "f{i + 1}.pbrt"\n'.encode() * m for i in range(levels)
    }
    files[f"f{levels}.pbrt"] = b'Shape "sphere" "float radius" [ 0.1 ]\n'
    return {"scene.pbrt": b'WorldBegin\nInclude "f0.pbrt"\n', **files}


def _pbrt_instancing_tree(levels: int = 8, m: int = 30) -> bytes:
    text = 'WorldBegin\nObjectBegin "o0"\nShape "sphere"\nObjectEnd\n'
    for i in range(1, levels):
        text += (
            f'ObjectBegin "o{i}"\n' + f'ObjectInstance "o{i - 1}"\n' * m + "ObjectEnd\n"
        )
    return (text + f'ObjectInstance "o{levels - 1}"\n').encode()


def _mitsuba_include_fanout(levels: int = 8, m: int = 8) -> dict:
    files = {
        f"f{i}.xml": (
            '<scene version="3.0.0">'
            + f'<include filename="f{i + 1}.xml"/>' * m
            + "</scene>"
        ).encode()
        for i in range(levels)
    }
    files[f"f{levels}.xml"] = b'<scene version="3.0.0"><shape type="sphere"/></scene>'
    return {
        "scene.xml": b'<scene version="3.0.0"><include filename="f0.xml"/></scene>',
        **files,
    }


def _toml_repeated_mesh(shapes: int = 500) -> dict:
    mesh = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * 20000
    table = '[[shapes]]\ntype = "mesh"\nfile = "m.obj"\nmaterial = "a"\n'
    return {
        "scene.toml": ('[materials.a]\ntype = "diffuse"\n' + table * shapes).encode(),
        "m.obj": mesh,
    }


_HDR = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n"
_BIG = "9" * 400
_DIFFUSE = '[materials.a]\ntype = "diffuse"\n'


def _scene(text: str, ext: str = "toml", **more) -> Case:
    return Case(
        "scene",
        f"scene.{ext}",
        {f"scene.{ext}": text.encode(), **more},
        label={"toml": "toml", "pbrt": "pbrt", "xml": "mitsuba"}[ext],
    )


def _checkpoint(data: bytes) -> Case:
    return Case("checkpoint", "c.npz", {"c.npz": data}, label="checkpoint")


def _image(ext: str, data: bytes, reader: str = "image") -> Case:
    label = {"image": ext, "decode": "png"}[reader]
    return Case(reader, f"img.{ext}", {f"img.{ext}": data}, {"srgb": True}, label=label)


# ---- the faults ----------------------------------------------------------------------

_IMAGES = "io/images.py"
_CKPT = "rendering/checkpoint.py"
_NATIVE = (
    "scene/formats/native.py",
    "lights/validation.py",
    "materials/validation.py",
    "textures/procedural.py",
)

#: Faults the fuzz suite's long runs found in the readers (issue 15), all fixed since:
#: their reproducers run as ordinary tests, so that none comes back.
FOUND: list[Known] = [
    # ---- images (luxel/io/images.py) ----
    Known(
        ("png", "jpg"),
        "memory",
        "MemoryError",
        (_IMAGES,),
        "a PNG of 9000 x 9000 zeros (80 KB) is decoded to float64 and copied: over 2 GiB,"
        " by read_image and by decode_image (glTF and OBJ textures); no limit on the "
        "size an image declares",
        (_image("png", _png_bomb()), _image("png", _png_bomb(), reader="decode")),
        # Fixed, the readers decode the 81 M pixels (243 MB of 8-bit codes): 1.2 to 6 s
        # on the 2-core CI machine, over the 3 s that catch a hang in the others.
        seconds=30.0,
    ),
    Known(
        ("hdr",),
        "memory",
        "MemoryError",
        (_IMAGES,),
        "a Radiance header '-Y 1000000000 +X 1000000000' over 4 bytes allocates "
        "H x W x 4 before reading a scanline",
        (_image("hdr", _HDR + b"\n-Y 1000000000 +X 1000000000\n\0\0\0\0"),),
    ),
    Known(
        ("hdr",),
        "warning",
        "RuntimeWarning",
        (_IMAGES,),
        "EXPOSURE=0 (or 1e-400) divides by zero",
        (_image("hdr", _HDR + b"EXPOSURE=0\n\n-Y 1 +X 1\n\x80\x80\x80\x81"),),
    ),
    # ---- checkpoints (luxel/rendering/checkpoint.py) ----
    Known(
        ("checkpoint",),
        "exception",
        "TypeError",
        (_CKPT,),
        "a .npy file (np.load returns an array, not an archive), a 'done' of shape (2,), "
        "a structured dtype: TypeError",
        (
            _checkpoint(_npy_file(np.zeros(3))),
            _checkpoint(_npz(done=np.array([1, 2]))),
            _checkpoint(_npz(sums=np.zeros((1, 1, 3), [("x", "f8"), ("y", "i4")]))),
        ),
    ),
    Known(
        ("checkpoint",),
        "warning",
        "ComplexWarning",
        (_CKPT,),
        "complex arrays are cast to float, discarding the imaginary part, with a warning",
        (_checkpoint(_npz(sums=np.zeros((1, 1, 3), complex))),),
    ),
    Known(
        ("checkpoint",),
        "warning",
        "RuntimeWarning",
        (_CKPT,),
        "NaN in 'bad' is cast to int64 with a warning",
        (_checkpoint(_npz(bad=np.full((1, 1), np.nan))),),
    ),
    Known(
        ("checkpoint",),
        "exception",
        "OverflowError",
        (_CKPT,),
        "'done' = inf: int(inf)",
        (_checkpoint(_npz(done=np.array(np.inf))),),
    ),
    Known(
        ("checkpoint",),
        "exception",
        "TokenError",
        (_CKPT,),
        "a .npy member whose header is '{': numpy's header parser raises TokenError",
        (_checkpoint(_npz(sums=_npy_header("{"))),),
    ),
    Known(
        ("checkpoint",),
        "exception",
        "RecursionError",
        (_CKPT,),
        "'meta' nested 100,000 deep",
        (_checkpoint(_npz(meta=np.array("[" * 100_000 + "]" * 100_000))),),
    ),
    Known(
        ("checkpoint",),
        "exception",
        "KeyError",
        (_CKPT,),
        "'meta' without 'fingerprint': KeyError after the checks",
        (_checkpoint(_npz(meta=np.array('{"version": 2}'))),),
    ),
    Known(
        ("checkpoint",),
        "exception",
        "error",
        (_CKPT,),
        "corrupt deflated data: zlib.error is not caught",
        (_checkpoint(_deflated_corrupt()),),
    ),
    Known(
        ("checkpoint",),
        "exception",
        "NotImplementedError",
        (_CKPT,),
        "a zip member that needs 'version 6.4' to extract",
        (_checkpoint(_patch(_npz(), b"PK\x01\x02", 6, "<H", 64)),),
    ),
    Known(
        ("checkpoint",),
        "memory",
        "MemoryError",
        (_CKPT,),
        "a .npy header declaring (100000, 100000, 3) float64 over no data: numpy "
        "allocates it before reading",
        (
            _checkpoint(
                _npz(
                    sums=_npy_header(
                        "{'descr': '<f8', 'fortran_order': False, "
                        "'shape': (100000, 100000, 3), }"
                    )
                )
            ),
        ),
    ),
    Known(
        ("checkpoint",),
        "message",
        "",
        (_CKPT,),
        "zipfile's error quotes the local header's name: a name length of 2000 makes a "
        "message of 2000 bytes of the file",
        (_checkpoint(_patch(_npz(), b"PK\x03\x04", 26, "<H", 2000)),),
    ),
    # ---- luxel's TOML (luxel/scene/formats/native.py) ----
    Known(
        ("toml",),
        "exception",
        "OverflowError",
        _NATIVE,
        "a 400-digit integer where a number belongs: float() overflows",
        (
            _scene(f"[camera]\nlens_radius = {_BIG}\n" + _DIFFUSE),
            _scene(f'[[lights]]\ntype = "point"\nposition = [{_BIG}, 0, 0]\n'),
            _scene(
                f'[materials.a]\ntype = "diffuse"\nreflectance = {{ checkerboard = '
                f"[[1, 1, 1], [{_BIG}, 0, 0]] }}\n"
                '[[shapes]]\ntype = "cube"\nmaterial = "a"\n'
            ),
        ),
    ),
    Known(
        ("toml",),
        "exception",
        "OSError",
        ("scene/formats/native.py",),
        "a file name of 300 characters: ENAMETOOLONG from os.stat",
        (_scene('[[lights]]\ntype = "envmap"\nfile = "' + "x" * 300 + '.png"\n'),),
    ),
    Known(
        ("toml",),
        "warning",
        "RuntimeWarning",
        (),
        "a transform that scales by 1e-245 (or 1e300): numpy's overflow warnings while "
        "it is inverted",
        (
            _scene(
                _DIFFUSE.replace("[materials.a]", "[materials.m]")
                + '[[shapes]]\ntype = "rectangle"\nmaterial = "m"\n'
                "transform = { scale = [1.0, 1.0, 1e-245] }\n"
            ),
        ),
    ),
    Known(
        ("toml",),
        "exception",
        "ValueError",
        ("scene/formats/native.py",),
        "a file name with a NUL byte: os.stat's ValueError",
        (_scene('[[lights]]\ntype = "envmap"\nfile = "a\\u0000b.png"\n'),),
    ),
    Known(
        ("toml",),
        "exception",
        "RuntimeError",
        ("scene/formats/native.py",),
        "a file name that is a symbolic-link loop: Path.resolve's RuntimeError",
        (
            _scene(
                '[[lights]]\ntype = "envmap"\nfile = "loop.png"\n',
                **{"loop.png": Link("loop.png")},
            ),
        ),
    ),
    Known(
        ("toml",),
        "timeout",
        "",
        (),
        "500 shapes naming one 20,000-triangle mesh: the file is read and parsed 500 "
        "times",
        (Case("scene", "scene.toml", _toml_repeated_mesh(), label="toml"),),
    ),
    # ---- pbrt (luxel/scene/formats/pbrt.py, luxel/util/transform.py) ----
    Known(
        ("pbrt",),
        "exception",
        "LinAlgError",
        ("util/transform.py",),
        "a singular transform (a disk of radius 0, Scale 0) inverted for the normals",
        (_scene('WorldBegin\nShape "disk" "float radius" [ 0 ]\n', "pbrt"),),
    ),
    Known(
        ("pbrt",),
        "warning",
        "RuntimeWarning",
        (),
        "LookAt with an infinite or degenerate direction, transforms near 1e308 or "
        "1e-182: numpy's divide, matmul and overflow warnings",
        (
            _scene('LookAt 0 0 0 0 0 1e309 0 0 0\nWorldBegin\nShape "sphere"\n', "pbrt"),
            _scene(
                "LookAt 0 0 0 0 0 1e308 0 0 0\nWorldBegin\nReverseOrientation\n", "pbrt"
            ),
        ),
    ),
    Known(
        ("pbrt",),
        "exception",
        "OverflowError",
        ("scene/formats/pbrt.py",),
        "an 'integer' parameter of 400 digits (or 1e400): int(inf)",
        (
            _scene(
                f'Film "rgb" "integer xresolution" [ {_BIG} ]\n'
                'WorldBegin\nShape "sphere"\n',
                "pbrt",
            ),
        ),
    ),
    Known(
        ("pbrt",),
        "timeout",
        "",
        (),
        "Include fan-out (8 files, each including the next 7 times: 7^8 reads) and "
        "instancing trees (ObjectInstance 30 times per level, 8 levels) are followed "
        "without a bound",
        (
            Case("scene", "scene.pbrt", _pbrt_include_fanout(), label="pbrt"),
            _scene(_pbrt_instancing_tree().decode(), "pbrt"),
        ),
    ),
    Known(
        ("pbrt",),
        "memory",
        "MemoryError",
        ("scene/formats/pbrt.py",),
        "ObjectInstance of an object inside its own ObjectBegin: appends to the list it "
        "iterates, until memory runs out",
        (
            _scene(
                'WorldBegin\nObjectBegin "a"\nShape "sphere"\nObjectInstance "a"\n'
                "ObjectEnd\n",
                "pbrt",
            ),
        ),
    ),
    # ---- Mitsuba (luxel/scene/formats/mitsuba.py) ----
    Known(
        ("mitsuba",),
        "warning",
        "RuntimeWarning",
        (),
        "transforms of 1e200 (a scale, a lookat origin): numpy's overflow warnings in "
        "det and dot",
        (
            _scene(
                '<scene version="3.0.0"><shape type="rectangle">'
                '<transform name="to_world"><scale value="1e200"/></transform>'
                '<bsdf type="diffuse"/></shape></scene>',
                "xml",
            ),
        ),
    ),
    Known(
        ("mitsuba",),
        "exception",
        "LookupError",
        ("scene/formats/mitsuba.py",),
        "<?xml encoding='nope'?>: expat's LookupError",
        (
            _scene(
                '<?xml version="1.0" encoding="nope"?><scene version="3.0.0">'
                '<shape type="sphere"/></scene>',
                "xml",
            ),
        ),
    ),
    Known(
        ("mitsuba",),
        "exception",
        "RuntimeError",
        ("scene/formats/mitsuba.py",),
        "an <include> of a symbolic-link loop: Path.resolve's RuntimeError",
        (
            _scene(
                '<scene version="3.0.0"><include filename="loop.xml"/></scene>',
                "xml",
                **{"loop.xml": Link("loop.xml")},
            ),
        ),
    ),
    Known(
        ("mitsuba",),
        "exception",
        "OSError",
        ("scene/formats/mitsuba.py",),
        "an <include> of a 300-character name: ENAMETOOLONG",
        (
            _scene(
                '<scene version="3.0.0"><include filename="' + "x" * 300 + '.xml"/>'
                "</scene>",
                "xml",
            ),
        ),
    ),
    Known(
        ("mitsuba",),
        "timeout",
        "",
        (),
        "<include> fan-out (8 files, each including the next 8 times: 8^8 reads)",
        (Case("scene", "scene.xml", _mitsuba_include_fanout(), label="mitsuba"),),
    ),
]

#: Faults found and not fixed yet: an input that hits one counts as known (module
#: docstring) and its reproducers run as xfail(strict=True) tests. None at present.
KNOWN: list[Known] = []

#: Input classes that hung a reader for the whole time limit (see the module docstring).
SLOW: set[str] = {
    "pbrt-include-fanout",
    "pbrt-object-tree",
    "pbrt-object-self",
    "mitsuba-include-fanout",
}


def enabled(input_class: str) -> bool:
    """Whether strategies generate ``input_class``: all of them in the long profile."""
    if os.environ.get("LUXEL_FUZZ_PROFILE") == "long" or os.environ.get("LUXEL_FUZZ_ALL"):
        return True
    return input_class not in SLOW


def known(case: Case, out: Outcome, *, timeouts: bool = False) -> Known | None:
    """The known fault ``out`` is, if any. A timeout matches only with ``timeouts``:
    the classes that hang are not generated in CI (:data:`SLOW`), so a timeout there
    is a new fault, whatever input it came from."""
    if out.outcome == "timeout" and not timeouts:
        return None
    return next((k for k in KNOWN if k.matches(case, out)), None)
