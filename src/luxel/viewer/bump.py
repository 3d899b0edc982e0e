"""The panel's bump-method choice, applied to a scene (raster) and its compiled data
(path tracer).

A scene's materials carry their own bump maps (:class:`luxel.textures.bump.BumpMap`):
height maps, derivative maps or tangent-space normal maps. The viewer lets the user
override how *height maps* are differentiated, for the raster preview and the path
tracer alike, or switch bumping off:

==============  =========================================================================
choice          effect
==============  =========================================================================
``scene``       every map as the scene has it
``surface``     height maps: exact derivatives of the reconstruction along the surface
``samples``     height maps: screen-space, extra texture samples one pixel away
``quad_fine``   height maps: screen-space, 2x2 quad differences per pixel row/column
``quad_coarse`` height maps: screen-space, one 2x2 quad difference
``none``        no bump at all (height, derivative and normal maps off)
==============  =========================================================================

Derivative and normal maps have no method to choose (``BumpMap`` refuses one), so a
method choice leaves them as they are. :func:`bump_choices` offers the method choices
only when the scene has a height map, and ``none`` only when it has any bump map.

The path tracer's side (:func:`apply_to_data`) edits the compiled ``bump_info`` /
``mat_bump`` rows in place of compiling the scene again (no BVH rebuild); a test
checks that it equals compiling :func:`apply_to_scene`'s scene.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from luxel.kernel.scene_data import SceneData
from luxel.scene.model import Scene
from luxel.textures.bump import BUMP_HEIGHT, BUMP_METHODS

__all__ = ["LABELS", "SCENE", "NONE", "bump_choices", "apply_to_scene", "apply_to_data",
           "describe"]  # fmt: skip

SCENE = "scene"
NONE = "none"
#: What the panel's combo shows for each choice.
LABELS = {
    SCENE: "as the scene says",
    "surface": "surface (exact)",
    "samples": "screen: samples",
    "quad_fine": "screen: quad fine",
    "quad_coarse": "screen: quad coarse",
    NONE: "none (off)",
}
# bump_info column of the method (luxel.textures.bump.build_bump_table's row layout).
_METHOD_COLUMN = 10
_SOURCE_COLUMN = 3


def _counts(scene: Scene) -> dict[int, int]:
    counts: dict[int, int] = {}
    for entry in scene.materials.values():
        if entry.bump is not None:
            counts[entry.bump.source] = counts.get(entry.bump.source, 0) + 1
    return counts


def bump_choices(scene: Scene) -> list[str]:
    """The choices that mean something for ``scene`` (``scene`` always first)."""
    counts = _counts(scene)
    choices = [SCENE]
    if counts.get(BUMP_HEIGHT, 0):
        choices += list(BUMP_METHODS)
    if counts:
        choices.append(NONE)
    return choices


def describe(scene: Scene) -> str:
    """One line for the panel: which maps the choice applies to."""
    counts = _counts(scene)
    if not counts:
        return "bump: the scene has no bump maps"
    names = ("height", "derivative", "normal")
    parts = [f"{counts[k]} {names[k]}" for k in sorted(counts)]
    return "bump maps: " + ", ".join(parts)


def _check(choice: str) -> None:
    if choice not in LABELS:
        raise ValueError(f"unknown bump choice {choice!r} (use {', '.join(LABELS)})")


def apply_to_scene(scene: Scene, choice: str) -> Scene:
    """``scene`` with its materials' bump maps set by ``choice`` (a new Scene; the
    original's materials are not changed)."""
    _check(choice)
    if choice == SCENE:
        return scene
    materials = {}
    for name, entry in scene.materials.items():
        bump = entry.bump
        if bump is not None:
            if choice == NONE:
                bump = None
            elif bump.source == BUMP_HEIGHT:
                bump = replace(bump, method=choice)
        materials[name] = replace(entry, bump=bump)
    return Scene(**{**scene.__dict__, "materials": materials})


def apply_to_data(data: SceneData, choice: str) -> SceneData:
    """``data`` (``compile_scene(scene)``) with ``choice`` applied to its bump rows;
    the arrays changed are copies."""
    _check(choice)
    if choice == SCENE:
        return data
    if choice == NONE:
        return data._replace(mat_bump=np.full_like(data.mat_bump, -1))
    info = data.bump_info.copy()
    height = info[:, _SOURCE_COLUMN] == BUMP_HEIGHT
    info[height, _METHOD_COLUMN] = BUMP_METHODS[choice]
    return data._replace(bump_info=info)
