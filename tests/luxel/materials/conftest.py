"""Helpers for the material tests: jitted batch loops, chi-square, furnace estimates.

The loops call the kernel-side dispatch functions many times in one compiled call. The
chi-square test follows Mitsuba 3's ``chi2`` module: bin the sphere of directions in
(cos theta, phi), integrate the pdf over every bin numerically (Gauss-Legendre), pool
cells whose expected count is below 5, and compare with scipy. A "failed sample" cell
(pdf = 0) carries the missing mass, so the counts and expectations sum to the same total.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numba
import numpy as np
import pytest
from scipy import stats

from luxel.materials import (
    MATERIALS,
    bsdf_eta,
    bsdf_eval,
    bsdf_is_delta,
    bsdf_pdf,
    bsdf_sample,
    make_bsdf,
)

#: Per-test significance for chi-square. With fixed seeds the outcome is deterministic;
#: 1e-3 leaves room for ~10 tests per file at a family-wise level of about 1 %.
P_MIN = 1e-3


@numba.njit
def _sample_many(bsdf, wo, u):
    n = u.shape[0]
    wi = np.empty((n, 3))
    f = np.empty((n, 3))
    pdf = np.empty(n)
    delta = np.empty(n, np.bool_)
    w = (wo[0], wo[1], wo[2])
    for i in range(n):
        d, fi, p, de = bsdf_sample(bsdf, w, u[i, 0], u[i, 1], u[i, 2])
        for k in range(3):
            wi[i, k] = d[k]
            f[i, k] = fi[k]
        pdf[i] = p
        delta[i] = de
    return wi, f, pdf, delta


@numba.njit
def _eval_many(bsdf, wo, wi):
    n = wi.shape[0]
    f = np.empty((n, 3))
    w = (wo[0], wo[1], wo[2])
    for i in range(n):
        fi = bsdf_eval(bsdf, w, (wi[i, 0], wi[i, 1], wi[i, 2]))
        for k in range(3):
            f[i, k] = fi[k]
    return f


@numba.njit
def _pdf_many(bsdf, wo, wi):
    n = wi.shape[0]
    pdf = np.empty(n)
    w = (wo[0], wo[1], wo[2])
    for i in range(n):
        pdf[i] = bsdf_pdf(bsdf, w, (wi[i, 0], wi[i, 1], wi[i, 2]))
    return pdf


def direction(theta_deg: float, phi_deg: float = 30.0) -> np.ndarray:
    """Unit vector at polar angle theta (from +z) and azimuth phi, degrees."""
    t = math.radians(theta_deg)
    p = math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


def uniform_sphere(n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, 3)`` directions uniform on the sphere (independent of luxel's warps)."""
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def bsdf_of(material, base=None):
    """The :class:`BSDF` of ``material``; ``base`` replaces its base colour (as a texel
    of a texture on it would, through the surface step)."""
    row = material.params()
    if base is not None:
        plugin = MATERIALS.of(material)
        k = plugin.layout.offset(plugin.traits["base"])
        row[k : k + 3] = base
    return make_bsdf(material, row)


def sample(material, wo, n: int, seed: int, base=None):
    """``bsdf_sample`` for ``n`` random sample triples: ``(wi, f, pdf, delta)`` arrays."""
    u = np.random.default_rng(seed).random((n, 3))
    return _sample_many(bsdf_of(material, base), np.asarray(wo, np.float64), u)


def evaluate(material, wo, wi, base=None):
    """``bsdf_eval`` for each row of ``wi`` ``(n, 3)``: ``(n, 3)``."""
    return _eval_many(bsdf_of(material, base), np.asarray(wo, np.float64), wi)


def density(material, wo, wi, base=None):
    """``bsdf_pdf`` for each row of ``wi`` ``(n, 3)``: ``(n,)``."""
    return _pdf_many(bsdf_of(material, base), np.asarray(wo, np.float64), wi)


def _gauss_rects(fn, rects: np.ndarray, nodes: int) -> np.ndarray:
    """Tensor Gauss-Legendre integral of ``fn`` over rectangles in (cos theta, phi).

    The nodes are placed in theta (d cos theta = sin theta d theta): a pdf that is smooth
    on the sphere is smooth in theta, but not in cos theta near the poles.
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    t0 = np.arccos(np.clip(rects[:, 1], -1.0, 1.0))
    t1 = np.arccos(np.clip(rects[:, 0], -1.0, 1.0))
    ht = 0.5 * (t1 - t0)[:, None]
    hp = 0.5 * (rects[:, 3] - rects[:, 2])[:, None]
    t = 0.5 * (t0 + t1)[:, None] + ht * x  # (R, nodes)
    p = 0.5 * (rects[:, 2] + rects[:, 3])[:, None] + hp * x
    tt = np.broadcast_to(t[:, :, None], (len(rects), nodes, nodes))
    pp = np.broadcast_to(p[:, None, :], (len(rects), nodes, nodes))
    s = np.sin(tt)
    dirs = np.stack([s * np.cos(pp), s * np.sin(pp), np.cos(tt)], axis=-1).reshape(-1, 3)
    vals = fn(dirs).reshape(len(rects), nodes, nodes)
    return np.einsum("ran,ra,rn->r", vals, ht * w * np.sin(t), hp * w)


def _integrate_cells(fn, rects: np.ndarray, nodes: int, tol: float, depth: int = 10):
    """Adaptive cubature over each rectangle ``(R, 4)``: (c0, c1, p0, p1).

    A rectangle is split in four until its four children agree with it to ``tol``
    (the pdfs of glossy lobes at grazing angles vary on scales far below a bin).
    """
    out = np.zeros(len(rects))
    owner = np.arange(len(rects))
    coarse = _gauss_rects(fn, rects, nodes)
    for level in range(depth + 1):
        cm = 0.5 * (rects[:, 0] + rects[:, 1])
        pm = 0.5 * (rects[:, 2] + rects[:, 3])
        kids = np.concatenate(
            [
                np.stack([rects[:, 0], cm, rects[:, 2], pm], axis=1),
                np.stack([rects[:, 0], cm, pm, rects[:, 3]], axis=1),
                np.stack([cm, rects[:, 1], rects[:, 2], pm], axis=1),
                np.stack([cm, rects[:, 1], pm, rects[:, 3]], axis=1),
            ]
        )
        fine_each = _gauss_rects(fn, kids, nodes)
        fine = fine_each.reshape(4, -1).sum(axis=0)
        done = np.abs(fine - coarse) <= tol * 0.25**level
        if level == depth:
            done[:] = True
        np.add.at(out, owner[done], fine[done])
        keep = np.tile(~done, 4)
        rects = kids[keep]
        coarse = fine_each[keep]
        owner = np.tile(owner, 4)[keep]
        if len(rects) == 0:
            break
    return out


def chi2_pvalue(
    material,
    wo,
    *,
    n_samples: int = 200_000,
    n_cos: int = 16,
    n_phi: int = 32,
    nodes: int = 8,
    seed: int = 1,
    pdf_material=None,
) -> float:
    """p-value of the hypothesis that ``bsdf_sample`` draws wi with density ``bsdf_pdf``.

    ``pdf_material`` (default: ``material``) supplies the pdf, so a test can check that
    a mismatched pdf is rejected.
    """
    wi, _, pdf, delta = sample(material, wo, n_samples, seed)
    # Samples of a delta lobe (a coat's mirror) lie outside the density: they join the
    # failed ones in the cell of the missing mass.
    ok = (pdf > 0.0) & ~delta
    assert ok.any(), "chi-square needs a BSDF with a non-delta lobe"
    cos = np.clip(wi[ok, 2], -1.0, 1.0)
    phi = np.mod(np.arctan2(wi[ok, 1], wi[ok, 0]), 2.0 * np.pi)
    observed, _, _ = np.histogram2d(
        cos, phi, bins=(n_cos, n_phi), range=((-1.0, 1.0), (0.0, 2.0 * np.pi))
    )
    ce = np.linspace(-1.0, 1.0, n_cos + 1)
    pe = np.linspace(0.0, 2.0 * np.pi, n_phi + 1)
    c0, p0 = np.meshgrid(ce[:-1], pe[:-1], indexing="ij")
    c1, p1 = np.meshgrid(ce[1:], pe[1:], indexing="ij")
    rects = np.stack([c0.ravel(), c1.ravel(), p0.ravel(), p1.ravel()], axis=1)
    pdf_of = pdf_material or material
    integral = _integrate_cells(
        lambda d: density(pdf_of, wo, d), rects, nodes, tol=0.05 / n_samples
    ).reshape(n_cos, n_phi)
    expected = n_samples * integral
    cells_obs = np.append(observed.ravel(), n_samples - ok.sum())
    cells_exp = np.append(expected.ravel(), max(0.0, n_samples - expected.sum()))
    # Pool the sparse cells (Mitsuba's chi2: expected < 5) into one.
    order = np.argsort(cells_exp)
    cells_obs = cells_obs[order]
    cells_exp = cells_exp[order]
    cut = int(np.searchsorted(np.cumsum(cells_exp), 5.0)) + 1
    cut = max(cut, int(np.searchsorted(cells_exp, 5.0)))
    obs = np.append(cells_obs[cut:], cells_obs[:cut].sum())
    exp = np.append(cells_exp[cut:], cells_exp[:cut].sum())
    if exp[-1] == 0.0:
        # Nothing expected in the pooled cell: any sample there is an outright failure.
        if obs[-1] > 0:
            return 0.0
        obs = obs[:-1]
        exp = exp[:-1]
    exp = exp * (obs.sum() / exp.sum())
    return float(stats.chisquare(obs, exp).pvalue)


def albedo_sampled(material, wo, n: int, seed: int, non_delta: bool = False):
    """Mean and standard error ``(3,)`` of f |cos theta_i| / pdf over ``bsdf_sample``
    (``non_delta``: the samples of delta lobes count as 0)."""
    wi, f, pdf, delta = sample(material, wo, n, seed)
    ok = pdf > 0.0
    if non_delta:
        ok &= ~delta
    w = np.zeros((n, 3))
    w[ok] = f[ok] * np.abs(wi[ok, 2:3]) / pdf[ok, None]
    return w.mean(axis=0), w.std(axis=0, ddof=1) / math.sqrt(n)


def albedo_uniform(material, wo, n: int, seed: int):
    """Mean and standard error ``(3,)`` of 4 pi f |cos theta_i| over uniform wi."""
    wi = uniform_sphere(n, np.random.default_rng(seed))
    w = 4.0 * np.pi * evaluate(material, wo, wi) * np.abs(wi[:, 2:3])
    return w.mean(axis=0), w.std(axis=0, ddof=1) / math.sqrt(n)


def assert_sample_consistent(material, wo, n: int = 2000, seed: int = 7) -> None:
    """Non-delta samples carry exactly ``bsdf_eval`` and ``bsdf_pdf`` of their wi."""
    wi, f, pdf, delta = sample(material, wo, n, seed)
    ok = (pdf > 0.0) & ~delta
    assert ok.sum() > n // 5  # a coat may take most samples at grazing angles
    np.testing.assert_allclose(
        f[ok], evaluate(material, wo, wi[ok]), rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose(
        pdf[ok], density(material, wo, wi[ok]), rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.norm(wi[ok], axis=1), 1.0, rtol=1e-9)


# ---- The checks of every registered material -----------------------------------------
# For non-delta materials: samples carry bsdf_eval and bsdf_pdf of their direction;
# chi-square of sampling against the pdf at three angles; reciprocity f(wo, wi) =
# f(wi, wo) (reflection: every non-delta material luxel has); the sampled albedo
# agrees with a uniform-sphere estimate. For all: white furnace, the albedo
# E[f |cos| / pdf] is at most 1 (within 4.5 standard errors) from the front side.

THETAS = (10.0, 45.0, 80.0)


def is_delta(material) -> bool:
    return bool(bsdf_is_delta(make_bsdf(material)))


def check_material(material, *, n: int = 100_000) -> None:
    """The checks every registered material must pass (``test_registered.py``)."""
    bk = SimpleNamespace(**_KIT)
    delta = is_delta(material)
    for theta in THETAS:
        wo = bk.direction(theta)
        mean, err = bk.albedo_sampled(material, wo, n, seed=11)
        assert np.all(mean <= 1.0 + 4.5 * err + 1e-9), (material, theta, mean, err)
        if delta:
            continue
        bk.assert_sample_consistent(material, wo)
        assert bk.chi2_pvalue(material, wo, n_samples=n) > bk.P_MIN, (material, theta)
        # The non-delta lobes' albedo two ways (a delta lobe has no f to integrate).
        nd, nd_err = bk.albedo_sampled(material, wo, n, seed=11, non_delta=True)
        ref, ref_err = bk.albedo_uniform(material, wo, 4 * n, seed=12)
        tol = 5.0 * np.hypot(nd_err, ref_err) + 1e-6
        assert np.all(np.abs(nd - ref) <= tol), (material, theta, nd, ref)
    if not delta:
        rng = np.random.default_rng(5)
        wo = bk.uniform_sphere(64, rng)
        wi = bk.uniform_sphere(64, rng)
        bsdf = make_bsdf(material)
        for a, b in zip(wo, wi, strict=True):
            f_ab = bk.evaluate(material, a, b[None])[0]
            f_ba = bk.evaluate(material, b, a[None])[0]
            # Reciprocity of radiance BSDFs: f(a, b) eta'^2 = f(b, a), eta' the relative
            # IOR crossed from a to b (1 unless refracted; pbrt-v4 eq. 9.32).
            eta = bsdf_eta(bsdf, tuple(a), tuple(b))
            np.testing.assert_allclose(f_ab * eta**2, f_ba, rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="session")
def bk():
    """BSDF test kit: batch loops, chi-square, furnace estimates."""
    return SimpleNamespace(**_KIT, check_material=check_material)


_KIT = dict(
    P_MIN=P_MIN,
    direction=direction,
    uniform_sphere=uniform_sphere,
    sample=sample,
    evaluate=evaluate,
    density=density,
    chi2_pvalue=chi2_pvalue,
    albedo_sampled=albedo_sampled,
    albedo_uniform=albedo_uniform,
    assert_sample_consistent=assert_sample_consistent,
    bsdf_of=bsdf_of,
)
