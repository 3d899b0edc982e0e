"""Set-up of the comparison renderers of the optional extra ``luxel[peers]``, and the
comparison of a Mitsuba 3 file rendered by both (:func:`mitsuba_agreement`).

Mitsuba 3's ``llvm_*`` variants load LLVM at run time. Debian's LLVM 15 aborts on these
CPUs ("Cannot select ... fminimum", docs/performance.md); the extra therefore installs
``karellen-llvm-core``, whose ``libLLVM.so`` (LLVM 23) Dr.Jit accepts, and
:func:`configure_drjit_llvm` points ``DRJIT_LIBLLVM_PATH`` at it before Mitsuba loads.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "Agreement",
    "bsdf_scene",
    "configure_drjit_llvm",
    "import_mitsuba",
    "mitsuba_agreement",
]


def configure_drjit_llvm() -> str | None:
    """Set ``DRJIT_LIBLLVM_PATH`` to the environment's ``libLLVM.so`` unless it is set.

    Returns the path in effect, or None where no libLLVM was found.
    """
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    for lib in sorted(Path(sys.prefix, "lib").glob("libLLVM*.so*"), reverse=True):
        os.environ["DRJIT_LIBLLVM_PATH"] = str(lib)
        return str(lib)
    return None


def import_mitsuba(variant: str = "llvm_ad_rgb"):
    """Import Mitsuba 3 with ``variant`` set, falling back to ``scalar_rgb``.

    Raises
    ------
    luxel.errors.LuxelError
        Mitsuba is not installed.
    """
    from luxel.errors import LuxelError

    configure_drjit_llvm()
    try:
        import mitsuba as mi
    except ImportError:
        raise LuxelError(
            "Mitsuba 3 is not installed (pip install 'luxel[peers]')"
        ) from None
    try:
        mi.set_variant(variant)
    except (ImportError, AttributeError, RuntimeError):
        mi.set_variant("scalar_rgb")
    return mi


@dataclass(frozen=True)
class Agreement:
    """How far luxel's and Mitsuba's renders of one file are apart, against their noise.

    ``ratio`` is the difference of the two mean images, squared and weighted as relMSE
    (``1 / (ref^2 + 0.01)``), over what their noise alone would give (the per-pixel
    variances of both means, estimated from the seeds): about 1 when the renders
    agree, growing with spp where they do not. ``mean_ratio`` is luxel's image mean
    over Mitsuba's, with its standard error from the per-seed means.
    """

    ratio: float
    mean_ratio: float
    mean_ratio_err: float
    luxel_seconds: float
    mitsuba_seconds: float
    luxel: np.ndarray
    mitsuba: np.ndarray

    def __str__(self) -> str:
        return (
            f"difference/noise {self.ratio:.3f}, mean luxel/Mitsuba "
            f"{self.mean_ratio:.4f} +- {self.mean_ratio_err:.4f}"
        )


def mitsuba_agreement(
    path: str | Path, *, spp: int, seeds: int = 4, variant: str = "scalar_rgb"
) -> Agreement:
    """Render Mitsuba 3 XML file ``path`` with luxel and with Mitsuba 3, ``seeds``
    times each at ``spp``, and compare them (:class:`Agreement`)."""
    import time
    import warnings

    import luxel

    if seeds < 2:
        raise ValueError("the noise needs at least two seeds")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = luxel.load(path)
    mi = import_mitsuba(variant)
    msc = mi.load_file(str(path))
    ours, theirs, t_ours, t_theirs = [], [], 0.0, 0.0
    for seed in range(1, seeds + 1):
        t0 = time.perf_counter()
        ours.append(luxel.render(scene, spp=spp, seed=seed).pixels.astype(np.float64))
        t1 = time.perf_counter()
        theirs.append(np.array(mi.render(msc, spp=spp, seed=seed))[..., :3].astype(float))
        t_ours += t1 - t0
        t_theirs += time.perf_counter() - t1
    a, b = np.stack(ours), np.stack(theirs)
    ma, mb = a.mean(axis=0), b.mean(axis=0)
    ref = 0.5 * (ma + mb)
    w = 1.0 / (ref * ref + 0.01)
    noise = (a.var(axis=0, ddof=1) + b.var(axis=0, ddof=1)) / seeds
    ratio = float(np.mean((ma - mb) ** 2 * w) / max(np.mean(noise * w), 1e-300))
    means_a, means_b = a.mean(axis=(1, 2, 3)), b.mean(axis=(1, 2, 3))
    r = means_a.mean() / means_b.mean()
    err = r * float(
        np.hypot(
            means_a.std(ddof=1) / means_a.mean(), means_b.std(ddof=1) / means_b.mean()
        )
        / np.sqrt(seeds)
    )
    return Agreement(ratio, float(r), err, t_ours / seeds, t_theirs / seeds, ma, mb)


_BSDF_SCENE = """<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="{max_depth}"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="35"/>
    <transform name="to_world">
      <lookat origin="0, 1.6, 4.2" target="0, 0.55, 0" up="0, 1, 0"/>
    </transform>
    <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
    <film type="hdrfilm">
      <integer name="width" value="{n}"/><integer name="height" value="{n}"/>
      <rfilter type="box"/>
    </film>
  </sensor>
  <emitter type="constant"><rgb name="radiance" value="0.3, 0.35, 0.4"/></emitter>
  <shape type="rectangle">
    <transform name="to_world">
      <scale value="0.6"/><rotate x="1" angle="90"/><translate x="1.2" y="3" z="1"/>
    </transform>
    <emitter type="area"><rgb name="radiance" value="12, 11, 10"/></emitter>
  </shape>
  <shape type="rectangle">
    <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
    <bsdf type="diffuse">
      <texture type="checkerboard" name="reflectance">
        <rgb name="color0" value="0.8, 0.8, 0.8"/>
        <rgb name="color1" value="0.1, 0.1, 0.1"/>
        <transform name="to_uv"><scale value="8"/></transform>
      </texture>
    </bsdf>
  </shape>
  <shape type="sphere">
    <point name="center" x="0" y="0.6" z="0"/><float name="radius" value="0.6"/>
    {bsdf}
  </shape>
</scene>
"""


def bsdf_scene(bsdf: str, *, resolution: int = 64, max_depth: int = 8) -> str:
    """A Mitsuba 3 scene showing the BSDF element ``bsdf`` on a sphere over a
    checkerboard floor, lit by a small area light and a constant environment: the
    file both renderers read to compare one BSDF (``benchmarks/bsdfs_vs_mitsuba.py``)."""
    return _BSDF_SCENE.format(bsdf=bsdf, n=resolution, max_depth=max_depth)
