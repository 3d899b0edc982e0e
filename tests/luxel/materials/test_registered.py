"""Every registered material, enumerated from the registry, passes the same checks.

No list of materials is written here: a plugin registered in ``luxel.materials`` is
checked by being there (``bk.check_material``, in conftest: white furnace for all;
consistency, chi-square, reciprocity and two albedo estimates for non-delta ones).
"""

from __future__ import annotations

import pytest

from luxel.materials import MATERIALS


def material_cases(plugin) -> list:
    """Its defaults and, where its class has one, its ``white()`` configuration."""
    cases = [plugin.cls()]
    white = getattr(plugin.cls, "white", None)
    if white is not None:
        cases.append(white())
    return cases


CASES = [
    pytest.param(m, id=f"{plugin.name}-{k}")
    for plugin in MATERIALS
    for k, m in enumerate(material_cases(plugin))
]


def test_the_registry_is_not_empty():
    assert len(MATERIALS) >= 5
    assert len(CASES) >= len(MATERIALS)


@pytest.mark.parametrize("material", CASES)
def test_registered_material(bk, material):
    bk.check_material(material)


@pytest.mark.parametrize("plugin", list(MATERIALS), ids=lambda p: p.name)
def test_layout_and_traits(plugin):
    row = plugin.cls().params()
    assert row.shape == (MATERIALS.width,)
    if plugin.traits["base"] is not None:  # None: no BSDF itself (mix)
        base = plugin.layout[plugin.traits["base"]]
        assert base.size == 3 and base.texturable
    assert plugin.cls.tag == plugin.tag
    # Every cell a plugin writes is named by its layout.
    named = {c for p in plugin.layout for c in range(p.offset, p.offset + p.size)}
    for case in material_cases(plugin):
        assert {int(i) for i in case.params().nonzero()[0]} <= named
