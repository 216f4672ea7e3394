"""Ray casting: Embree and the numpy BVH against each other and against a brute-force loop."""

import numpy as np
import pytest

from uvtool.rays.bvh import NumpyBVH, ray_triangle
from uvtool.rays.cast import RayCaster
from uvtool.rays.registry import available
from conftest import icosphere


def brute_force(V, F, o, d, tmax):
    """Every ray against every triangle."""
    face = np.full(len(o), -1)
    best = np.full(len(o), np.inf)
    for f in range(len(F)):
        A, B, C = (np.repeat(V[F[f, k]][None], len(o), axis=0) for k in range(3))
        t, _ = ray_triangle(o, d, A, B, C, tmax)
        better = t < best
        face[better], best[better] = f, t[better]
    return face, best


def rays(k, seed=0):
    rng = np.random.default_rng(seed)
    o = rng.normal(size=(k, 3)) * 0.6
    d = rng.normal(size=(k, 3))
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def test_numpy_bvh_equals_brute_force():
    V, F = icosphere(1)
    o, d = rays(500)
    tmax = np.full(len(o), 0.8)
    face, t = NumpyBVH(V, F).first_hits(o, d, tmax)
    bf, bt = brute_force(V, F, o, d, tmax)
    assert (face >= 0).sum() > 100 and (face < 0).sum() > 10
    assert np.array_equal(face, bf)
    assert np.allclose(t[face >= 0], bt[bf >= 0])


@pytest.mark.skipif(not available("embree"), reason="embreex is not installed")
def test_embree_and_numpy_agree():
    V, F = icosphere(3)
    o, d = rays(3000, 1)
    a = RayCaster(V, F, "embree").first_hits(o, d, 1.5)
    b = RayCaster(V, F, "numpy").first_hits(o, d, 1.5)
    assert np.mean(a[0] == b[0]) > 0.999  # ties on shared edges may go either way
    same = (a[0] == b[0]) & (a[0] >= 0)
    assert np.abs(a[1][same] - b[1][same]).max() < 1e-9  # both refined in float64
    assert np.abs(a[2][same] - b[2][same]).max() < 1e-9


def test_nearest_both_ways_finds_the_closer_side():
    # two parallel planes z = -0.1 and z = 0.3; a point at z = 0 along +z finds the lower one
    V = np.array([[-1, -1, -0.1], [1, -1, -0.1], [0, 1, -0.1], [-1, -1, 0.3], [1, -1, 0.3], [0, 1, 0.3]], float)
    F = np.array([[0, 1, 2], [3, 4, 5]])
    rc = RayCaster(V, F, "numpy")
    p = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.25], [0.0, 0.0, -0.1]])
    n = np.tile([0.0, 0.0, 2.0], (3, 1))  # any length
    face, offset, _ = rc.nearest_both_ways(p, n, 0.5)
    assert face.tolist() == [0, 1, 0]
    assert np.allclose(offset, [-0.1, 0.05, 0.0])
    face, _, _ = rc.nearest_both_ways(p, n, 0.05)
    assert face.tolist() == [-1, 1, 0]
