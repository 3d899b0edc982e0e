"""Materials (BSDFs): a closed set dispatched by an integer tag.

A kernel sees a material as ``mat_tag[m]`` (one of the ``MAT_*`` constants) and the row
``mat_params[m]`` (``MAT_PARAMS`` float64, laid out as each material's module documents;
entries 0..2 are always the texturable base colour). The four dispatch functions below
hold the only ``if tag == ...`` chains. Each material is one module with a frozen
dataclass (the Python side: defaults, validation, ``params()``) and three device
functions ``<name>_eval``, ``<name>_pdf``, ``<name>_sample``.

================ =================== =============================== =================
type name        class               model                           delta?
================ =================== =============================== =================
``diffuse``      :class:`Diffuse`    Lambert                         no
``blinn_phong``  :class:`BlinnPhong` normalised Blinn-Phong + Lambert no
``mirror``       :class:`Mirror`     ideal specular reflection       yes
``dielectric``   :class:`Dielectric` smooth Fresnel interface        yes
``conductor``    :class:`Conductor`  GGX/Beckmann metal, complex F    when alpha < 1e-3
================ =================== =============================== =================

Kernel interface
    Directions are in the local shading frame (+z = shading normal, the front side);
    ``wo`` points toward the viewer, ``wi`` toward the light; ``base`` is the resolved
    base colour (params[0:3] or a texel).

    ``bsdf_eval(tag, params, base, wo, wi) -> (r, g, b)``
        The BSDF value f, without the cosine; 0 for delta lobes.
    ``bsdf_pdf(tag, params, base, wo, wi) -> float``
        Solid-angle density with which ``bsdf_sample`` returns ``wi`` (non-delta part).
    ``bsdf_sample(tag, params, base, wo, uc, u1, u2) -> (wi, f, pdf, is_delta)``
        ``uc`` picks the lobe, ``(u1, u2)`` the direction. Non-delta: ``f`` and ``pdf``
        equal ``bsdf_eval`` and ``bsdf_pdf`` at ``wi``. Delta: ``pdf`` is the discrete
        probability of the chosen lobe and ``f |wi.z| / pdf`` the path weight.
        ``pdf == 0`` means the sample failed (terminate the path).
    ``bsdf_is_delta(tag, params) -> bool``
        True when every lobe is a delta, so light sampling is pointless.

    Reflection-only materials are two-sided (they mirror wo and wi to +z when wo.z < 0
    and return 0 when wo and wi lie on opposite sides); the dielectric reads the sign of
    wo.z to tell entering (+z, outside) from leaving.

Python side
    ``MATERIALS`` maps scene-file type names to classes (one registration line each);
    ``make_material(type_name, fields)`` builds one from scene-file values and raises
    :class:`LuxelError` naming the file and element on any bad input.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields as dataclass_fields
from os import PathLike
from typing import Any

from luxel.errors import LuxelError
from luxel.materials.blinn_phong import (
    MAT_BLINN_PHONG,
    BlinnPhong,
    blinn_phong_eval,
    blinn_phong_pdf,
    blinn_phong_sample,
)
from luxel.materials.conductor import (
    MAT_CONDUCTOR,
    Conductor,
    conductor_eval,
    conductor_pdf,
    conductor_sample,
)
from luxel.materials.dielectric import (
    MAT_DIELECTRIC,
    Dielectric,
    dielectric_eval,
    dielectric_pdf,
    dielectric_sample,
)
from luxel.materials.diffuse import (
    MAT_DIFFUSE,
    Diffuse,
    diffuse_eval,
    diffuse_pdf,
    diffuse_sample,
)
from luxel.materials.microfacet import ggx_is_smooth
from luxel.materials.mirror import (
    MAT_MIRROR,
    Mirror,
    mirror_eval,
    mirror_pdf,
    mirror_sample,
)
from luxel.util.jit import device

__all__ = [
    "MAT_DIFFUSE",
    "MAT_BLINN_PHONG",
    "MAT_MIRROR",
    "MAT_DIELECTRIC",
    "MAT_CONDUCTOR",
    "Diffuse",
    "BlinnPhong",
    "Mirror",
    "Dielectric",
    "Conductor",
    "Material",
    "MATERIALS",
    "make_material",
    "bsdf_eval",
    "bsdf_pdf",
    "bsdf_sample",
    "bsdf_is_delta",
]

Material = Diffuse | BlinnPhong | Mirror | Dielectric | Conductor

#: Scene-file type name -> material class.
MATERIALS: dict[str, type[Material]] = {
    "diffuse": Diffuse,
    "blinn_phong": BlinnPhong,
    "mirror": Mirror,
    "dielectric": Dielectric,
    "conductor": Conductor,
}


# ---- Dispatch (the only tag chains) -------------------------------------------------


@device
def bsdf_eval(tag, params, base, wo, wi):
    if tag == MAT_DIFFUSE:
        return diffuse_eval(params, base, wo, wi)
    if tag == MAT_BLINN_PHONG:
        return blinn_phong_eval(params, base, wo, wi)
    if tag == MAT_MIRROR:
        return mirror_eval(params, base, wo, wi)
    if tag == MAT_DIELECTRIC:
        return dielectric_eval(params, base, wo, wi)
    if tag == MAT_CONDUCTOR:
        return conductor_eval(params, base, wo, wi)
    return (0.0, 0.0, 0.0)


@device
def bsdf_pdf(tag, params, base, wo, wi):
    if tag == MAT_DIFFUSE:
        return diffuse_pdf(params, base, wo, wi)
    if tag == MAT_BLINN_PHONG:
        return blinn_phong_pdf(params, base, wo, wi)
    if tag == MAT_MIRROR:
        return mirror_pdf(params, base, wo, wi)
    if tag == MAT_DIELECTRIC:
        return dielectric_pdf(params, base, wo, wi)
    if tag == MAT_CONDUCTOR:
        return conductor_pdf(params, base, wo, wi)
    return 0.0


@device
def bsdf_sample(tag, params, base, wo, uc, u1, u2):
    if tag == MAT_DIFFUSE:
        return diffuse_sample(params, base, wo, uc, u1, u2)
    if tag == MAT_BLINN_PHONG:
        return blinn_phong_sample(params, base, wo, uc, u1, u2)
    if tag == MAT_MIRROR:
        return mirror_sample(params, base, wo, uc, u1, u2)
    if tag == MAT_DIELECTRIC:
        return dielectric_sample(params, base, wo, uc, u1, u2)
    if tag == MAT_CONDUCTOR:
        return conductor_sample(params, base, wo, uc, u1, u2)
    return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False


@device
def bsdf_is_delta(tag, params):
    if tag == MAT_MIRROR or tag == MAT_DIELECTRIC:
        return True
    if tag == MAT_CONDUCTOR:
        return ggx_is_smooth(params[9], params[10])
    return False


# ---- Building materials from scene-file values --------------------------------------


def make_material(
    type_name: str,
    fields: Mapping[str, Any],
    *,
    file: str | PathLike[str] | None = None,
    element: str | None = None,
) -> Material:
    """Build a material from the values of a scene file.

    Parameters
    ----------
    type_name : str
        A key of ``MATERIALS``.
    fields : mapping of str to value
        The material's keys (``"type"`` excluded). Lists become tuples; a scalar given
        for a colour is broadcast to grey.
    file, element : optional
        Where the material comes from, for error messages.

    Returns
    -------
    Material
        The validated material.

    Raises
    ------
    LuxelError
        For an unknown type or key (the valid ones are listed), a value of the wrong type
        or out of range.
    """
    cls = MATERIALS.get(type_name)
    if cls is None:
        raise LuxelError(
            f"unknown material type {type_name!r}; valid types: {', '.join(MATERIALS)}",
            file=file,
            element=element,
        )
    valid = [f.name for f in dataclass_fields(cls)]
    unknown = sorted(set(fields) - set(valid))
    if unknown:
        raise LuxelError(
            f"unknown key{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(repr(k) for k in unknown)} for material type {type_name!r}; "
            f"valid keys: {', '.join(valid)}",
            file=file,
            element=element,
        )
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}
    try:
        return cls(**values)
    except LuxelError as err:
        raise LuxelError(err.problem, file=file, element=element) from None
