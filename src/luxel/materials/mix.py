"""Mix material (``mix``): one of two materials, chosen per hit (pbrt-v4's ``mix``).

pbrt-v4's ``MixMaterial`` is not a blend of two BSDFs: at each hit it picks one of its
two materials, the second with probability ``amount``, by a hash of the hit and the
arriving direction, so the choice is deterministic for a given ray and the same for
every integrator (pbrt-v4 ``MixMaterial::ChooseMaterial``). Averaged over the pixel's
samples this is the blend (1 - amount) f_a + amount f_b, with no BSDF that holds both.
luxel chooses in the surface step (:func:`luxel.integrators.surface.choose_material`),
before the material's textures and bump are applied; the chosen material may itself be
a ``mix``. A ``mix`` never reaches the BSDF functions: its kernels below return nothing.

Parameters
----------
materials : (str, str)
    The names of the two materials, defined in the same scene.
amount : float, default 0.5
    Probability of the second, in [0, 1]. Texturable (a grey texture; the mean of an
    RGB one).

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``AMOUNT`` (texturable), ``FIRST`` and ``SECOND``: the two materials' indices in
    the compiled scene (set by :meth:`Mix.bind` when the scene is compiled).

Example (native format)
    ``[materials.worn]`` ``type = "mix"``, ``materials = ["paint", "rust"]``,
    ``amount = 0.3``
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.validation import real
from luxel.util.jit import device

__all__ = ["AMOUNT", "FIRST", "LAYOUT", "MAT_MIX", "SECOND", "Mix"]

AMOUNT = 0
FIRST = 1
SECOND = 2
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("amount", AMOUNT, texturable=True),
        Param("first", FIRST),
        Param("second", SECOND),
    ],
)


@dataclass(frozen=True)
class Mix:
    """The first or the second of two named materials, the second with probability
    ``amount`` (module docstring)."""

    materials: tuple[str, ...] = ()
    amount: float = 0.5
    #: The two materials' indices, set by :meth:`bind` when the scene is compiled.
    indices: tuple[int, int] = (0, 0)

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:
        materials = tuple(self.materials)
        if materials and (
            len(materials) != 2 or not all(isinstance(m, str) for m in materials)
        ):
            raise LuxelError(f"'materials' must name two materials, got {materials!r}")
        object.__setattr__(self, "materials", materials)
        object.__setattr__(self, "amount", real("amount", self.amount, lo=0.0, hi=1.0))

    def bind(self, index_of: Mapping[str, int]) -> Mix:
        """This mix with its materials' indices in the compiled scene."""
        if len(self.materials) != 2:
            raise LuxelError("a mix needs 'materials', the names of two materials")
        missing = [m for m in self.materials if m not in index_of]
        if missing:
            raise LuxelError(
                f"mix names undefined material {missing[0]!r} "
                f"(defined: {', '.join(index_of)})"
            )
        a, b = self.materials
        return replace(self, indices=(index_of[a], index_of[b]))

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        return LAYOUT.pack(amount=self.amount, first=self.indices[0],
                           second=self.indices[1])  # fmt: skip


@device
def mix_eval(params, wo, wi):
    return (0.0, 0.0, 0.0)  # never called: the surface step chose a material


@device
def mix_pdf(params, wo, wi):
    return 0.0


@device
def mix_sample(params, wo, uc, u1, u2):
    return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False


@device
def mix_is_delta(params):
    return True  # nothing to sample lights for


MAT_MIX = register_material(
    "mix", Mix, layout=LAYOUT, base=None,
    eval=mix_eval, pdf=mix_pdf, sample=mix_sample, is_delta=mix_is_delta,
)  # fmt: skip
