"""Embree as the kernels' ray-query backend: the same hits as luxel's own BVH, spheres
beside it, handles that never leave their process, and the fallback where it is absent.

luxel's BVH is tested against brute force on every kind of ray in ``test_traverse.py``;
here Embree is tested against that BVH. On rays in general position the two agree
exactly (Embree's triangle is re-tested in float64, so ``t`` is luxel's to the bit); on
rays aimed exactly at edges and vertices, and at zero-area triangles, float32 and float64
tests may decide differently, and those are the only places they may.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from luxel_soups import (
    AT_EDGE,
    AT_INTERIOR,
    AT_VERTEX,
    IN_PLANE,
    IN_SPHERE,
    RANDOM,
    rays,
    soup,
)

from luxel.accel import embree
from luxel.accel.geometry import attach, backend, build_geometry
from luxel.accel.traverse import trace_any, trace_closest
from luxel.errors import LuxelError

pytestmark = pytest.mark.skipif(
    not embree.available(), reason=f"Embree not loaded: {embree.unavailable_reason()}"
)
GENERAL = (RANDOM, AT_INTERIOR, IN_SPHERE)
#: Embree's distances are float32 (soups span about 4 units; t up to about 10).
T_RTOL, T_ATOL = 1e-5, 1e-6


def both(rng, n_tri, n_sph, **kw):
    """The same soup traced by luxel's BVH and by Embree."""
    bvh = soup(rng, n_tri, n_sph, accel="bvh", **kw)
    return bvh, attach(bvh, "embree")


def closest_and_any(geom, o, d):
    tmax = np.full(o.shape[0], np.inf)
    t, prim = trace_closest(geom, o, d, tmax)
    return t, prim, trace_any(geom, o, d, tmax)


def test_wheel_loads_where_installed():
    """Where the embreex wheel is installed (a core dependency on x86-64 Linux, Windows
    and macOS) Embree must load: a silent fallback would hide a 3x slowdown."""
    if importlib.util.find_spec("embreex") is None:  # pragma: no cover
        pytest.skip("embreex is not installed on this platform")
    assert embree.available(), embree.unavailable_reason()
    assert embree.version().startswith("4.")


def test_choose():
    assert embree.choose("bvh") == "bvh"
    assert embree.choose("auto") == "embree"
    assert embree.choose(" Embree ") == "embree"
    with pytest.raises(LuxelError, match="unknown acceleration backend 'kd'"):
        embree.choose("kd")


def test_choose_without_embree(monkeypatch):
    monkeypatch.setattr(embree, "_EMBREE", None)
    monkeypatch.setattr(embree, "_REASON", "no libembree4 found")
    assert embree.choose("auto") == "bvh"
    with pytest.raises(LuxelError, match="Embree cannot be used: no libembree4 found"):
        embree.choose("embree")


def test_environment_chooses(monkeypatch):
    rng = np.random.default_rng(3)
    monkeypatch.setenv("LUXEL_ACCEL", "bvh")
    assert backend(soup(rng, 20, 0, accel=None)) == "bvh"
    monkeypatch.setenv("LUXEL_ACCEL", "embree")
    assert backend(soup(rng, 20, 0, accel=None)) == "embree"


@settings(max_examples=int(os.environ.get("LUXEL_EXAMPLES", 25)), deadline=None,
          derandomize=os.environ.get("LUXEL_RANDOMIZE") is None)  # fmt: skip
@given(
    n_tri=st.integers(0, 150),
    n_sph=st.integers(0, 6),
    seed=st.integers(0, 2**32 - 1),
)
def test_same_hits_as_bvh_in_general_position(n_tri, n_sph, seed):
    rng = np.random.default_rng(seed)
    bvh, emb = both(rng, n_tri, n_sph, degenerate=False)
    assert backend(emb) == ("embree" if n_tri else "bvh")
    o, d = rays(bvh, rng, 600, kinds=GENERAL)
    t_ref, p_ref, a_ref = closest_and_any(bvh, o, d)
    t, p, a = closest_and_any(emb, o, d)
    # Hit or miss alike, but for rays within float32 rounding of a triangle's edge (a
    # ray aimed at a random point of a triangle is now and then).
    flip = (p >= 0) != (p_ref >= 0)
    assert flip.mean() < 0.01
    assert _explained(bvh, p_ref[flip], p[flip], o[flip], d[flip], 0)
    both_hit = (p >= 0) & (p_ref >= 0)
    # The same distance to float32 rounding (Embree's arithmetic), which grows as the
    # ray grazes the triangle ...
    tri = both_hit & (p_ref < n_tri) & (p < n_tri)
    error = np.zeros_like(t)
    error[tri] = np.abs(t[tri] - t_ref[tri])
    bound = np.zeros_like(t)
    bound[tri] = _float32_tolerance(bvh, p_ref[tri], o[tri], d[tri], t_ref[tri])
    # ... but for a ray one test takes past an edge the other does not (it then meets
    # another triangle first, or behind).
    apart = tri & (error > bound)
    assert (p[apart] != p_ref[apart]).all()
    assert _explained(bvh, p_ref[apart], p[apart], o[apart], d[apart], 0)
    # ... where another primitive may be hit only at the same distance (overlapping
    # triangles of the plane y = 0, which soup() makes). Spheres are luxel's own: hit
    # bit for bit as by the BVH.
    sph = both_hit & (p_ref >= n_tri)
    assert np.array_equal(p[sph], p_ref[sph]) and np.array_equal(t[sph], t_ref[sph])
    shadow_flip = a != a_ref
    assert shadow_flip.mean() < 0.01
    assert _explained(bvh, p_ref[shadow_flip], p[shadow_flip], o[shadow_flip],
                      d[shadow_flip], 0)  # fmt: skip


def test_awkward_rays_differ_only_at_edges_and_slivers():
    """The full mix of ``test_traverse``: a handful of disagreements, every one on a ray
    aimed at an edge or a vertex (or lying in a triangle's plane), or at a triangle of
    zero area."""
    rng = np.random.default_rng(2024)
    bvh, emb = both(rng, 3000, 40)
    n_degenerate = 3000 // 4  # soup(): the first quarter is collinear
    awkward = (AT_VERTEX, AT_EDGE, IN_PLANE)
    o, d = rays(bvh, rng, 30000, kinds=awkward)
    t_ref, p_ref, a_ref = closest_and_any(bvh, o, d)
    t, p, a = closest_and_any(emb, o, d)
    differ = (p != p_ref) & ~np.isclose(t, t_ref, rtol=T_RTOL, atol=T_ATOL)
    # (Each kind aims exactly at a boundary; a real fault would miss far more.)
    assert differ.mean() < 0.02 and (a != a_ref).mean() < 0.02
    # Where the answers differ, the nearer hit of the two is on a zero-area triangle,
    # or within float32 rounding of an edge.
    assert _explained(bvh, p_ref[differ], p[differ], o[differ], d[differ], n_degenerate)
    # Rays in general position through the same soup differ only where luxel's BVH hit
    # a zero-area triangle (aimed at its interior, which is a segment).
    o, d = rays(bvh, rng, 30000, kinds=GENERAL)
    t_ref, p_ref, a_ref = closest_and_any(bvh, o, d)
    t, p, a = closest_and_any(emb, o, d)
    differ = (p != p_ref) & ~np.isclose(t, t_ref, rtol=T_RTOL, atol=T_ATOL)
    assert differ.mean() < 0.005
    assert _explained(bvh, p_ref[differ], p[differ], o[differ], d[differ], n_degenerate)


def _float32_tolerance(geom, k, o, d, t):
    """How far a float32 ray-triangle test may put ``t``: a few float32 epsilons of the
    magnitudes the test computes with, divided by the cosine between the ray and
    triangle ``k``'s normal.

    Those magnitudes are the coordinates of the origin and of the triangle, not only
    the distance: Embree rounds the origin to float32 and subtracts it from the
    vertices, so a ray that starts far from the world's origin and meets a triangle
    close by, at a grazing angle, carries the rounding of ``|o|`` into ``t`` (hypothesis
    found such rays when the bound scaled with ``t`` alone)."""
    p0 = geom.tri_p0[k].astype(float)
    n = np.cross(geom.tri_e1[k].astype(float), geom.tri_e2[k].astype(float))
    length = np.linalg.norm(d, axis=1)
    cos = np.abs(np.einsum("ij,ij->i", n, d)) / (np.linalg.norm(n, axis=1) * length)
    scale = t * length + np.abs(o).max(axis=1) + np.abs(p0).max(axis=1)
    return 64 * 2.0**-24 * scale / (length * np.maximum(cos, 1e-9)) + T_ATOL


def _explained(geom, k_bvh, k_embree, o, d, n_degenerate) -> bool:
    """Whether, for every ray ``i``, the BVH's hit ``k_bvh[i]`` or Embree's
    ``k_embree[i]`` is one of the first ``n_degenerate`` triangles (zero area: float32
    puts its plane anywhere near), or one of them lies within float32 rounding of an
    edge of its triangle (what one test counts as in, the other as out)."""
    sliver = (k_bvh < n_degenerate) | ((k_embree >= 0) & (k_embree < n_degenerate))
    near_edge = np.zeros(k_bvh.shape, bool)
    for k in (k_bvh, k_embree):
        hit = (k >= 0) & (k < geom.tri_p0.shape[0])
        b = _barycentrics(geom, k[hit], o[hit], d[hit])
        near_edge[hit] |= np.abs(b).min(axis=1) < 1e-5
    return bool((sliver | near_edge).all())


def _barycentrics(geom, k, o, d):
    """(n, 3) barycentrics of each ray's hit with triangle ``k``."""
    p0 = geom.tri_p0[k].astype(float)
    e1 = geom.tri_e1[k].astype(float)
    e2 = geom.tri_e2[k].astype(float)
    q = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, q)
    s = o - p0
    with np.errstate(divide="ignore", invalid="ignore"):  # zero-area: NaN, not near
        b1 = np.einsum("ij,ij->i", s, q) / det
        b2 = np.einsum("ij,ij->i", d, np.cross(s, e1)) / det
        return np.stack([1.0 - b1 - b2, b1, b2], axis=1)


def test_spheres_and_triangles_together():
    """Spheres are walked in their own BVH beside Embree's triangles: a sphere in front
    of a triangle, and a triangle in front of a sphere, both win."""
    pos = np.array([[[-1, -1, 0], [1, -1, 0], [0, 1, 0]]], float)
    for z_sphere, want in ((2.0, 1), (-2.0, 0)):
        g = build_geometry(
            pos, None, None, np.zeros(1, np.int32), np.array([[0.0, 0.0, z_sphere]]),
            np.array([0.5]), np.zeros(1, np.int32), accel="embree",
        )  # fmt: skip
        o = np.array([[0.0, 0.0, 5.0]])
        d = np.array([[0.0, 0.0, -1.0]])
        t, prim = trace_closest(g, o, d, np.full(1, np.inf))
        assert prim[0] == want
        assert t[0] == pytest.approx(5.0 - (z_sphere + 0.5) if want else 5.0)
        assert trace_any(g, o, d, np.full(1, np.inf))[0]
        # Short of both: nothing.
        assert not trace_any(g, o, d, np.full(1, 2.0))[0]


def test_handles_are_not_part_of_the_scene():
    """The handle is an address of this process: it changes nothing that is hashed."""
    from luxel.kernel.scene_data import content_fields, empty_scene_data
    from luxel.rendering.checkpoint import fingerprint

    rng = np.random.default_rng(5)
    bvh, emb = both(rng, 50, 2)
    assert int(bvh.accel[0]) == 0 and int(emb.accel[0]) != 0
    assert "accel" not in dict(content_fields(emb))
    fp = [fingerprint(empty_scene_data(geom=g)) for g in (bvh, emb)]
    assert fp[0] == fp[1]


def test_each_build_owns_its_scene():
    rng = np.random.default_rng(6)
    bvh = soup(rng, 30, 0, accel="bvh")
    a, b = attach(bvh, "embree"), attach(bvh, "embree")
    assert int(a.accel[0]) != int(b.accel[0])
    o, d = rays(bvh, rng, 200, kinds=GENERAL)
    ta, _, _ = closest_and_any(a, o, d)
    del a  # releases its Embree scene; b's is its own
    tb, _, _ = closest_and_any(b, o, d)
    assert np.array_equal(ta, tb)


def test_without_embree_kernels_still_link_and_trace(tmp_path):
    """In a process where Embree cannot load, the kernels (loaded from the cache the
    tests filled, where they were linked against Embree) link to the stub, the BVH
    traces, and asking for Embree is a one-line error."""
    code = (
        "import numpy as np\n"
        "from luxel.accel import embree\n"
        "from luxel.accel.geometry import build_geometry, backend\n"
        "from luxel.accel.traverse import trace_closest\n"
        "assert not embree.available()\n"
        "print(embree.unavailable_reason())\n"
        "pos = np.array([[[-1, -1, 0], [1, -1, 0], [0, 1, 0]]], float)\n"
        "g = build_geometry(pos, None, None, np.zeros(1, np.int32), np.zeros((0, 3)),\n"
        "                   np.zeros(0), np.zeros(0, np.int32))\n"
        "assert backend(g) == 'bvh'\n"
        "t, p = trace_closest(g, np.array([[0.0, 0.0, 1.0]]),\n"
        "                     np.array([[0.0, 0.0, -1.0]]), np.full(1, np.inf))\n"
        "assert p[0] == 0 and t[0] == 1.0\n"
        "try:\n"
        "    embree.choose('embree')\n"
        "except Exception as err:\n"
        "    print(err)\n"
    )
    env = {**os.environ, "LUXEL_EMBREE": str(tmp_path / "libembree4.so.4")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert "libembree4.so.4" in lines[0]
    assert lines[1].startswith("Embree cannot be used: ")
