"""Smooth plastic material (``plastic``): a diffuse base under a smooth dielectric coat.

Mitsuba 3's ``plastic`` model. Light is either reflected by the coat's smooth interface,
with the Fresnel reflectance F(cos theta) of relative IOR eta, or enters, scatters
diffusely in the base and leaves through the interface again. The diffuse part

    f_d(wo, wi) = rho' (1 - F(cos theta_o)) (1 - F(cos theta_i)) / (pi eta^2),
    rho' = rho / (1 - F_dr)     (or rho / (1 - rho F_dr) with ``nonlinear``)

accounts for light reflected back into the base by the inside of the interface any
number of times: F_dr is the interface's diffuse (hemispherically averaged) reflectance
seen from inside, F_dr = int F(cos theta, 1 / eta) 2 cos theta sin theta dtheta, which
includes total internal reflection. ``nonlinear`` makes the base's own albedo take part
in each internal bounce (saturating colours as a real coated material does); the default
linear form keeps the diffuse colour as given: the albedo is then exactly
F(cos theta_o) + (1 - F(cos theta_o)) rho. (Mitsuba uses polynomial fits of F_dr,
within 0.1 % for eta in 1 ... 2; luxel integrates it.) The 1 / eta^2 is the radiance
compression inside the coat (see :mod:`luxel.materials.dielectric`).

Both faces are alike (luxel's reflection-only convention; Mitsuba's plastic is
front-facing and is usually wrapped in ``twosided``).

Parameters
----------
diffuse_reflectance : rgb or float, default (0.5, 0.5, 0.5)
    Albedo rho of the base, in [0, 1]. Texturable: this is the base colour.
specular_reflectance : rgb or float, default (1.0, 1.0, 1.0)
    Tint of the coat's reflection, in [0, 1]. Texturable.
int_ior, ext_ior : float or str, default 1.49 ("polypropylene"), 1.0
    Indices of refraction of the coat and of the outside.
nonlinear : bool, default False
    The base's albedo enters every internal bounce (module docstring).

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``DIFFUSE`` (3, texturable, the base colour), ``SPECULAR`` (3, texturable),
    ``ETA``, ``FDR`` (F_dr from inside), ``SPECULAR_WEIGHT`` (the share of samples
    steered to the coat, mean(specular) / (mean(diffuse) + mean(specular)), Mitsuba's
    choice), ``NONLINEAR`` (0 or 1).

Sampling
    The coat is chosen with probability P_s = F w / (F w + (1 - F)(1 - w)),
    F = F(cos theta_o), w = ``SPECULAR_WEIGHT``: a delta lobe (mirror direction, path
    weight tint F / P_s); otherwise a cosine-weighted direction, pdf = (1 - P_s)
    |cos theta_i| / pi. ``bsdf_eval`` / ``bsdf_pdf`` give the diffuse part only, as for
    any material whose delta lobe light sampling cannot hit.

Example
    ``{"type": "plastic", "diffuse_reflectance": [0.7, 0.1, 0.1]}``
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.dielectric import ior_value
from luxel.materials.fresnel import fresnel_dielectric
from luxel.materials.validation import rgb
from luxel.util.jit import device
from luxel.util.sampling import INV_PI, sample_cosine_hemisphere

__all__ = [
    "LAYOUT",
    "MAT_PLASTIC",
    "Plastic",
    "diffuse_fresnel_reflectance",
    "plastic_eval",
    "plastic_pdf",
    "plastic_sample",
]

DIFFUSE = 0
SPECULAR = 3
ETA = 6
FDR = 7
SPECULAR_WEIGHT = 8
NONLINEAR = 9
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("diffuse_reflectance", DIFFUSE, 3, texturable=True),
        Param("specular_reflectance", SPECULAR, 3, texturable=True),
        Param("eta", ETA),
        Param("fdr", FDR),
        Param("specular_weight", SPECULAR_WEIGHT),
        Param("nonlinear", NONLINEAR),
    ],
)


def diffuse_fresnel_reflectance(eta: float, nodes: int = 256) -> float:
    """F_dr(eta) = int_0^1 F(mu, eta) 2 mu dmu, the Fresnel reflectance averaged over a
    cosine-weighted hemisphere of incidence, by Gauss-Legendre quadrature in mu (the
    integrand has a kink at the critical angle for eta < 1: the rule is split there)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    edges = [0.0, 1.0]
    if eta < 1.0:
        edges = [0.0, math.sqrt(max(0.0, 1.0 - eta * eta)), 1.0]  # cos of the critical
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:], strict=False):
        mu = 0.5 * (b - a) * x + 0.5 * (a + b)
        F = np.array([fresnel_dielectric(float(m), eta) for m in mu])
        total += 0.5 * (b - a) * float(np.sum(w * F * 2.0 * mu))
    return total


@dataclass(frozen=True)
class Plastic:
    """Diffuse base under a smooth coat; IORs may be names (``"polypropylene"``)."""

    diffuse_reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)
    specular_reflectance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    int_ior: float | str = 1.49
    ext_ior: float | str = 1.0
    nonlinear: bool = False

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:
        object.__setattr__(self, "int_ior", ior_value("int_ior", self.int_ior))
        object.__setattr__(self, "ext_ior", ior_value("ext_ior", self.ext_ior))
        for name in ("diffuse_reflectance", "specular_reflectance"):
            object.__setattr__(self, name, rgb(name, getattr(self, name), hi=1.0))
        object.__setattr__(self, "nonlinear", bool(self.nonlinear))

    @property
    def eta(self) -> float:
        """Relative IOR int_ior / ext_ior."""
        return float(self.int_ior) / float(self.ext_ior)

    @classmethod
    def white(cls) -> Plastic:
        """Its most reflective configuration (the registry's furnace test): white base
        and coat, whose albedo is exactly 1 at every angle: F + (1 - F) rho (1 - F_dr)
        / (1 - rho F_dr) with rho = 1, using 1 - F_dr(eta) = eta^2 (1 - F_dr(1 / eta))
        for the light leaving through the coat."""
        return cls(diffuse_reflectance=1.0)

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        d = float(np.mean(self.diffuse_reflectance))
        s = float(np.mean(self.specular_reflectance))
        return LAYOUT.pack(
            diffuse_reflectance=self.diffuse_reflectance,
            specular_reflectance=self.specular_reflectance,
            eta=self.eta,
            fdr=diffuse_fresnel_reflectance(1.0 / self.eta),
            specular_weight=s / (d + s) if d + s > 0.0 else 0.5,
            nonlinear=1.0 if self.nonlinear else 0.0,
        )


@device
def _coat_probability(params, cos_o):
    F = fresnel_dielectric(cos_o, params[ETA])
    w = params[SPECULAR_WEIGHT]
    ps = F * w
    pd = (1.0 - F) * (1.0 - w)
    if ps + pd == 0.0:
        return F, 0.0
    return F, ps / (ps + pd)


@device
def plastic_eval(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return (0.0, 0.0, 0.0)
    Fo = fresnel_dielectric(abs(wo[2]), params[ETA])
    Fi = fresnel_dielectric(abs(wi[2]), params[ETA])
    eta = params[ETA]
    s = (1.0 - Fo) * (1.0 - Fi) * INV_PI / (eta * eta)
    fdr = params[FDR]
    r, g, b = params[DIFFUSE], params[DIFFUSE + 1], params[DIFFUSE + 2]
    if params[NONLINEAR] != 0.0:
        return (r * s / (1.0 - r * fdr), g * s / (1.0 - g * fdr), b * s / (1.0 - b * fdr))
    k = s / (1.0 - fdr)
    return (r * k, g * k, b * k)


@device
def plastic_pdf(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return 0.0
    _, ps = _coat_probability(params, abs(wo[2]))
    return (1.0 - ps) * abs(wi[2]) * INV_PI


@device
def plastic_sample(params, wo, uc, u1, u2):
    c = abs(wo[2])
    if c == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    F, ps = _coat_probability(params, c)
    if uc < ps:
        s = F / c
        return (
            (-wo[0], -wo[1], wo[2]),
            (params[SPECULAR] * s, params[SPECULAR + 1] * s, params[SPECULAR + 2] * s),
            ps,
            True,
        )
    wi = sample_cosine_hemisphere(u1, u2)
    if wo[2] < 0.0:
        wi = (wi[0], wi[1], -wi[2])
    pdf = plastic_pdf(params, wo, wi)
    if pdf == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    return wi, plastic_eval(params, wo, wi), pdf, False


MAT_PLASTIC = register_material(
    "plastic", Plastic, layout=LAYOUT, base="diffuse_reflectance",
    eval=plastic_eval, pdf=plastic_pdf, sample=plastic_sample,
)  # fmt: skip
