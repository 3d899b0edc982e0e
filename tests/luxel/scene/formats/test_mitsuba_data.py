"""``mitsuba_data``: the named conductors' RGB IOR are those of the installed Mitsuba 3
(the ``peers`` extra), and every one of them imports."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from luxel.materials import Conductor
from luxel.scene.formats.mitsuba_data import MITSUBA_CONDUCTORS


def test_every_named_conductor_makes_a_valid_material():
    for eta, k in MITSUBA_CONDUCTORS.values():
        Conductor(eta=tuple(max(c, 1e-4) for c in eta), k=k)


def test_the_table_is_mitsubas():
    pytest.importorskip("mitsuba", reason="Mitsuba 3 is a comparison peer: luxel[peers]")
    from luxel.tools.peers import import_mitsuba

    mi = import_mitsuba("scalar_rgb")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, (eta, k) in MITSUBA_CONDUCTORS.items():
            p = mi.traverse(mi.load_dict({"type": "conductor", "material": name}))
            for key, value in (("eta", eta), ("k", k)):
                got = np.array(p[f"{key}.value"])
                np.testing.assert_allclose(got, value, rtol=1e-5, atol=1e-6)
