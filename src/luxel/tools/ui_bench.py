"""``luxel ui-bench``: how close each anti-aliasing method comes to the true coverage.

For a suite of UI shapes (a rounded button and a check box like the seed post's, a
check mark, a rotated rectangle, an acute triangle, a sub-pixel sliver, small circles,
two abutting triangles sharing an edge) every method draws the shape in opaque white
on a transparent framebuffer, and its alpha is compared pixel by pixel with the
reference coverage of the *analytic* shape (:func:`luxel.ui.reference.coverage`, 16 x 16
stratified samples per pixel).

Methods
-------
``none``            the bare triangles, pixel-centre sampled (what a GPU does without AA)
``outward W``       feathering with the ring outside the outline, width W px (the seed)
``centered W``      feathering with the ring straddling the outline (ImGui, NanoVG)
``ssaa N``          the bare triangles, N x N supersampled (a brute-force anchor)
``cairo``           cairo's own analytic-coverage rasterizer (pycairo or cairocffi),
                    when installed (``pip install 'luxel[peers]'``)

Figures per shape and method
----------------------------
``mean``   mean |alpha - reference| over the shape's edge band: the pixels within 2 px
           (Chebyshev) of a pixel whose reference coverage is strictly between 0 and 1;
           the band depends on the shape only, so every method is averaged over the
           same pixels
``max``    the largest |alpha - reference| anywhere
``bias``   mean signed (alpha - reference) over the band: > 0 means the shape looks fat
``seam``   for the abutting pair only: the largest shortfall 1 - alpha over the pixels
           whose centre is within 1 px of the shared edge and whose 5 x 5 neighbourhood
           is fully covered by the reference (a perfect method scores 0)

Outputs in DIR: ``report.json`` (every figure, the settings, the machine),
``report.md`` (the tables), ``grid.png`` (reference and methods side by side at
``--zoom`` x nearest-neighbour, white over dark grey in sRGB) and ``checkbox.png`` (the
seed's before/after: the check-box widget without and with feathering).
"""

from __future__ import annotations

import json
import math
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from luxel.ui.drawlist import DrawList
from luxel.ui.raster import render
from luxel.ui.reference import (
    Circle,
    Polygon,
    RoundedRect,
    Shape,
    coverage,
    miter_stroke_outline,
)

__all__ = [
    "SUITE",
    "BenchShape",
    "benchmark",
    "draw_alpha",
    "measure",
    "methods",
    "polygon_shape",
    "run",
]

WHITE = (1.0, 1.0, 1.0, 1.0)


# ---- the suite -------------------------------------------------------------------------


@dataclass(frozen=True)
class BenchShape:
    """One test shape: its analytic form, how luxel and cairo draw it, its canvas."""

    name: str
    size: tuple[int, int]  # (width, height) pixels
    reference: Shape
    draw: Callable[[DrawList], None]  # luxel's path calls
    cairo: Callable[[object], None]  # path calls on a cairo context, then fill/stroke
    convex: bool  # counts for the convex-shape target
    seam: tuple[tuple[float, float], tuple[float, float]] | None = None
    subpixel: bool = False  # narrower than a pixel: the known weakness


def polygon_shape(name, size, pts, *, convex=True, split=None, subpixel=False):
    """A polygon of the suite (or any), drawn by ``fill_convex`` and cairo's fill;
    ``split`` draws it as abutting convex parts instead."""
    pts = [tuple(map(float, p)) for p in pts]

    def draw(dl: DrawList) -> None:
        parts = [pts] if split is None else split
        for part in parts:
            for k, (x, y) in enumerate(part):
                (dl.move_to if k == 0 else dl.line_to)(x, y)
            dl.fill_convex(WHITE)

    def cairo(cr) -> None:
        parts = [pts] if split is None else split
        for part in parts:  # one fill per part: abutting parts are blended twice
            cr.move_to(*part[0])
            for p in part[1:]:
                cr.line_to(*p)
            cr.close_path()
            cr.fill()

    seam = None if split is None else (split[0][0], split[0][2])
    return BenchShape(name, size, Polygon.of(pts), draw, cairo, convex, seam, subpixel)


def _rounded_rect_shape(name, size, x0, y0, x1, y1, r) -> BenchShape:
    def draw(dl: DrawList) -> None:
        dl.rect(x0, y0, x1, y1, WHITE, rounding=r)

    def cairo(cr) -> None:
        h = 0.5 * math.pi
        cr.new_sub_path()
        cr.arc(x1 - r, y0 + r, r, -h, 0)
        cr.arc(x1 - r, y1 - r, r, 0, h)
        cr.arc(x0 + r, y1 - r, r, h, 2 * h)
        cr.arc(x0 + r, y0 + r, r, 2 * h, 3 * h)
        cr.close_path()
        cr.fill()

    return BenchShape(name, size, RoundedRect(x0, y0, x1, y1, r), draw, cairo, True)


def _circle_shape(name, size, cx, cy, r) -> BenchShape:
    def draw(dl: DrawList) -> None:
        dl.circle(cx, cy, r, WHITE)

    def cairo(cr) -> None:
        cr.arc(cx, cy, r, 0, 2 * math.pi)
        cr.fill()

    return BenchShape(name, size, Circle(cx, cy, r), draw, cairo, True)


def _stroke_shape(name, size, pts, width) -> BenchShape:
    def draw(dl: DrawList) -> None:
        dl.polyline(pts, WHITE, width, joins="miter")

    def cairo(cr) -> None:
        cr.set_line_width(width)
        cr.move_to(*pts[0])
        for p in pts[1:]:
            cr.line_to(*p)
        cr.stroke()  # cairo's defaults: miter joins (limit 10), butt caps

    return BenchShape(name, size, miter_stroke_outline(pts, width), draw, cairo, False)


def _rotated_rect(cx, cy, w, h, degrees) -> list[tuple[float, float]]:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]


def _acute(apex, length, degrees, direction) -> list[tuple[float, float]]:
    half = math.radians(degrees) / 2
    return [apex] + [
        (
            apex[0] + length * math.cos(direction + a),
            apex[1] + length * math.sin(direction + a),
        )
        for a in (-half, half)
    ]


def _suite() -> tuple[BenchShape, ...]:
    quad = [(4.3, 3.7), (27.6, 6.1), (25.2, 26.4), (3.1, 22.9)]
    # A check mark the size of the check box's, 2.6 px wide, fractional positions.
    check = [(6.31, 12.03), (9.91, 15.63), (16.39, 8.19)]
    return (
        _rounded_rect_shape("button", (40, 24), 3.3, 4.6, 36.8, 19.2, 4.0),
        _rounded_rect_shape("checkbox", (22, 22), 4.4, 4.3, 17.6, 17.5, 2.0),
        _stroke_shape("checkmark", (22, 22), check, 2.6),
        polygon_shape("rotated rect", (32, 26), _rotated_rect(16.3, 12.7, 22, 9, 17)),
        polygon_shape("acute 8deg", (40, 22), _acute((3.2, 10.4), 34.0, 8.0, 0.05)),
        polygon_shape(
            "sliver 0.7px", (40, 16), [(2.5, 6.2), (37.6, 8.9), (2.5, 6.9)], subpixel=True
        ),
        _circle_shape("circle r1.5", (10, 10), 4.7, 5.2, 1.5),
        _circle_shape("circle r3", (12, 12), 5.6, 6.3, 3.0),
        _circle_shape("circle r6", (18, 18), 8.8, 9.1, 6.0),
        polygon_shape(
            "abutting pair",
            (32, 30),
            quad,
            convex=False,
            split=[[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]],
        ),
    )


SUITE = _suite()


# ---- the methods -----------------------------------------------------------------------


def _import_cairo():
    """pycairo if installed, else cairocffi (the same library, bound through cffi)."""
    try:
        import cairo
    except ImportError:
        try:
            import cairocffi as cairo
        except (ImportError, OSError):
            return None
    return cairo


def _cairo_versions(cairo) -> str:
    from importlib.metadata import PackageNotFoundError, version

    dist = {"cairo": "pycairo"}.get(cairo.__name__, cairo.__name__)
    try:
        binding = f"{dist} {version(dist)}"
    except PackageNotFoundError:
        binding = dist
    return f"{binding}, cairo {cairo.cairo_version_string()}"


def _render_cairo(cairo, shape: BenchShape) -> NDArray[np.float64]:
    w, h = shape.size
    surface = cairo.ImageSurface(cairo.FORMAT_A8, w, h)
    cr = cairo.Context(surface)
    cr.set_source_rgba(1, 1, 1, 1)
    shape.cairo(cr)
    surface.flush()
    stride = surface.get_stride()
    data = np.frombuffer(bytes(surface.get_data()), np.uint8).reshape(h, stride)[:, :w]
    return data.astype(np.float64) / 255.0


def methods(widths: Sequence[float], *, ssaa: int = 4, cairo: bool = True) -> list[str]:
    """The method names in report order."""
    out = ["none"]
    out += [f"outward {w:g}" for w in widths]
    out += [f"centered {w:g}" for w in widths]
    if ssaa > 1:
        out.append(f"ssaa {ssaa}")
    if cairo and _import_cairo() is not None:
        out.append("cairo")
    return out


def draw_alpha(shape: BenchShape, method: str) -> NDArray[np.float64]:
    """The alpha channel that ``method`` produces for ``shape``: (h, w) float64."""
    w, h = shape.size
    if method == "cairo":
        cairo = _import_cairo()
        if cairo is None:
            raise RuntimeError("cairo is not installed (pip install 'luxel[peers]')")
        return _render_cairo(cairo, shape)
    kind, _, arg = method.partition(" ")
    samples = 1
    if kind == "none":
        dl = DrawList(feather=0.0)
    elif kind in ("outward", "centered"):
        dl = DrawList(feather=float(arg), feather_mode=kind)
    elif kind == "ssaa":
        dl, samples = DrawList(feather=0.0), int(arg)
    else:
        raise ValueError(f"unknown method {method!r}")
    shape.draw(dl)
    return render(dl, w, h, samples=samples)[..., 3].astype(np.float64)


# ---- the measurement -------------------------------------------------------------------


def _dilate(mask: NDArray[np.bool_], r: int) -> NDArray[np.bool_]:
    out = mask.copy()
    h, w = mask.shape
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            src = mask[max(0, -dy) : h - max(0, dy), max(0, -dx) : w - max(0, dx)]
            out[max(0, dy) : h - max(0, -dy), max(0, dx) : w - max(0, -dx)] |= src
    return out


def _seam_pixels(shape: BenchShape, ref: NDArray[np.float64]) -> NDArray[np.bool_]:
    assert shape.seam is not None
    (ax, ay), (bx, by) = shape.seam
    h, w = ref.shape
    y, x = np.mgrid[0:h, 0:w] + 0.5
    dx, dy = bx - ax, by - ay
    t = np.clip(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0, 1)
    dist = np.hypot(x - (ax + t * dx), y - (ay + t * dy))
    interior = ~_dilate(ref < 1.0, 2)
    return (dist <= 1.0) & interior


def measure(shape: BenchShape, alpha: NDArray, ref: NDArray) -> dict[str, float]:
    """The figures of one method on one shape (see the module notes)."""
    band = _dilate((ref > 0) & (ref < 1), 2)
    err = alpha - ref
    out = {
        "mean": float(np.abs(err[band]).mean()),
        "max": float(np.abs(err).max()),
        "bias": float(err[band].mean()),
    }
    if shape.seam is not None:
        seam = _seam_pixels(shape, ref)
        out["seam"] = float((1.0 - alpha[seam]).max()) if seam.any() else 0.0
    return out


def run(
    shapes: Sequence[BenchShape], names: Sequence[str], *, reference_samples: int = 16
) -> tuple[dict, dict]:
    """Measure every method on every shape.

    Returns ``(results, images)``: ``results[shape][method]`` the figures,
    ``images[shape]`` the reference and each method's alpha (for the grid).
    """
    results: dict[str, dict[str, dict[str, float]]] = {}
    images: dict[str, dict[str, NDArray]] = {}
    for shape in shapes:
        ref = coverage(shape.reference, *shape.size, samples=reference_samples)
        images[shape.name] = {"reference": ref}
        results[shape.name] = {}
        for name in names:
            alpha = draw_alpha(shape, name)
            images[shape.name][name] = alpha
            results[shape.name][name] = measure(shape, alpha, ref)
    return results, images


def _summaries(shapes, results, names) -> dict[str, dict[str, float]]:
    """Mean of the per-shape means over the convex shapes, with and without the
    sub-pixel ones (empty groups are left out)."""
    groups = {
        "convex": [s.name for s in shapes if s.convex],
        "convex, wider than 1 px": [
            s.name for s in shapes if s.convex and not s.subpixel
        ],
    }
    return {
        g: {m: float(np.mean([results[s][m]["mean"] for s in members])) for m in names}
        for g, members in groups.items()
        if members
    }


# ---- the outputs -----------------------------------------------------------------------


def _markdown(shapes, results, names, summaries, command, machine, peer) -> str:
    lines = [
        "# luxel ui-bench",
        "",
        f"Command: `{command}`  ",
        f"Machine: {machine}  ",
        f"Peer: {peer or 'cairo not measured'}",
        "",
        "Mean / max |alpha - reference| per shape (mean over the shape's edge band; "
        "reference: 16x16 samples of the analytic shape).",
        "",
        "| shape | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    for s in shapes:
        cells = [
            f"{results[s.name][m]['mean']:.3f} / {results[s.name][m]['max']:.2f}"
            for m in names
        ]
        mark = "" if s.convex else " *"
        mark += " †" if s.subpixel else ""
        lines.append(f"| {s.name}{mark} | " + " | ".join(cells) + " |")
    for group, summary in summaries.items():
        lines.append(
            f"| **mean, {group}** | "
            + " | ".join(f"**{summary[m]:.4f}**" for m in names)
            + " |"
        )
        if "cairo" in names and summary["cairo"] > 0:
            lines.append(
                f"| mean / cairo, {group} | "
                + " | ".join(f"{summary[m] / summary['cairo']:.2f}x" for m in names)
                + " |"
            )
    lines += [
        "",
        "`*`: not convex (left out of the convex means); `†`: narrower than a pixel.",
        "",
        "Bias (mean signed alpha - reference over the edge band; > 0: too fat):",
        "",
    ]
    lines += _metric_table(shapes, names, results, "bias", "{:+.3f}")
    seams = [s for s in shapes if s.seam is not None]
    if seams:
        lines += [
            "",
            "Seam (largest 1 - alpha along the shared edge of two abutting "
            "same-colour triangles; 0 is invisible):",
            "",
        ]
        lines += _metric_table(seams, names, results, "seam", "{:.3f}")
    return "\n".join(lines) + "\n"


def _metric_table(shapes, names, results, key: str, fmt: str) -> list[str]:
    """Markdown rows: one per shape, one column per method, ``results[..][key]``."""
    rows = ["| shape | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for s in shapes:
        cells = " | ".join(fmt.format(results[s.name][m][key]) for m in names)
        rows.append(f"| {s.name} | {cells} |")
    return rows


def _to_display(alpha: NDArray, zoom: int) -> NDArray[np.uint8]:
    """White over dark grey (linear blend), sRGB 8-bit, upscaled nearest."""
    from luxel.util.color import linear_to_srgb

    bg = 0.02
    lin = bg + (1.0 - bg) * np.clip(alpha, 0, 1)
    img = np.round(linear_to_srgb(lin) * 255).astype(np.uint8)
    return np.repeat(np.repeat(img, zoom, axis=0), zoom, axis=1)


def _grid_png(path: Path, shapes, images, columns, zoom: int) -> None:
    from PIL import Image, ImageDraw, ImageFont

    from luxel.ui.font import DEFAULT_FONT_PATH

    font = ImageFont.truetype(str(DEFAULT_FONT_PATH), 14)
    gap, label_w, head_h = 6, 120, 22
    cell_w = max(s.size[0] for s in shapes) * zoom
    rows_h = [s.size[1] * zoom for s in shapes]
    width = label_w + len(columns) * (cell_w + gap)
    height = head_h + sum(rows_h) + gap * len(shapes)
    canvas = Image.new("L", (width, height), 70)
    draw = ImageDraw.Draw(canvas)
    for c, name in enumerate(columns):
        draw.text((label_w + c * (cell_w + gap), 3), name, fill=255, font=font)
    y = head_h
    for s, h in zip(shapes, rows_h, strict=True):
        draw.text((4, y + 2), s.name, fill=255, font=font)
        for c, name in enumerate(columns):
            tile = Image.fromarray(_to_display(images[s.name][name], zoom), "L")
            canvas.paste(tile, (label_w + c * (cell_w + gap), y))
        y += h + gap
    canvas.save(path)


def _checkbox_png(path: Path, zoom: int) -> None:
    """The seed's before/after: a checked check box, no AA then feathered, zoomed."""
    from PIL import Image

    from luxel.ui.context import Style
    from luxel.ui.raster import to_srgb8

    style = Style()
    tiles = []
    for feather in (0.0, 1.0):
        dl = DrawList(feather=feather)
        dl.rect(0, 0, 24, 24, style.window_bg)
        dl.rect(4.5, 4.5, 19.5, 19.5, style.frame, rounding=2.0)
        dl.checkmark(6.5, 6.5, 11, style.accent)
        rgb = to_srgb8(render(dl, 24, 24), background=(0, 0, 0))
        tiles.append(np.repeat(np.repeat(rgb, zoom, axis=0), zoom, axis=1))
    gap = np.full((tiles[0].shape[0], 8, 3), 255, np.uint8)
    Image.fromarray(np.concatenate([tiles[0], gap, tiles[1]], axis=1)).save(path)


def _machine() -> str:
    import os

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(
                line.split(":", 1)[1].strip()
                for line in f
                if line.startswith("model name")
            )
    except (OSError, StopIteration):
        pass
    return (
        f"{cpu} ({platform.machine()}), {os.cpu_count()} cores, {platform.system()} "
        f"{platform.release()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )


# ---- the benchmark ---------------------------------------------------------------------


def benchmark(
    out: Path,
    shapes: Sequence[BenchShape] = SUITE,
    widths: Sequence[float] = (0.5, 1.0, 1.5),
    *,
    ssaa: int = 4,
    cairo: bool = True,
    reference_samples: int = 16,
    zoom: int = 8,
    command: str = "luxel ui-bench",
) -> dict:
    """Measure every method on ``shapes`` and write the outputs into ``out``.

    Parameters
    ----------
    out
        Folder for ``report.json``, ``report.md``, ``grid.png`` and ``checkbox.png``
        (created).
    shapes
        The shapes to measure (default: the whole suite).
    widths
        Feather widths in pixels, for both feathering modes.
    ssaa
        Also measure ``ssaa x ssaa`` supersampling; 0 or 1 leaves it out.
    cairo
        Measure cairo too when it imports.
    reference_samples
        Reference samples per pixel axis.
    zoom
        Magnification of the PNGs (nearest-neighbour).
    command
        How the report names the command that ran it.

    Returns
    -------
    dict
        What ``report.json`` holds (``seconds``: the measurement's time).
    """
    names = methods(widths, ssaa=ssaa, cairo=cairo)
    start = time.perf_counter()
    results, images = run(shapes, names, reference_samples=reference_samples)
    seconds = time.perf_counter() - start
    summaries = _summaries(shapes, results, names)
    machine = _machine()
    out.mkdir(parents=True, exist_ok=True)
    peer = _import_cairo() if "cairo" in names else None
    report = {
        "command": command,
        "machine": machine,
        "seconds": seconds,
        "reference_samples": reference_samples,
        "cairo": None if peer is None else _cairo_versions(peer),
        "methods": names,
        "shapes": {
            s.name: {"size": list(s.size), "convex": s.convex, "subpixel": s.subpixel}
            for s in shapes
        },
        "results": results,
        "summaries": summaries,
    }
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "report.md").write_text(
        _markdown(shapes, results, names, summaries, command, machine, report["cairo"])
    )
    columns = ["reference"] + [
        m for m in ("none", "outward 1", "centered 1", "cairo") if m in names
    ]
    _grid_png(out / "grid.png", shapes, images, columns, zoom)
    _checkbox_png(out / "checkbox.png", zoom)
    return report
