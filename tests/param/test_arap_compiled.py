"""ARAP's compiled small-chart path (uvtool.param._arapc) against its numpy path.

The numpy ARAP is tested against analytic isometries and libigl elsewhere (test_methods.py,
test_igl_agreement.py); here the compiled one must give its maps and iteration counts on charts
of every kind the atlas hands it, decline (and so leave to the numpy path, errors included) what
it does not handle, and refuse malformed input instead of reading outside its buffers.
"""

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.errors import ProcessingError
from uvtool.param import arap as arap_mod
from uvtool.param.arap import arap
from uvtool.topology import boundary_edges

native = arap_mod.LOOPS.native
needs_native = pytest.mark.skipif(native is None, reason="the compiled ARAP was not built")


def _numpy(monkeypatch, *args, **kw):
    monkeypatch.setattr(arap_mod.LOOPS, "enabled", False)
    try:
        return arap(*args, **kw)
    finally:
        monkeypatch.setattr(arap_mod.LOOPS, "enabled", True)


def _charts():
    """Small charts as the atlas makes them: developable strips, curved caps, jittered fans,
    slivers, a chart with a zero-area face."""
    rng = np.random.default_rng(3)
    out = [synthetic.cylinder_patch(7, 3, angle=1.2), synthetic.cone_patch(6, 4), synthetic.cylinder_patch(12, 10)]
    V, F = synthetic.bumpy_disk(rings=3, seed=1)
    out.append((V, F))
    for k in range(6):
        n = int(rng.integers(4, 12))
        t = np.sort(rng.random(n)) * 2 * np.pi
        P = np.c_[np.cos(t), np.sin(t), 0.3 * rng.normal(size=n)] * rng.uniform(0.01, 100)
        V = np.r_[[[0.0, 0.0, rng.normal()]], P]
        F = np.array([[0, 1 + i, 1 + (i + 1) % n] for i in range(n - (k % 2))])  # open fans on odd k
        out.append((V, F))
    V, F = synthetic.cylinder_patch(5, 3)
    V = V.copy()
    V[:, 0] *= 1e-3  # slivers
    out.append((V, F))
    V, F = synthetic.bumpy_disk(rings=2, seed=2)
    a, b = boundary_edges(F)[0]  # a zero-area face on a boundary edge, its apex on a corner: singular
    V = np.r_[V, [V[a]]]
    F = np.r_[F, [[b, a, len(V) - 1]]]
    out.append((V, F))
    return out


@needs_native
@pytest.mark.parametrize("k", range(len(_charts())))
def test_compiled_arap_gives_the_numpy_map(monkeypatch, k):
    V, F = _charts()[k]
    V = np.asarray(V, dtype=np.float64)
    info_c, info_n = {}, {}
    try:
        want = _numpy(monkeypatch, V, F, iterations=10, info=info_n)
    except (ProcessingError, ValueError, np.linalg.LinAlgError) as e:  # the compiled path declines it too
        assert arap_mod._compiled(V, F, 10, 1e-6, None) is None, e
        return
    assert arap_mod._compiled(V, F, 10, 1e-6, None) is not None
    got = arap(V, F, iterations=10, info=info_c)
    scale = np.ptp(V, axis=0).max()
    np.testing.assert_allclose(got, want, atol=1e-9 * scale, rtol=0)
    assert info_c["iterations"] == info_n["iterations"]
    np.testing.assert_allclose(info_c["energy"], info_n["energy"], rtol=1e-7, atol=1e-12 * scale ** 2)
    # from a given start (the atlas passes a parent chart's map)
    start = want + np.random.default_rng(k).normal(scale=1e-3 * scale, size=want.shape)
    np.testing.assert_allclose(arap(V, F, iterations=5, init=start), _numpy(monkeypatch, V, F, iterations=5,
                                                                           init=start), atol=1e-9 * scale, rtol=0)


@needs_native
def test_compiled_arap_unrolls_a_developable_strip_isometrically():
    """Independent of the numpy path: a cylinder strip unrolls with every edge length kept."""
    V, F = synthetic.cylinder_patch(9, 4, angle=2.0)
    info = {}
    UV = arap(V, F, iterations=50, info=info)
    E = np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]
    l3 = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    l2 = np.linalg.norm(UV[E[:, 0]] - UV[E[:, 1]], axis=1)
    # a cylinder's chords are shorter than its arcs: the flat strip of the triangulated one is exact
    np.testing.assert_allclose(l2, l3, rtol=1e-9)
    assert info["energy"][-1] <= 1e-12 * 2.0 * 1.0


@needs_native
def test_compiled_arap_declines_what_it_does_not_handle(monkeypatch):
    # no boundary (a closed mesh), two boundary loops (an annulus), a pinch vertex: the numpy path
    # decides, so the result (or the error) is the numpy one
    V, F = synthetic.torus(8, 5)
    assert arap_mod._compiled(V, F, 10, 1e-6, None) is None
    th = np.linspace(0, 2 * np.pi, 9)[:-1]
    V = np.r_[np.c_[np.cos(th), np.sin(th), 0 * th], np.c_[2 * np.cos(th), 2 * np.sin(th), 0.1 + 0 * th]]
    F = np.array([f for i in range(8) for f in ([i, 8 + i, 8 + (i + 1) % 8], [i, 8 + (i + 1) % 8, (i + 1) % 8])])
    assert arap_mod._compiled(V, F, 10, 1e-6, None) is None
    np.testing.assert_array_equal(arap(V, F, iterations=10), _numpy(monkeypatch, V, F, iterations=10))
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 4]])  # two triangles sharing vertex 0 only
    assert arap_mod._compiled(V, F, 10, 1e-6, None) is None
    with pytest.raises(ValueError, match="pinch"):
        arap(V, F)
    # a collinear chart: no positive definite system; the numpy path raises as before
    V = np.c_[np.arange(4.0), np.zeros(4), np.zeros(4)]
    F = np.array([[0, 1, 2], [0, 2, 3]])
    assert arap_mod._compiled(V, F, 10, 1e-6, None) is None


@needs_native
def test_compiled_arap_refuses_malformed_input():
    V = np.zeros((4, 3))
    with pytest.raises(ValueError):
        native.arap_small(V, np.array([[0, 1, 7]], dtype=np.int64), 10, 1e-6, None)
    with pytest.raises(ValueError):
        native.arap_small(V, np.array([[0, -1, 2]], dtype=np.int64), 10, 1e-6, None)
    with pytest.raises(ValueError):
        native.arap_small(V[:, :2].copy(), np.array([[0, 1, 2]], dtype=np.int64), 10, 1e-6, None)
    with pytest.raises(ValueError):
        native.arap_small(V, np.array([[0, 1, 2]], dtype=np.int64), 10, 1e-6, np.zeros((3, 2)))
    # larger than the dense path takes: declined
    V, F = synthetic.cylinder_patch(20, 10)
    assert native.arap_small(np.ascontiguousarray(V), F, 10, 1e-6, None) is None
