"""``luxel validate``: render scenes nobody here wrote and compare with their references.

Each scene of :data:`SCENES` is loaded from the shared third-party assets (pbrt-v4 and
Mitsuba 3 files as published), rendered at a reduced resolution, and compared with its
reference image box-downsampled to the same size: per-channel image means, their ratio,
and the relative mean squared error

    relMSE = mean((luxel - ref)^2 / (ref^2 + 0.01))

(the 0.01 keeps black pixels from dominating, as in Rousselle et al. 2011). All pixels
count, emitters included: a tent filter spreads a bright emitter into the pixels around
it, so masking only the reference's emitter pixels would bias the means by a few percent.

With ``--peer mitsuba`` (``pip install "luxel[peers]"``), the Mitsuba 3 scenes are also
rendered by Mitsuba at the same settings and compared.

Two of the published pbrt-v4 files are not the scenes their Tungsten references were
rendered from (``docs/validation.md`` shows how that was measured). Each is validated
twice: as published, and with an ``adjust`` step that puts back what the conversion to
pbrt-v4 lost, so that the remaining difference is luxel's.
"""

from __future__ import annotations

import math
import re
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from luxel.errors import LuxelError, LuxelWarning

if TYPE_CHECKING:
    from luxel.scene.model import Scene

__all__ = [
    "ValidationScene",
    "ValidationResult",
    "SCENES",
    "select_scenes",
    "validate",
    "default_assets",
]


@dataclass(frozen=True)
class ValidationScene:
    """A scene file and the reference image it is checked against (paths in assets/).

    ``adjust``, when given, edits the loaded scene in place before it is rendered.
    """

    name: str
    scene: str
    reference: str
    note: str = ""
    adjust: Callable[[Scene], None] | None = None


def _scale_conductors(scene: Scene, albedo: float, names=None, **fields) -> None:
    from luxel.materials import Conductor

    for name, entry in scene.materials.items():
        if isinstance(entry.material, Conductor) and (names is None or name in names):
            m = replace(entry.material, specular_reflectance=(albedo,) * 3, **fields)
            scene.materials[name] = replace(entry, material=m)


def _veach_mis_as_rendered(scene: Scene) -> None:
    """Tungsten's veach-mis: direct light only, Beckmann plates of albedo 0.3.

    Fitted to the reference, region by region (docs/validation.md): the highlights of
    the two smoothest plates match within 1 % with exactly these three changes.
    """
    _scale_conductors(scene, 0.3, distribution="beckmann")
    scene.settings.integrator_options["max_depth"] = 2


def _veach_ajar_floor(scene: Scene, missing: float | None = None) -> None:
    """The reference's floor is a checkerboard-textured conductor: its mean albedo 0.5.

    ``missing``, when given, is the reflectance of the two surfaces whose textures are
    not among the assets (the importer's fallback is 0.5): 0 and 1 bound what any
    texture there could do to the image.
    """
    from luxel.materials import Diffuse

    _scale_conductors(scene, 0.5, names={"Floor"})
    if missing is not None:
        for name in _AJAR_MISSING:
            entry = scene.materials[name]
            scene.materials[name] = replace(
                entry, material=Diffuse(reflectance=(missing,) * 3), texture=None
            )


#: veach-ajar's materials whose image textures are missing from the assets.
_AJAR_MISSING = ("Landscape", "Table")


SCENES: tuple[ValidationScene, ...] = (
    ValidationScene(
        "cornell-box (pbrt-v4)",
        "cornell-box-bitterli/scene-v4.pbrt",
        "cornell-box-bitterli/TungstenRender.exr",
    ),
    ValidationScene(
        "cornell-box (Mitsuba 3)",
        "cornell-box-bitterli/scene_v3.xml",
        "cornell-box-bitterli/TungstenRender.exr",
    ),
    ValidationScene(
        "veach-mis (pbrt-v4)",
        "veach-mis/scene-v4.pbrt",
        "veach-mis/TungstenRender.exr",
        note="the file as published; its reference was rendered from a different "
        "scene (see the next row)",
    ),
    ValidationScene(
        "veach-mis (as rendered)",
        "veach-mis/scene-v4.pbrt",
        "veach-mis/TungstenRender.exr",
        note="with what the pbrt-v4 file lost: the reference has direct light only "
        "(max depth 2) and Beckmann plates of albedo 0.3 (fitted per region, see "
        "docs/validation.md)",
        adjust=_veach_mis_as_rendered,
    ),
    ValidationScene(
        "veach-ajar (pbrt-v4)",
        "veach-ajar/scene-v4.pbrt",
        "veach-ajar/TungstenRender.exr",
        note="two textures of the published scene are missing (the painting and the "
        "table); luxel falls back to a constant reflectance 0.5 for them, so those "
        "surfaces differ from the reference",
    ),
    ValidationScene(
        "veach-ajar (floor 0.5)",
        "veach-ajar/scene-v4.pbrt",
        "veach-ajar/TungstenRender.exr",
        note="the reference's floor is a checkerboard (a texture on the conductor's "
        "albedo that the pbrt-v4 file drops): here the floor's albedo is 0.5, the mean "
        "of a black-and-white checker; the missing textures still differ",
        adjust=_veach_ajar_floor,
    ),
    ValidationScene(
        "veach-ajar (floor 0.5, missing 0)",
        "veach-ajar/scene-v4.pbrt",
        "veach-ajar/TungstenRender.exr",
        note="lower bound: the two surfaces without their textures black",
        adjust=partial(_veach_ajar_floor, missing=0.0),
    ),
    ValidationScene(
        "veach-ajar (floor 0.5, missing 1)",
        "veach-ajar/scene-v4.pbrt",
        "veach-ajar/TungstenRender.exr",
        note="upper bound: the two surfaces without their textures white",
        adjust=partial(_veach_ajar_floor, missing=1.0),
    ),
)


def select_scenes(patterns: list[str] | None) -> tuple[ValidationScene, ...]:
    """The scenes of :data:`SCENES` whose name contains one of ``patterns`` (or all)."""
    if not patterns:
        return SCENES
    chosen = tuple(s for s in SCENES if any(p in s.name for p in patterns))
    if not chosen:
        names = ", ".join(s.name for s in SCENES)
        raise LuxelError(f"no validation scene matches {patterns!r} (scenes: {names})")
    return chosen


@dataclass
class ValidationResult:
    """One scene's comparison."""

    scene: ValidationScene
    resolution: tuple[int, int]
    spp: int
    time: float
    mean: np.ndarray  # (3,) luxel
    reference_mean: np.ndarray  # (3,)
    rel_mse: float
    warnings: list[str] = field(default_factory=list)
    peer_mean: np.ndarray | None = None
    peer_rel_mse: float | None = None
    peer_time: float | None = None
    error: str | None = None

    @property
    def ratio(self) -> np.ndarray:
        return self.mean / self.reference_mean


def default_assets() -> Path:
    """``../shared/assets`` next to the working directory or to the luxel checkout."""
    here = Path(__file__).resolve()
    for base in (Path.cwd(), *here.parents):
        candidate = base.parent / "shared" / "assets"
        if candidate.is_dir():
            return candidate
    return Path.cwd().parent / "shared" / "assets"


def file_stem(name: str) -> str:
    """``"veach-ajar (floor 0.5, missing 0)"`` -> ``"veach-ajar-floor-0-5-missing-0"``."""
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def _downsample(image: np.ndarray, width: int, height: int) -> np.ndarray:
    h, w = image.shape[:2]
    if w % width or h % height or w // width != h // height:
        raise LuxelError(
            f"reference {w}x{h} is not an integer multiple of the render {width}x{height}"
        )
    k = w // width
    return image.reshape(height, k, width, k, 3).mean(axis=(1, 3))


def rel_mse(image: np.ndarray, reference: np.ndarray) -> float:
    d = image.astype(np.float64) - reference
    return float(np.mean(d * d / (reference * reference + 0.01)))


def _render_size(ref_shape: tuple[int, ...], width: int) -> tuple[int, int]:
    h, w = ref_shape[:2]
    k = max(1, math.ceil(w / width))
    while w % k or h % k:
        k += 1
    return w // k, h // k


def _mitsuba(path: Path, width: int, height: int, spp: int, max_depth: int | None):
    from luxel.tools.peers import import_mitsuba

    mi = import_mitsuba()
    params = {"resx": width, "resy": height, "spp": spp}
    if max_depth is not None:
        params["max_depth"] = max_depth
    scene = mi.load_file(str(path), **params)
    t0 = time.perf_counter()
    image = np.array(mi.render(scene, spp=spp))[..., :3]
    return image.astype(np.float64), time.perf_counter() - t0


def validate(
    assets: str | Path | None = None,
    *,
    width: int = 256,
    spp: int = 64,
    peer: str | None = None,
    output: str | Path | None = None,
    scenes: tuple[ValidationScene, ...] = SCENES,
) -> list[ValidationResult]:
    """Render every scene and compare it with its reference.

    Parameters
    ----------
    assets : path, optional
        The folder of third-party assets (default :func:`default_assets`).
    width : int
        Largest render width; the reference is downsampled by an integer factor to it.
    spp : int
        Samples per pixel (the scene's integrator and depth are kept).
    peer : {"mitsuba"}, optional
        Also render the Mitsuba XML scenes with Mitsuba 3.
    output : path, optional
        Folder to write ``<stem>.png`` (luxel) and ``<stem>-reference.png`` into, with
        the stem of :func:`file_stem`.
    """
    import luxel
    from luxel.io.images import read_image, write_image

    assets = Path(assets) if assets is not None else default_assets()
    if not assets.is_dir():
        raise LuxelError("assets folder not found (give --assets DIR)", file=assets)
    if peer not in (None, "mitsuba"):
        raise LuxelError(f"unknown peer {peer!r} (supported: mitsuba)")
    out_dir = Path(output) if output is not None else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    for entry in scenes:
        ref_full = read_image(assets / entry.reference).astype(np.float64)
        w, h = _render_size(ref_full.shape, width)
        ref = _downsample(ref_full, w, h)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", LuxelWarning)
            try:
                scene = luxel.load(assets / entry.scene)
                if entry.adjust is not None:
                    entry.adjust(scene)
                image = luxel.render(scene, spp=spp, resolution=(w, h))
            except LuxelError as err:
                results.append(
                    ValidationResult(entry, (w, h), spp, 0.0, np.full(3, np.nan),
                                     ref.mean(axis=(0, 1)), math.nan, error=str(err))
                )  # fmt: skip
                continue
        pixels = image.pixels.astype(np.float64)
        result = ValidationResult(
            scene=entry,
            resolution=(w, h),
            spp=spp,
            time=image.metadata["time"],
            mean=pixels.mean(axis=(0, 1)),
            reference_mean=ref.mean(axis=(0, 1)),
            rel_mse=rel_mse(pixels, ref),
            warnings=sorted({str(c.message) for c in caught
                             if issubclass(c.category, LuxelWarning)}),
        )  # fmt: skip
        if peer == "mitsuba" and entry.scene.endswith(".xml"):
            max_depth = scene.settings.integrator_options.get("max_depth")
            peer_img, peer_time = _mitsuba(assets / entry.scene, w, h, spp, max_depth)
            result.peer_mean = peer_img.mean(axis=(0, 1))
            result.peer_rel_mse = rel_mse(peer_img, ref)
            result.peer_time = peer_time
        if out_dir is not None:
            stem = file_stem(entry.name)
            write_image(out_dir / f"{stem}.png", pixels)
            write_image(out_dir / f"{stem}-reference.png", ref)
        results.append(result)
    return results
