"""Fuzzing the mesh readers: ``load_mesh`` loads or raises one LuxelError, within the
sandbox's memory and time limits, on hostile OBJ (+MTL), PLY and glTF / GLB files
(input classes: ``luxel_fuzz.meshes``)."""

from hypothesis import given
from luxel_fuzz import check, fuzz_settings
from luxel_fuzz.meshes import mesh_cases


@fuzz_settings(100)
@given(case=mesh_cases("obj"))
def test_obj(case):
    check(case)


@fuzz_settings(200)
@given(case=mesh_cases("ply"))
def test_ply(case):
    check(case)


@fuzz_settings(250)
@given(case=mesh_cases("gltf"))
def test_gltf_and_glb(case):
    check(case)
