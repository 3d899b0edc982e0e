"""The native TOML scene format: the default scene, transforms, and bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import luxel
from luxel.errors import LuxelError
from luxel.scene.compile import compile_scene
from luxel.shapes import rectangle
from luxel.util import transform as tf

MINIMAL = """
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
[materials.m]
type = "diffuse"
[[shapes]]
type = "sphere"
material = "m"
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_default_scene_contents():
    scene = luxel.load()
    names = [s.name for s in scene.shapes]
    assert names == [
        "floor",
        "ceiling",
        "back_wall",
        "right_wall",
        "left_wall",
        "short_box",
        "tall_box",
        "light",
    ]
    assert scene.triangle_count() == 5 * 2 + 2 * 12 + 2
    assert [s.name for s in scene.shapes if s.is_emitter] == ["light"]
    light = scene.shapes[-1].mesh
    # The light quad of the pbrt file: 0.47 x 0.38 at y = 1.98, facing down.
    assert light.surface_area() == pytest.approx(0.47 * 0.38, rel=1e-5)
    np.testing.assert_allclose(light.positions[:, 1], 1.98, atol=1e-6)
    t = light.triangles()[0]
    n = np.cross(t[1] - t[0], t[2] - t[0])
    assert n[1] < 0.0
    # Walls span [-1, 1] with the floor at y = 0 facing up.
    floor = scene.shapes[0].mesh
    np.testing.assert_allclose(floor.positions.min(axis=0), [-1, 0, -1], atol=1e-6)
    np.testing.assert_allclose(floor.positions.max(axis=0), [1, 0, 1], atol=1e-6)
    data = compile_scene(scene)
    assert data.light_type.shape == (1,)


def test_minimal_scene_and_dict_api(tmp_path):
    scene = luxel.load(write(tmp_path, MINIMAL))
    assert len(scene.shapes) == 1 and scene.shapes[0].is_sphere
    same = luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0]},
            "materials": {"m": {"type": "diffuse"}},
            "shapes": [{"type": "sphere", "material": "m"}],
        }
    )
    assert same.shapes[0].sphere_radius == scene.shapes[0].sphere_radius


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("[camera\n", "malformed TOML"),
        # tomllib's int() refuses over 4300 digits (found by the fuzz suite).
        (MINIMAL + "seed = " + "9" * 5000 + "\n", "a number in the file is too long"),
        (MINIMAL + "colour = 1\n", "unknown key 'colour'"),
        (MINIMAL.replace('type = "sphere"', 'type = "torus"'), "unknown shape type"),
        (MINIMAL + '[integrator]\ntype = "photon"\n', "unknown integrator 'photon'"),
        (
            MINIMAL + '[integrator]\ntype = "path"\nmax_dpth = 3\n',
            "unknown key 'max_dpth'",
        ),
        (MINIMAL + "[film]\nresolution = [0, 64]\n", "film.resolution"),
        (MINIMAL + "[sampler]\nspp = 0\n", "spp must be positive"),
        (
            MINIMAL.replace('material = "m"', 'material = "gold"'),
            "unknown material 'gold'",
        ),
        (
            MINIMAL + '[[shapes]]\ntype = "mesh"\nfile = "nowhere.obj"\nmaterial = "m"\n',
            "file not found",
        ),
        (
            MINIMAL.replace(
                "[materials.m]", "[materials.m]\nreflectance = [0.5, nan, 0.5]"
            ),
            "materials.m",
        ),
        (
            MINIMAL + '[[shapes]]\ntype = "sphere"\nradius = -1\nmaterial = "m"\n',
            "radius must be positive",
        ),
    ],
)
def test_bad_input_names_file_and_element(tmp_path, text, fragment):
    path = write(tmp_path, text)
    with pytest.raises(LuxelError) as info:
        compile_scene(luxel.load(path))
    message = str(info.value)
    assert fragment in message
    assert str(path) in message
    assert "\n" not in message


def test_zero_area_emitter_is_an_error(tmp_path):
    text = MINIMAL + (
        '[[shapes]]\nname = "lamp"\ntype = "rectangle"\nmaterial = "m"\n'
        "emission = [1, 1, 1]\ntransform = { scale = [1, 0, 1] }\n"
    )
    with pytest.raises(LuxelError, match="lamp|singular|zero"):
        compile_scene(luxel.load(write(tmp_path, text)))


def test_nan_vertex_in_mesh_is_an_error(tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    text = MINIMAL + '[[shapes]]\ntype = "mesh"\nfile = "bad.obj"\nmaterial = "m"\n'
    with pytest.raises(LuxelError) as info:
        compile_scene(luxel.load(write(tmp_path, text)))
    assert "bad.obj" in str(info.value) or "NaN" in str(info.value)


def test_unsupported_and_missing_files(tmp_path):
    with pytest.raises(LuxelError, match="unsupported scene format"):
        luxel.load(tmp_path / "scene.blend")
    with pytest.raises(LuxelError, match="file not found"):
        luxel.load(tmp_path / "absent.toml")


ops = st.one_of(
    st.builds(
        lambda v: ({"translate": list(v)}, tf.translate(v)),
        st.tuples(*[st.floats(-10, 10)] * 3),
    ),
    st.builds(lambda s: ({"scale": s}, tf.scale(s)), st.floats(0.1, 10)),
    st.builds(
        lambda a, g: ({"rotate": list(a), "angle": g}, tf.rotate(g, a)),
        st.tuples(*[st.floats(-1, 1)] * 3).filter(
            lambda a: math.sqrt(sum(x * x for x in a)) > 0.1
        ),
        st.floats(-360, 360),
    ),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(ops, min_size=1, max_size=4))
def test_transform_lists_compose_in_order(steps):
    spec = [s for s, _ in steps]
    expected = np.eye(4)
    for _, m in steps:
        expected = m @ expected
    scene = luxel.scene_from_dict(
        {
            "materials": {"m": {"type": "diffuse"}},
            "shapes": [{"type": "rectangle", "material": "m", "transform": spec}],
        }
    )
    corners = tf.transform_points(expected, rectangle().positions)
    np.testing.assert_allclose(scene.shapes[0].mesh.positions, corners, atol=1e-9)


junk = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-3, 3)
    | st.floats(allow_nan=True)
    | st.text(max_size=5),
    lambda children: (
        st.lists(children, max_size=3)
        | st.dictionaries(
            st.sampled_from(
                [
                    "type",
                    "material",
                    "radius",
                    "file",
                    "x",
                    "transform",
                    "emission",
                    "eye",
                    "fov",
                ]
            ),
            children,
            max_size=4,
        )
    ),
    max_leaves=8,
)


@settings(max_examples=150, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(
            [
                "camera",
                "film",
                "sampler",
                "integrator",
                "materials",
                "shapes",
                "lights",
                "other",
            ]
        ),
        junk,
        max_size=4,
    )
)
def test_arbitrary_input_gives_a_scene_or_a_luxel_error(data):
    """The parser never fails with anything but a LuxelError, whatever it is fed."""
    try:
        scene = luxel.scene_from_dict(data, source="fuzz.toml")
    except LuxelError as err:
        assert "\n" not in str(err)
    else:
        assert isinstance(scene, luxel.Scene)


def test_spot_and_directional_lights_in_the_native_format():
    from luxel.lights import DirectionalLight, SpotLight

    scene = luxel.scene_from_dict(
        {
            "materials": {"m": {"type": "diffuse"}},
            "shapes": [{"type": "sphere", "material": "m"}],
            "lights": [
                {
                    "type": "spot",
                    "position": [0, 3, 0],
                    "direction": [0, -1, 0],
                    "cone_angle": 40,
                    "falloff_start": 20,
                    "intensity": 5,
                },
                {"type": "directional", "direction": [0, -2, 0], "irradiance": [1, 2, 3]},
            ],
        }
    )
    spot, sun = scene.lights
    assert isinstance(spot, SpotLight) and spot.cone_angle == 40.0
    assert isinstance(sun, DirectionalLight) and sun.direction == (0.0, -1.0, 0.0)
    with pytest.raises(LuxelError, match="unknown key 'angle'"):
        luxel.scene_from_dict(
            {
                "lights": [
                    {
                        "type": "spot",
                        "position": [0, 1, 0],
                        "direction": [0, -1, 0],
                        "angle": 3,
                    }
                ],
            }
        )


def test_lights_are_built_from_the_registry_by_name():
    # Every registered light but the area light (an emitting shape) may be written in
    # [[lights]]; its keys are its class's fields, checked by name.
    from luxel.lights import LIGHTS

    with pytest.raises(
        LuxelError, match=r"unknown light type 'area'; valid types: "
    ) as e:
        luxel.scene_from_dict({"lights": [{"type": "area"}]})
    listed = str(e.value).split("valid types: ")[1].split(", ")
    assert set(listed) == {p.name for p in LIGHTS} - {"area"}
    with pytest.raises(LuxelError, match="light type 'point' needs 'position'"):
        luxel.scene_from_dict({"lights": [{"type": "point"}]})
    with pytest.raises(LuxelError, match=r"lights\[0\], point light.intensity: must be"):
        luxel.scene_from_dict(
            {
                "lights": [
                    {"type": "point", "position": [0, 1, 0], "intensity": [1, -1, 0]}
                ]
            }
        )
