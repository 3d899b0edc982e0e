"""Bump mapping without tangents: Mikkelsen's surface gradient and its height sources.

Surface gradient (Mikkelsen, "Bump Mapping Unparametrized Surfaces on the GPU", 2010)
    A height field ``h`` on a surface with unit normal ``n`` moves the normal to
    ``n' = normalize(n - grad_s h)``, where ``grad_s h`` is the surface gradient: the
    tangent vector whose dot products with two tangent directions ``sigma_s``,
    ``sigma_t`` (any pair, e.g. the screen-space derivatives ``dp/dx``, ``dp/dy``) are the
    height's derivatives ``beta_s``, ``beta_t`` along them. With the dual basis
    ``R1 = sigma_t x n``, ``R2 = n x sigma_s`` and ``det = sigma_s . R1``
    (``sigma_s . R2 = sigma_t . R1 = 0``, ``sigma_t . R2 = det``)::

        grad_s h = (beta_s R1 + beta_t R2) / det

    Dividing by the *signed* determinant keeps the result right when ``(sigma_s,
    sigma_t, n)`` is left-handed (mirrored uvs, a camera looking at a back face). For a
    plane the perturbed normal is exactly the normal of the displaced surface
    ``p + h n``; on curved surfaces it drops the curvature terms (Blinn 1978).

Height sources (all resolved to ``beta_s, beta_t`` for the formula above)
    * a height texture reconstructed *bilinearly* (derivatives piecewise constant per
      texel cell: the blocky look the seed describes under magnification) or with the
      uniform *cubic B-spline* (C2: continuous derivatives), differentiated exactly
      (:func:`height_uv`), then taken to screen space by the chain rule;
    * a *derivative map*: the height's texel-space derivatives ``(dh/di, dh/dj)``
      precomputed by :func:`bake_derivative_map` (central differences, two channels),
      looked up bilinearly and scaled to uv space by the texture size (``dh/du = W
      dh/di``, ``dh/dv = H dh/dj``), then the chain rule
      ``dh/dx = dh/du du/dx + dh/dv dv/dx`` (:func:`chain_rule`);
    * a *tangent-space normal map* (the baseline the others are compared with): a
      normal ``(x, y, z)`` in the frame of a MikkTSpace tangent ``t``, bitangent
      ``b = sign cross(n, t)`` and normal ``n`` (:mod:`luxel.shapes.tangents`), looked
      up bilinearly and turned into a surface gradient by Mikkelsen's "Surface Gradient
      Based Bump Mapping Framework" (JCGT 9(3), 2020), listing 2 and section 3.2:
      ``dh/ds = -x / z``, ``dh/dt = -y / z`` and ``grad = dh/ds t + dh/dt b``
      (:func:`normal_map_gradient`), so ``n' = normalize(n - grad)`` is the usual
      ``normalize(x t + y b + z n)`` of the TBN frame.

Conventions
    Texture coordinates as :mod:`luxel.textures.image`: ``u`` left to right, ``v``
    bottom to top, texel centres at ``((i + 1/2) / W, (j + 1/2) / H)`` with ``j``
    counted from the bottom row, repeat wrapping. Heights are in world units after
    multiplying by the material's bump scale (``h = scale * texel``), so every method
    shows the same surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.util.jit import device
from luxel.util.vecmath import cross, dot, normalize

__all__ = [
    "surface_gradient",
    "perturb_normal",
    "chain_rule",
    "height_uv",
    "derivative_uv",
    "height_texels_uv",
    "derivative_texels_uv",
    "BumpMap",
    "build_bump_table",
    "BUMP_HEIGHT",
    "BUMP_DERIVATIVE",
    "BUMP_METHODS",
    "BUMP_INFO",
    "QUAD_FINE",
    "QUAD_COARSE",
    "quad_derivatives",
    "quad_uv",
    "bake_derivative_map",
    "bake_normal_map",
    "HEIGHT_BILINEAR",
    "HEIGHT_BICUBIC",
    "BUMP_NORMAL",
    "normal_texels_uv",
    "normal_map_gradient",
]

#: Reconstruction of a height texture for :func:`height_uv`.
HEIGHT_BILINEAR = 0
HEIGHT_BICUBIC = 1
#: What a bump map holds (``SceneData.bump_info[b, SOURCE]``).
BUMP_HEIGHT = 0
BUMP_DERIVATIVE = 1
BUMP_NORMAL = 2
#: How a height map's derivatives are taken at camera hits (``bump_info[b, METHOD]``):
#: along the surface's parameters (exact derivatives of the reconstruction, every hit),
#: or in screen space from the ray differentials, by extra texture samples one pixel
#: away (the seed's alleviation) or over an emulated 2x2 quad (the seed's first method).
METHOD_SURFACE, METHOD_SAMPLES, METHOD_QUAD_FINE, METHOD_QUAD_COARSE = 0, 1, 2, 3
BUMP_METHODS = {
    "surface": METHOD_SURFACE,
    "samples": METHOD_SAMPLES,
    "quad_fine": METHOD_QUAD_FINE,
    "quad_coarse": METHOD_QUAD_COARSE,
}
#: Columns of ``SceneData.bump_info``, and what each holds (by name, for the kernels):
#: texels' offset in ``bump_texels`` (floats), width, height, source (``BUMP_*``),
#: filter (``HEIGHT_*``), scale, the uv mapping (su, sv, du, dv), method at camera hits.
BUMP_INFO = 11
OFFSET, WIDTH, HEIGHT, SOURCE, FILTER, SCALE = 0, 1, 2, 3, 4, 5
UV_SCALE = 6  # su, sv
UV_OFFSET = 8  # du, dv
METHOD = 10

# |det| below this (relative to |sigma_s| |sigma_t|) is a degenerate frame: no bump.
_DEGENERATE = 1e-12


@device
def surface_gradient(n, sigma_s, sigma_t, beta_s, beta_t):
    """Mikkelsen's surface gradient ``(beta_s R1 + beta_t R2) / det`` (module docstring).

    ``n`` is the unit normal; ``sigma_s, sigma_t`` two tangent directions (need not be
    orthogonal or unit); ``beta_s, beta_t`` the height's derivatives along them.
    Returns ``(0, 0, 0)`` when the two directions are (nearly) parallel.
    """
    r1 = cross(sigma_t, n)
    r2 = cross(n, sigma_s)
    det = dot(sigma_s, r1)
    scale2 = dot(sigma_s, sigma_s) * dot(sigma_t, sigma_t)
    if not det * det > _DEGENERATE * _DEGENERATE * scale2:
        return (0.0, 0.0, 0.0)
    inv = 1.0 / det
    return (
        (beta_s * r1[0] + beta_t * r2[0]) * inv,
        (beta_s * r1[1] + beta_t * r2[1]) * inv,
        (beta_s * r1[2] + beta_t * r2[2]) * inv,
    )


@device
def perturb_normal(n, grad):
    """``normalize(n - grad)``: the bumped normal (Mikkelsen 2010, eq. 2)."""
    return normalize((n[0] - grad[0], n[1] - grad[1], n[2] - grad[2]))


@device
def chain_rule(dhdu, dhdv, dudx, dvdx):
    """``dh/dx = dh/du du/dx + dh/dv dv/dx`` (the seed's ``ApplyChainRule``)."""
    return dhdu * dudx + dhdv * dvdx


@device
def _wrap(i, n):
    i %= n
    return i + n if i < 0 else i


@device
def _texel(texels, offset, wid, hgt, channels, i, j, c):
    """Channel ``c`` of texel ``(column i, row-from-bottom j)``, wrapped; the texels are
    stored flat, row 0 at the top (``offset`` is where this map starts)."""
    row = hgt - 1 - _wrap(j, hgt)
    return np.float64(texels[offset + (row * wid + _wrap(i, wid)) * channels + c])


@device
def _cell(u, v, wid, hgt):
    """The texel whose centre is at or below-left of (u, v), and the fractions past it."""
    x = u * wid - 0.5
    y = v * hgt - 0.5
    i = int(math.floor(x))
    j = int(math.floor(y))
    return i, j, x - i, y - j


@device
def _bspline(t):
    """Uniform cubic B-spline weights at offset ``t`` in [0, 1) and their derivatives."""
    s = 1.0 - t
    w0 = s * s * s / 6.0
    w1 = (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0
    w2 = (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0
    w3 = t * t * t / 6.0
    d0 = -0.5 * s * s
    d1 = 1.5 * t * t - 2.0 * t
    d2 = -1.5 * t * t + t + 0.5
    d3 = 0.5 * t * t
    return w0, w1, w2, w3, d0, d1, d2, d3


@device
def height_texels_uv(texels, offset, wid, hgt, u, v, mode):
    """:func:`height_uv` on a height map stored flat (``SceneData.bump_texels``)."""
    i, j, fx, fy = _cell(u, v, wid, hgt)
    if mode == HEIGHT_BILINEAR:
        h00 = _texel(texels, offset, wid, hgt, 1, i, j, 0)
        h10 = _texel(texels, offset, wid, hgt, 1, i + 1, j, 0)
        h01 = _texel(texels, offset, wid, hgt, 1, i, j + 1, 0)
        h11 = _texel(texels, offset, wid, hgt, 1, i + 1, j + 1, 0)
        bottom = h00 + fx * (h10 - h00)
        top = h01 + fx * (h11 - h01)
        value = bottom + fy * (top - bottom)
        dhdx = (h10 - h00) * (1.0 - fy) + (h11 - h01) * fy
        dhdy = top - bottom
        return value, dhdx * wid, dhdy * hgt
    ax0, ax1, ax2, ax3, bx0, bx1, bx2, bx3 = _bspline(fx)
    ay0, ay1, ay2, ay3, by0, by1, by2, by3 = _bspline(fy)
    value = 0.0
    dhdx = 0.0
    dhdy = 0.0
    for b in range(4):
        wy = ay0 if b == 0 else (ay1 if b == 1 else (ay2 if b == 2 else ay3))
        dy = by0 if b == 0 else (by1 if b == 1 else (by2 if b == 2 else by3))
        row = 0.0
        drow = 0.0
        for a in range(4):
            wx = ax0 if a == 0 else (ax1 if a == 1 else (ax2 if a == 2 else ax3))
            dx = bx0 if a == 0 else (bx1 if a == 1 else (bx2 if a == 2 else bx3))
            t = _texel(texels, offset, wid, hgt, 1, i - 1 + a, j - 1 + b, 0)
            row += wx * t
            drow += dx * t
        value += wy * row
        dhdx += wy * drow
        dhdy += dy * row
    return value, dhdx * wid, dhdy * hgt


@device
def derivative_texels_uv(texels, offset, wid, hgt, u, v):
    """:func:`derivative_uv` on a derivative map stored flat (two channels)."""
    i, j, fx, fy = _cell(u, v, wid, hgt)
    out0 = 0.0
    out1 = 0.0
    for b in range(2):
        for a in range(2):
            w = (fx if a else 1.0 - fx) * (fy if b else 1.0 - fy)
            out0 += w * _texel(texels, offset, wid, hgt, 2, i + a, j + b, 0)
            out1 += w * _texel(texels, offset, wid, hgt, 2, i + a, j + b, 1)
    return out0 * wid, out1 * hgt


@device
def normal_texels_uv(texels, offset, wid, hgt, u, v):
    """A tangent-space normal map stored flat (three channels), looked up bilinearly:
    ``(x, y, z)`` as stored (in [-1, 1], not renormalised)."""
    i, j, fx, fy = _cell(u, v, wid, hgt)
    x = 0.0
    y = 0.0
    z = 0.0
    for b in range(2):
        for a in range(2):
            w = (fx if a else 1.0 - fx) * (fy if b else 1.0 - fy)
            x += w * _texel(texels, offset, wid, hgt, 3, i + a, j + b, 0)
            y += w * _texel(texels, offset, wid, hgt, 3, i + a, j + b, 1)
            z += w * _texel(texels, offset, wid, hgt, 3, i + a, j + b, 2)
    return x, y, z


# Mikkelsen 2020, listing 2: z is kept at least 1/128 of the largest of |x|, |y|, so a
# normal at or below the horizon of the tangent frame gives a large, finite gradient.
_MIN_Z = 1.0 / 128.0


@device
def normal_map_gradient(n, t, sign, x, y, z):
    """The surface gradient of a tangent-space normal ``(x, y, z)`` (module docstring).

    ``n`` is the unit normal, ``t`` the (interpolated) tangent, ``sign`` the bitangent
    sign; ``b = sign cross(n, t)``. ``perturb_normal(n, grad)`` then gives the mapped
    normal ``normalize(x t + y b + z n)`` (exactly, when ``t`` is perpendicular to
    ``n``).
    """
    b = cross(n, t)
    zc = max(abs(z), _MIN_Z * max(abs(x), abs(y)))
    if zc == 0.0:
        return (0.0, 0.0, 0.0)
    ds = -x / zc
    dt = -y / zc * sign
    return (ds * t[0] + dt * b[0], ds * t[1] + dt * b[1], ds * t[2] + dt * b[2])


@device
def height_uv(heights, u, v, mode):
    """Reconstructed height and its exact uv derivatives: ``(h, dh/du, dh/dv)``.

    ``heights`` is an (H, W) float array, row 0 at the top; ``mode`` is
    ``HEIGHT_BILINEAR`` or ``HEIGHT_BICUBIC`` (uniform cubic B-spline over the 4 x 4
    texels around the point; it smooths, as GPU "bicubic" height filters do).
    """
    hgt, wid = heights.shape
    return height_texels_uv(heights.ravel(), 0, wid, hgt, u, v, mode)


@device
def derivative_uv(deriv, u, v):
    """uv-space height derivatives from a derivative map: ``(dh/du, dh/dv)``.

    ``deriv`` is the (H, W, 2) texel-space map of :func:`bake_derivative_map` (row 0
    at the top), looked up bilinearly with repeat wrapping and scaled by the texture
    size.
    """
    hgt, wid = deriv.shape[0], deriv.shape[1]
    return derivative_texels_uv(deriv.ravel(), 0, wid, hgt, u, v)


# ---- Screen-space height derivatives (the seed's first two methods) -------------------

#: Which pixels of a 2x2 quad a screen-space derivative differences.
QUAD_FINE = 0
QUAD_COARSE = 1


@device
def quad_derivatives(h00, h10, h01, h11, qx, qy, mode):
    """``(ddx, ddy)`` of a value over a 2x2 pixel quad, as a GPU computes them.

    ``hXY`` is the value at the quad's pixel ``(x0 + X, y0 + Y)`` (y down, as screens
    and luxel's film); ``(qx, qy)`` in {0, 1} is the pixel asking. *Fine* derivatives
    (``dFdxFine``, ``ddx_fine``) difference the asking pixel's own row and column;
    *coarse* ones (``dFdxCoarse``, ``ddx_coarse``) use one row and one column for the
    whole quad, here the top row and the left column, as common hardware does. Either
    way a derivative is a forward or backward difference over one pixel, constant
    over pairs of pixels: the source of the seed's blocky artefacts.
    """
    if mode == QUAD_COARSE:
        return h10 - h00, h01 - h00
    ddx = (h11 - h01) if qy else (h10 - h00)
    ddy = (h11 - h10) if qx else (h01 - h00)
    return ddx, ddy


@device
def quad_uv(u, v, dudx, dvdx, dudy, dvdy, px, py):
    """The uvs at the four pixels of ``(px, py)``'s quad, extrapolated to first order.

    A path tracer has one pixel's hit, not four: the neighbours' texture coordinates
    follow from the ray differentials, ``uv(x', y') = uv + (x' - px) duv/dx +
    (y' - py) duv/dy``. Returns ``(u00, v00, u10, v10, u01, v01, u11, v11, qx, qy)``.
    """
    qx = px & 1
    qy = py & 1
    # Offsets of the quad's left column / top row from the asking pixel: 0 or -1.
    x0 = -qx
    y0 = -qy
    u00 = u + x0 * dudx + y0 * dudy
    v00 = v + x0 * dvdx + y0 * dvdy
    return (
        u00, v00,
        u00 + dudx, v00 + dvdx,
        u00 + dudy, v00 + dvdy,
        u00 + dudx + dudy, v00 + dvdx + dvdy,
        qx, qy,
    )  # fmt: skip


# ---- Baking (Python) -------------------------------------------------------------------


def bake_derivative_map(heights: NDArray[np.floating]) -> NDArray[np.float32]:
    """Texel-space height derivatives ``(dh/di, dh/dj)`` by central differences.

    Parameters
    ----------
    heights : (H, W) float
        Height texels, row 0 at the top (as images are stored).

    Returns
    -------
    (H, W, 2) float32
        Channel 0 the derivative per texel to the right (``+u``), channel 1 per texel
        upwards (``+v``, towards row 0), with repeat wrapping; multiply by ``(W, H)``
        for uv-space derivatives (:func:`derivative_uv` does).
    """
    h = np.asarray(heights, np.float64)
    if h.ndim != 2 or min(h.shape) < 1:
        raise ValueError(f"expected an (H, W) height image, got shape {h.shape}")
    d_right = 0.5 * (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1))
    # Row index grows downwards; +v is upwards.
    d_up = 0.5 * (np.roll(h, 1, axis=0) - np.roll(h, -1, axis=0))
    return np.stack([d_right, d_up], axis=-1).astype(np.float32)


def bake_normal_map(
    heights: NDArray[np.floating], scale: float, size: tuple[float, float] = (1.0, 1.0)
) -> NDArray[np.float32]:
    """Tangent-space normal map of ``scale * heights`` over a ``size`` world-unit tile.

    The surface is assumed parameterised uniformly: one texture repeat spans ``size =
    (width, height)`` world units along the tangent and bitangent (``|dp/du| =
    size[0]``, ``|dp/dv| = size[1]``), which is what a normal map cannot know and a
    derivative map does not need. Returns (H, W, 3) float32 unit normals in
    ``[-1, 1]`` (x along +u, y along +v, z out of the surface); encode with
    ``0.5 n + 0.5`` to store as an image.
    """
    if not (scale == scale and math.isfinite(scale)):
        raise ValueError("scale must be finite")
    d = bake_derivative_map(heights).astype(np.float64)
    h, w = np.asarray(heights).shape
    dhdu = scale * d[..., 0] * w / size[0]
    dhdv = scale * d[..., 1] * h / size[1]
    n = np.stack([-dhdu, -dhdv, np.ones_like(dhdu)], axis=-1)
    return (n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32)


# ---- Materials' bump maps (Python side) ------------------------------------------------


@dataclass(frozen=True)
class BumpMap:
    """A material's bump: a height map, a derivative map or a normal map, and its scale.

    Attributes
    ----------
    texels : (H, W) float32 heights, (H, W, 2) float32 texel-space derivatives
        (:func:`bake_derivative_map`), or (H, W, 3) float32 tangent-space normals in
        [-1, 1] (x along +u, y along +v, z out: OpenGL's and glTF's convention); row 0
        at the top.
    scale : float
        World units of displacement per unit height; for a normal map the factor on
        its x and y (glTF's ``normalTexture.scale``; 1 leaves it as baked).
    filter : "bilinear" or "bicubic"
        Height maps only: the reconstruction whose exact derivatives are used.
    uv_scale, uv_offset : (float, float)
        The uv mapping, as :class:`luxel.textures.image.ImageTexture`'s.
    method : str
        Height maps: a key of ``BUMP_METHODS`` (screen-space methods apply at camera
        hits, where ray differentials exist; other hits use ``"surface"``).
    """

    texels: np.ndarray
    scale: float
    filter: str = "bilinear"
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)
    method: str = "surface"

    def __post_init__(self) -> None:
        t = np.ascontiguousarray(self.texels, np.float32)
        if (
            not (t.ndim == 2 or (t.ndim == 3 and t.shape[2] in (2, 3)))
            or min(t.shape[:2]) < 1
        ):
            raise LuxelError(
                "a bump map is (H, W) heights, (H, W, 2) derivatives or (H, W, 3) "
                f"normals, got {t.shape}"
            )
        if not np.isfinite(t).all():
            raise LuxelError("bump map has NaN or infinite texels")
        if self.filter not in ("bilinear", "bicubic"):
            raise LuxelError(
                f"bump filter must be bilinear or bicubic, got {self.filter!r}"
            )
        if not math.isfinite(self.scale):
            raise LuxelError("bump scale must be finite")
        if self.method not in BUMP_METHODS:
            known = ", ".join(BUMP_METHODS)
            raise LuxelError(f"bump method must be one of {known}, got {self.method!r}")
        if self.method != "surface" and t.ndim == 3:
            kind = "derivative" if t.shape[2] == 2 else "normal"
            raise LuxelError(f"a {kind} map takes no screen-space bump method")
        if self.filter != "bilinear" and t.ndim == 3:
            raise LuxelError("only height maps have a bicubic filter")
        object.__setattr__(self, "texels", t)

    @property
    def source(self) -> int:
        if self.texels.ndim == 2:
            return BUMP_HEIGHT
        return BUMP_DERIVATIVE if self.texels.shape[2] == 2 else BUMP_NORMAL


def build_bump_table(maps: list[BumpMap]) -> tuple[np.ndarray, np.ndarray]:
    """``(bump_texels, bump_info)`` of ``SceneData`` for these maps (in order)."""
    if not maps:
        empty = np.array([[0, 1, 1, 0, 0, 0, 1, 1, 0, 0, 0]], float)
        return np.zeros(1, np.float32), empty
    info = np.zeros((len(maps), BUMP_INFO))
    chunks, offset = [], 0
    for k, m in enumerate(maps):
        h, w = m.texels.shape[:2]
        info[k, [OFFSET, WIDTH, HEIGHT, SOURCE, SCALE]] = offset, w, h, m.source, m.scale
        info[k, FILTER] = HEIGHT_BICUBIC if m.filter == "bicubic" else HEIGHT_BILINEAR
        info[k, UV_SCALE : UV_SCALE + 2] = m.uv_scale
        info[k, UV_OFFSET : UV_OFFSET + 2] = m.uv_offset
        info[k, METHOD] = BUMP_METHODS[m.method]
        chunks.append(m.texels.ravel())
        offset += m.texels.size
    return np.concatenate(chunks).astype(np.float32), info
