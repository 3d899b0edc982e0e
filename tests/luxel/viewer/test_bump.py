"""The panel's bump choices: offered by what the scene has, applied alike to the scene
(raster) and, without recompiling, to its compiled data (path tracer)."""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.scene.compile import compile_scene
from luxel.textures.bump import BUMP_METHODS
from luxel.viewer.bump import (
    LABELS,
    apply_to_data,
    apply_to_scene,
    bump_choices,
    describe,
)


def test_choices_follow_the_scenes_maps(bumped_plane):
    assert bump_choices(luxel.load()) == ["scene"]
    assert "no bump maps" in describe(luxel.load())
    assert bump_choices(bumped_plane()) == ["scene", *BUMP_METHODS, "none"]
    # A derivative map has no method to choose: only on or off.
    assert bump_choices(bumped_plane(source="derivative")) == ["scene", "none"]
    assert describe(bumped_plane(source="derivative")) == "bump maps: 1 derivative"
    assert set(LABELS) >= set(bump_choices(bumped_plane()))


@pytest.mark.parametrize("choice", ["scene", *BUMP_METHODS, "none"])
@pytest.mark.parametrize("source", ["height", "derivative"])
def test_data_edit_equals_compiling_the_edited_scene(bumped_plane, choice, source):
    scene = bumped_plane(source=source)
    if choice not in bump_choices(scene):
        choice = "none" if choice != "scene" else choice
    data = compile_scene(scene)
    edited = apply_to_data(data, choice)
    expected = compile_scene(apply_to_scene(scene, choice))
    np.testing.assert_array_equal(edited.mat_bump, expected.mat_bump)
    if choice != "none":  # with no map used the tables may differ, unread
        np.testing.assert_array_equal(edited.bump_info, expected.bump_info)
    if choice in BUMP_METHODS and source == "height":
        assert (edited.bump_info[:, 10] == BUMP_METHODS[choice]).all()
    # The original scene and data are untouched.
    assert scene.materials["m"].bump is not None
    assert scene.materials["m"].bump.method == "surface"
    np.testing.assert_array_equal(data.bump_info, compile_scene(scene).bump_info)


def test_unknown_choice_is_refused(bumped_plane):
    with pytest.raises(ValueError, match="unknown bump choice"):
        apply_to_scene(bumped_plane(), "bilinear")
