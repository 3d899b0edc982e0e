"""Fresnel reflectance and Snell refraction at a smooth interface, in the local frame.

``eta`` is always the *relative* index of refraction n_inside / n_outside, the inside
being the -z side of the shading frame. A negative cosine means that the incident
direction is inside, and the functions then use 1 / eta (pbrt-v4 section 9.3).

Functions
---------
``fresnel_dielectric_polarized(cos_theta_i, eta) -> (r_s, r_p)``
    Reflectance of s- and p-polarised light (the squared amplitude ratios r_perp, r_parl
    of pbrt-v4's ``FrDielectric``); both 1 under total internal reflection.
``fresnel_dielectric(cos_theta_i, eta) -> F``
    Unpolarised reflectance (r_s + r_p) / 2, pbrt-v4's ``FrDielectric``.
``fresnel_conductor(cos_theta_i, eta, k) -> F``
    Unpolarised reflectance of a conductor with complex IOR eta + i k relative to the
    outside, one wavelength (channel) at a time, in real arithmetic; exact, equivalent to
    pbrt-v4's complex-arithmetic ``FrComplex``, written as pbrt-v3's ``FrConductor``
    (after S. Lagarde, "Memo on Fresnel equations", 2013).
``refract(w, eta) -> (ok, wt, etap)``
    Snell refraction of ``w`` (pointing away from the surface) through the interface with
    normal +z: ``wt`` on the other side, ``etap`` the relative IOR actually crossed
    (eta or 1/eta); ``ok`` is False under total internal reflection (pbrt-v4's
    ``Refract``).
"""

from __future__ import annotations

import math

from luxel.util.jit import device

__all__ = [
    "fresnel_dielectric_polarized",
    "fresnel_dielectric",
    "fresnel_conductor",
    "refract",
    "refract_about",
]


@device
def fresnel_dielectric_polarized(cos_theta_i, eta):
    cos_i = min(1.0, max(-1.0, cos_theta_i))
    if cos_i < 0.0:
        # Arriving from the inside: the interface seen from there has IOR 1 / eta.
        eta = 1.0 / eta
        cos_i = -cos_i
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return 1.0, 1.0
    cos_t = math.sqrt(max(0.0, 1.0 - sin2_t))
    r_p = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    r_s = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return r_s * r_s, r_p * r_p


@device
def fresnel_dielectric(cos_theta_i, eta):
    r_s, r_p = fresnel_dielectric_polarized(cos_theta_i, eta)
    return 0.5 * (r_s + r_p)


@device
def fresnel_conductor(cos_theta_i, eta, k):
    cos_i = min(1.0, max(0.0, abs(cos_theta_i)))
    cos2 = cos_i * cos_i
    sin2 = 1.0 - cos2
    eta2 = eta * eta
    k2 = k * k
    # a^2 + b^2 = |(eta + ik)^2 - sin^2|, with a the real part of its square root.
    t0 = eta2 - k2 - sin2
    a2pb2 = math.sqrt(t0 * t0 + 4.0 * eta2 * k2)
    a = math.sqrt(max(0.0, 0.5 * (a2pb2 + t0)))
    t1 = a2pb2 + cos2
    t2 = 2.0 * cos_i * a
    if t1 + t2 == 0.0:
        # Grazing incidence on an index-matched, lossless interface: the limit is 1.
        return 1.0
    r_s = (t1 - t2) / (t1 + t2)
    t3 = cos2 * a2pb2 + sin2 * sin2
    t4 = t2 * sin2
    r_p = r_s * (t3 - t4) / (t3 + t4)
    return 0.5 * (r_s + r_p)


@device
def refract(w, eta):
    cos_i = w[2]
    nz = 1.0
    if cos_i < 0.0:
        eta = 1.0 / eta
        cos_i = -cos_i
        nz = -1.0
    sin2_t = max(0.0, 1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return False, (0.0, 0.0, 0.0), eta
    cos_t = math.sqrt(max(0.0, 1.0 - sin2_t))
    # wt = -w / eta + (cos_i / eta - cos_t) n, with n the normal on w's side.
    inv = 1.0 / eta
    wt = (-w[0] * inv, -w[1] * inv, -w[2] * inv + (cos_i * inv - cos_t) * nz)
    return True, wt, eta


@device
def refract_about(w, n, eta):
    """Refraction of ``w`` through a surface of normal ``n`` (any unit normal; a rough
    interface passes its microfacet normal), ``eta`` = IOR behind ``n`` / IOR in front.

    Returns ``(ok, wt, etap)`` as :func:`refract`: ``ok`` False under total internal
    reflection; ``etap`` the relative IOR crossed (``eta``, or ``1 / eta`` when ``w``
    arrives from behind ``n``). Snell's law in vector form (pbrt-v4 eq. 9.5).
    """
    cos_i = w[0] * n[0] + w[1] * n[1] + w[2] * n[2]
    nx, ny, nz = n[0], n[1], n[2]
    if cos_i < 0.0:
        eta = 1.0 / eta
        cos_i = -cos_i
        nx, ny, nz = -nx, -ny, -nz
    sin2_t = max(0.0, 1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return False, (0.0, 0.0, 0.0), eta
    cos_t = math.sqrt(max(0.0, 1.0 - sin2_t))
    inv = 1.0 / eta
    k = cos_i * inv - cos_t
    return True, (-w[0] * inv + k * nx, -w[1] * inv + k * ny, -w[2] * inv + k * nz), eta
