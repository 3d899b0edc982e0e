"""The readers the fuzz suite drives, by name: one strategy of cases each.

The tests draw from these, and ``benchmarks/fuzz.py`` runs them for a given time.
"""

from __future__ import annotations

from hypothesis import strategies as st

from luxel_fuzz.checkpoints import checkpoint_cases
from luxel_fuzz.images import image_cases
from luxel_fuzz.meshes import mesh_cases
from luxel_fuzz.sandbox import Case
from luxel_fuzz.scenes import mitsuba_cases, pbrt_cases, toml_cases

__all__ = ["TARGETS"]

#: name -> (what it reads, strategy of cases)
TARGETS: dict[str, tuple[str, st.SearchStrategy[Case]]] = {
    "obj": ("load_mesh: OBJ + MTL", mesh_cases("obj")),
    "ply": ("load_mesh: PLY", mesh_cases("ply")),
    "gltf": ("load_mesh: glTF / GLB", mesh_cases("gltf")),
    "png": ("read_image: PNG", image_cases(("png",))),
    "hdr": ("read_image: Radiance HDR", image_cases(("hdr",))),
    "exr": ("read_image: OpenEXR", image_cases(("exr",))),
    "pillow": ("read_image: JPEG / TGA / BMP", image_cases(("jpg", "tga", "bmp"))),
    "decode": ("decode_image: PNG / JPEG bytes", image_cases(("png", "jpg"), "decode")),
    "checkpoint": ("load_checkpoint: .npz", checkpoint_cases()),
    "toml": ("luxel.load: TOML", toml_cases()),
    "pbrt": ("luxel.load: pbrt-v4", pbrt_cases()),
    "mitsuba": ("luxel.load: Mitsuba 3 XML", mitsuba_cases()),
}
