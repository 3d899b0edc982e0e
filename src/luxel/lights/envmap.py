"""Image environment: an equirectangular radiance map at infinity (pbrt-v3 14.2.4).

Parameters
==========  ======================  ===========  ===============================
name        type                    default      meaning
==========  ======================  ===========  ===============================
image       (H, W, 3) float32       (required)   linear RGB radiance, row 0 = top (+y)
scale       float                   1.0          multiplies the image
to_world    (3, 3) float            identity     rotation, map frame -> world
==========  ======================  ===========  ===============================

Mapping (Mitsuba 3's ``envmap`` convention, +y up), in the map's own frame
    ``u = phi / 2 pi`` with ``phi = atan2(x, -z)`` wrapped to [0, 2 pi), and
    ``v = theta / pi`` with ``theta = acos(y)``; inversely
    ``d = (sin phi sin theta, cos theta, -cos phi sin theta)``.
    Row 0 (``v = 0``) is straight up (+y); the left edge (``u = 0``) looks toward -z,
    ``u = 1/4`` toward +x, the **image centre** (``u = v = 1/2``) toward **+z** and
    ``u = 3/4`` toward -x. World directions are ``to_world @ d``.

Lookup: nearest texel (each texel is a patch of constant radiance), which makes the
sampling density match the radiance exactly within a texel.

Sampling (pbrt-v3 14.2.4, pbrt-v4 A.4.2): a 2D piecewise-constant distribution over
``(u, v)`` with weights ``luminance(texel) * sin(theta_row_centre)`` (the sine makes the
weights proportional to each texel's solid angle), sampled by
:func:`luxel.util.distribution.sample_continuous_2d`; the density converts to solid angle
by ``d omega = 2 pi^2 sin(theta) du dv``:
``pdf_omega = pdf_uv / (2 pi^2 sin theta)`` (pbrt-v3 14.2.4).

Power (for light selection): ``pi * (4 pi r^2) * mean luminance``, the mean taken over
the sphere of directions (solid-angle weighted), as for the constant environment.

Row layout (``LAYOUT``)
    ``light_params``: ``TO_WORLD`` the rotation row-major (9 cells), ``SCALE``,
    ``POWER``, ``MEAN_LUM`` mean luminance (unscaled image x scale). ``light_iparams``
    unused (-1).
    ``SceneData.env_image`` holds the image as given (unscaled), ``env_marginal_cdf``,
    ``env_conditional_cdf`` and ``env_func_int`` its distribution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import LIGHT_PARAMS, NO_NORMAL
from luxel.lights.constant import environment_power
from luxel.lights.light import CompiledLight, LightContext, register_light
from luxel.util.color import luminance
from luxel.util.distribution import build_cdf_2d, continuous_2d_pdf, sample_continuous_2d
from luxel.util.jit import device

__all__ = [
    "LAYOUT",
    "LIGHT_ENVMAP",
    "ImageEnvironment",
    "compile_envmap",
    "direction_to_uv",
    "uv_to_direction",
    "envmap_sample_li",
    "envmap_Le",
    "envmap_pdf",
]

TO_WORLD = 0
SCALE = 9
POWER = 10
MEAN_LUM = 11
LAYOUT = Layout(
    LIGHT_PARAMS,
    [
        Param("to_world", TO_WORLD, 9),
        Param("scale", SCALE),
        Param("power", POWER),
        Param("mean_lum", MEAN_LUM),
    ],
)

_INV_2PI2 = 1.0 / (2.0 * math.pi * math.pi)


@dataclass(frozen=True, eq=False)
class ImageEnvironment:
    """Equirectangular environment map (see module docstring for the mapping).

    ``image`` is stored as a read-only (H, W, 3) float32 copy; ``to_world`` as a (3, 3)
    float64 rotation.
    """

    image: np.ndarray
    scale: float = 1.0
    to_world: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        element = "image environment"
        try:
            img = np.array(self.image, dtype=np.float32)
        except (TypeError, ValueError):
            img = np.zeros(0, np.float32)
        if img.ndim != 3 or img.shape[2] != 3 or img.shape[0] < 1 or img.shape[1] < 1:
            raise LuxelError("image must have shape (H, W, 3)", element=element)
        if not np.all(np.isfinite(img)) or np.any(img < 0.0):
            raise LuxelError("image must be finite and non-negative", element=element)
        img.flags.writeable = False
        object.__setattr__(self, "image", img)
        try:
            s = float(self.scale)
        except (TypeError, ValueError):
            s = math.nan
        if not math.isfinite(s) or s < 0.0:
            raise LuxelError(
                "scale must be a finite non-negative number", element=element
            )
        object.__setattr__(self, "scale", s)
        try:
            m = np.array(self.to_world, dtype=np.float64)
        except (TypeError, ValueError):
            m = np.zeros(0)
        if (
            m.shape != (3, 3)
            or not np.all(np.isfinite(m))
            or not np.allclose(m @ m.T, np.eye(3), atol=1e-5)
            or np.linalg.det(m) < 0.0
        ):
            raise LuxelError("to_world must be a 3x3 rotation matrix", element=element)
        m.flags.writeable = False
        object.__setattr__(self, "to_world", m)


def compile_envmap(
    light: ImageEnvironment, scene_radius: float
) -> tuple[np.ndarray, np.ndarray, float, dict[str, np.ndarray]]:
    """Rows and distribution of the image environment.

    Returns
    -------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
    fields : dict
        ``env_image`` (H, W, 3) float32, ``env_marginal_cdf`` (H + 1,),
        ``env_conditional_cdf`` (H, W + 1), ``env_func_int`` (H + 1,), all float64 but
        the image.
    """
    img = np.ascontiguousarray(light.image, dtype=np.float32)
    h, w, _ = img.shape
    lum = luminance(img)
    theta_edges = np.pi * np.arange(h + 1) / h
    sin_centre = np.sin(np.pi * (np.arange(h) + 0.5) / h)
    marginal, conditional, func_int = build_cdf_2d(lum * sin_centre[:, None])
    # Exact solid angle of each texel row: (2 pi / W) (cos theta_0 - cos theta_1).
    row_solid_angle = (
        2.0 * np.pi / w * (np.cos(theta_edges[:-1]) - np.cos(theta_edges[1:]))
    )
    mean_lum = float((lum * row_solid_angle[:, None]).sum() / (4.0 * np.pi)) * light.scale
    power = environment_power(mean_lum, scene_radius)
    params = np.zeros(LIGHT_PARAMS)
    params[TO_WORLD : TO_WORLD + 9] = light.to_world.reshape(9)
    params[SCALE] = light.scale
    params[POWER] = power
    params[MEAN_LUM] = mean_lum
    fields = {
        "env_image": img,
        "env_marginal_cdf": marginal,
        "env_conditional_cdf": conditional,
        "env_func_int": func_int,
    }
    return params, np.full(4, -1, np.int32), power, fields


# ---- Kernel side ---------------------------------------------------------------------


@device
def direction_to_uv(d):
    """Map-frame unit direction -> (u, v) in [0, 1]^2 (module docstring)."""
    phi = math.atan2(d[0], -d[2])
    if phi < 0.0:
        phi += 2.0 * math.pi
    theta = math.acos(min(1.0, max(-1.0, d[1])))
    return phi / (2.0 * math.pi), theta / math.pi


@device
def uv_to_direction(u, v):
    """(u, v) -> map-frame unit direction (module docstring)."""
    phi = 2.0 * math.pi * u
    theta = math.pi * v
    sin_t = math.sin(theta)
    return (math.sin(phi) * sin_t, math.cos(theta), -math.cos(phi) * sin_t)


@device
def _to_world(row, d):
    m = TO_WORLD
    return (
        row[m] * d[0] + row[m + 1] * d[1] + row[m + 2] * d[2],
        row[m + 3] * d[0] + row[m + 4] * d[1] + row[m + 5] * d[2],
        row[m + 6] * d[0] + row[m + 7] * d[1] + row[m + 8] * d[2],
    )


@device
def _to_map(row, d):
    # The inverse of a rotation is its transpose.
    m = TO_WORLD
    return (
        row[m] * d[0] + row[m + 3] * d[1] + row[m + 6] * d[2],
        row[m + 1] * d[0] + row[m + 4] * d[1] + row[m + 7] * d[2],
        row[m + 2] * d[0] + row[m + 5] * d[1] + row[m + 8] * d[2],
    )


@device
def _texel(image, s, u, v):
    h = image.shape[0]
    w = image.shape[1]
    y = min(max(int(v * h), 0), h - 1)
    x = min(max(int(u * w), 0), w - 1)
    return (
        float(image[y, x, 0]) * s,
        float(image[y, x, 1]) * s,
        float(image[y, x, 2]) * s,
    )


@device
def envmap_sample_li(scene, light, p, u1, u2):
    """An importance-sampled direction: (wi, Le, pdf, inf, False, NO_NORMAL).

    The pdf is 0 for an unusable sample.
    """
    row = scene.light_params[light]
    u, v, pdf_uv = sample_continuous_2d(
        scene.env_marginal_cdf, scene.env_conditional_cdf, u1, u2
    )
    d = uv_to_direction(u, v)
    sin_t = math.sin(math.pi * v)
    if pdf_uv == 0.0 or sin_t <= 0.0:
        return _to_world(row, d), (0.0, 0.0, 0.0), 0.0, math.inf, False, NO_NORMAL
    Le = _texel(scene.env_image, row[SCALE], u, v)
    pdf = pdf_uv * _INV_2PI2 / sin_t
    return _to_world(row, d), Le, pdf, math.inf, False, NO_NORMAL


@device
def envmap_Le(scene, light, d):
    """Radiance arriving from world direction ``d`` (unit)."""
    row = scene.light_params[light]
    u, v = direction_to_uv(_to_map(row, d))
    return _texel(scene.env_image, row[SCALE], u, v)


@device
def envmap_pdf(scene, light, d):
    """Solid-angle pdf of :func:`envmap_sample_li` producing world direction ``d``."""
    row = scene.light_params[light]
    dm = _to_map(row, d)
    sin_t = math.sqrt(dm[0] * dm[0] + dm[2] * dm[2])
    if sin_t == 0.0:
        return 0.0
    u, v = direction_to_uv(dm)
    pdf_uv = continuous_2d_pdf(scene.env_marginal_cdf, scene.env_conditional_cdf, u, v)
    return pdf_uv * _INV_2PI2 / sin_t


def _compile(light: ImageEnvironment, ctx: LightContext) -> CompiledLight:
    params, iparams, power, fields = compile_envmap(light, ctx.scene_radius)
    return CompiledLight(params, iparams, power, fields=fields)


LIGHT_ENVMAP = register_light(
    "envmap", ImageEnvironment, layout=LAYOUT, role="environment", compile=_compile,
    tag=3, sample_li=envmap_sample_li, Le=envmap_Le, pdf=envmap_pdf,
)  # fmt: skip
