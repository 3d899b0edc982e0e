"""Materials (BSDFs): one plugin module each, registered in :data:`MATERIALS`.

A kernel sees a material as a :class:`~luxel.materials.bsdf.BSDF` (its tag and its
parameter row resolved at the hit) and calls the dispatch functions of
:mod:`luxel.materials.bsdf`, whose tag chains the registry generates. Each material is one
module: a frozen dataclass (the Python side: defaults, validation, ``params()``), its row
``LAYOUT`` with named offsets, three or four device functions ``<name>_eval``,
``<name>_pdf``, ``<name>_sample`` (``<name>_is_delta``, ``<name>_eta`` for one that
refracts), and one
:func:`~luxel.materials.bsdf.register_material` call. Adding a material is one new
module plus its import below (or, from outside luxel, importing the module that
registers it before the scene is compiled).

================ =================== =============================== =================
type name        class               model                           delta?
================ =================== =============================== =================
``diffuse``      :class:`Diffuse`    Lambert                         no
``blinn_phong``  :class:`BlinnPhong` normalised Blinn-Phong + Lambert no
``mirror``       :class:`Mirror`     ideal specular reflection       yes
``dielectric``   :class:`Dielectric` Fresnel interface, smooth or    when alpha < 1e-3
                                     GGX/Beckmann rough (Walter 07)
``conductor``    :class:`Conductor`  GGX/Beckmann metal, complex F    when alpha < 1e-3
``thin_          :class:`ThinDie-    thin slab: mirror + straight     yes
dielectric``     lectric`            through, inner reflections
``diffuse_       :class:`Diffuse-    Lambert reflection + Lambert     no
transmission``   Transmission`       transmission
``plastic``      :class:`Plastic`    Mitsuba's smooth plastic:        coat lobe only
                                     Fresnel coat over Lambert
``mix``          :class:`Mix`        one of two materials per hit     (no BSDF)
                                     (pbrt-v4), chosen in the
                                     surface step
================ =================== =============================== =================

Reflection-only materials are two-sided (they mirror wo and wi to +z when wo.z < 0 and
return 0 when wo and wi lie on opposite sides); the dielectric reads the sign of wo.z to
tell entering (+z, outside) from leaving.

Python side
    ``MATERIALS`` maps scene-file type names to plugins (``MATERIALS.classes()`` to
    classes); ``make_material(type_name, fields)`` builds one from scene-file values and
    raises :class:`LuxelError` naming the file and element on any bad input.
"""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from typing import Any

from luxel.materials.blinn_phong import MAT_BLINN_PHONG, BlinnPhong
from luxel.materials.bsdf import (
    BSDF,
    MATERIALS,
    Material,
    bsdf_base,
    bsdf_eta,
    bsdf_eval,
    bsdf_is_delta,
    bsdf_is_lambertian,
    bsdf_pdf,
    bsdf_sample,
    make_bsdf,
    register_material,
)
from luxel.materials.conductor import MAT_CONDUCTOR, Conductor
from luxel.materials.dielectric import MAT_DIELECTRIC, Dielectric
from luxel.materials.diffuse import MAT_DIFFUSE, Diffuse
from luxel.materials.diffuse_transmission import (
    MAT_DIFFUSE_TRANSMISSION,
    DiffuseTransmission,
)
from luxel.materials.mirror import MAT_MIRROR, Mirror
from luxel.materials.mix import MAT_MIX, Mix
from luxel.materials.plastic import MAT_PLASTIC, Plastic
from luxel.materials.thin_dielectric import MAT_THIN_DIELECTRIC, ThinDielectric

__all__ = [
    "BSDF",
    "MAT_DIFFUSE",
    "MAT_BLINN_PHONG",
    "MAT_MIRROR",
    "MAT_DIELECTRIC",
    "MAT_CONDUCTOR",
    "MAT_THIN_DIELECTRIC",
    "MAT_DIFFUSE_TRANSMISSION",
    "MAT_PLASTIC",
    "MAT_MIX",
    "Diffuse",
    "BlinnPhong",
    "Mirror",
    "Dielectric",
    "Conductor",
    "ThinDielectric",
    "DiffuseTransmission",
    "Plastic",
    "Mix",
    "Material",
    "MATERIALS",
    "make_material",
    "FEATURE_SETS",
    "feature_set_tags",
    "make_bsdf",
    "register_material",
    "bsdf_base",
    "bsdf_eta",
    "bsdf_eval",
    "bsdf_is_delta",
    "bsdf_is_lambertian",
    "bsdf_pdf",
    "bsdf_sample",
]


# ---- Feature sets: which BSDFs a scene's kernels compile -----------------------------

#: Nested sets of material types. A compiled scene's kernels dispatch to the smallest
#: set that holds every material the scene uses (all registered materials if none
#: does): each BSDF added to a kernel lengthens its cold compile (the path kernel of a
#: Lambertian scene compiles in about 30 s, against about 60 s with every material),
#: while each distinct set is a separate specialisation, compiled and cached on its
#: own. A few nested sets keep both small: the common scenes compile only what they
#: need, and no scene compiles more than three variants.
FEATURE_SETS: tuple[tuple[str, ...], ...] = (
    ("diffuse",),
    ("diffuse", "blinn_phong", "mirror", "dielectric", "conductor"),
)


def feature_set_tags(names: set[str]) -> tuple[int, ...] | None:
    """The tags of the smallest :data:`FEATURE_SETS` entry holding the material types
    ``names``, or None (compile them all)."""
    for tier in FEATURE_SETS:
        if names <= set(tier):
            return tuple(MATERIALS[n].tag for n in tier if n in MATERIALS)
    return None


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
        A name in ``MATERIALS``.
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
    return MATERIALS.make(type_name, fields, file=file, element=element)
