"""Chart checks and flattenings (`uvtool.atlas.charts`)."""

import numpy as np
from conftest import grid, icosphere

from uvtool.atlas.charts import disk_faces, flatten_chart, local_mesh, triangle_chart
from uvtool.atlas.pipeline import segment
from uvtool.geometry.measures import signed_doublearea_2d
from uvtool.param import get_method
from uvtool.synthetic import cylinder_patch, tube


def test_disk_faces_accepts_disks_and_rejects_others():
    V, F = grid(6, 5)
    assert disk_faces(F) is not None
    _, Ft = tube()
    assert disk_faces(Ft) is None  # two boundary loops
    _, Fs = icosphere(1)
    assert disk_faces(Fs) is None  # closed
    # two squares touching at one corner vertex: boundary pinched
    Vg, Fg = grid(3, 3)
    F2 = np.concatenate([Fg, Fg + 9])
    F2[F2 == 9] = 8
    verts, Fl = local_mesh(F2)
    assert disk_faces(Fl) is None


def test_disk_faces_repairs_winding():
    V, F = grid(5, 5)
    F = F.copy()
    F[[2, 7]] = F[[2, 7]][:, [0, 2, 1]]
    Fd = disk_faces(F, V)
    assert Fd is not None
    lo = np.flatnonzero(np.any(Fd != F, axis=1))
    assert lo.tolist() == [2, 7]


def test_triangle_chart_is_isometric():
    V = np.array([[0.1, 0.2, 0.3], [1.0, -0.5, 2.0], [0.3, 1.5, -1.0]])
    F = np.array([[0, 1, 2]])
    UV = triangle_chart(V, F)
    for i, j in [(0, 1), (1, 2), (2, 0)]:
        assert np.isclose(np.linalg.norm(UV[i] - UV[j]), np.linalg.norm(V[i] - V[j]))
    assert signed_doublearea_2d(UV, F)[0] > 0


def test_flatten_chart_reports_stretch_failure_and_keeps_map():
    V, F = icosphere(3)
    keep = V[F].mean(axis=1)[:, 2] > -0.3  # a cap bigger than a hemisphere
    verts, Fl = local_mesh(F[keep])
    Fd = disk_faces(Fl, V[verts])
    assert Fd is not None
    arap = get_method("arap").load()
    UV, status, stretch = flatten_chart(V[verts], Fd, lambda v, f: arap(v, f, iterations=10), max_stretch=1.01)
    assert status in ("stretch", "overlap")
    assert stretch > 1.01


def test_developable_tube_unrolls_isometrically():
    V, F = tube(nu=48, nv=12)
    seg = segment(V, F, method="arap")
    assert 1 <= len(seg.charts) <= 4
    for c in seg.charts:
        assert c.stretch < 1.0 + 1e-3
        Vl = V[seg.pieces.vertex[c.verts]]
        # edge lengths preserved
        for k in range(3):
            a, b = c.F[:, k], c.F[:, (k + 1) % 3]
            l3 = np.linalg.norm(Vl[a] - Vl[b], axis=1)
            l2 = np.linalg.norm(c.UV[a] - c.UV[b], axis=1)
            assert np.allclose(l2, l3, rtol=2e-3)


def test_local_mesh_lookup_table_matches_the_sort():
    _, F = icosphere(3)
    rng = np.random.default_rng(0)
    for keep in (rng.random(len(F)) < 0.9, rng.random(len(F)) < 0.02):
        a = local_mesh(F[keep])
        b = local_mesh(F[keep], int(F.max()) + 1)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and b[1].dtype == np.int64


def test_disk_faces_fast_and_general_paths_agree():
    V, F = cylinder_patch()
    Fd = disk_faces(F, V)  # consistently wound: the sort-free path
    assert Fd is not None and np.array_equal(Fd, F)
    G = F.copy()
    G[0] = G[0][[0, 2, 1]]  # one face wound the other way: the general path repairs it
    assert np.array_equal(disk_faces(G, V), F)
    # not disks: closed, annulus, each small (general path) and large (sort-free path when wound alike)
    bad = []
    for _, Fx in (icosphere(1), icosphere(3), tube(), tube(nu=48, nv=12)):
        Fy = Fx.copy()
        Fy[3] = Fy[3][[0, 2, 1]]
        bad += [Fx, Fy]
    assert max(len(Fx) for Fx in bad) >= 256 > min(len(Fx) for Fx in bad)
    for Fx in bad:
        assert disk_faces(Fx) is None


def test_boundary_loop_walk_equals_connected_components(monkeypatch):
    """`_one_simple_loop` walks small boundaries: the same answer as the sparse graph's
    connected components on random sets of loops (shuffled, either direction, a vertex of
    degree 3), and the walk and the graph agree on the same input."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    from uvtool.atlas import charts

    def by_graph(B, k):
        deg = np.bincount(B.ravel(), minlength=k)
        if np.any(deg[deg > 0] != 2):
            return False
        _, lab = connected_components(sp.coo_matrix((np.ones(len(B)), (B[:, 0], B[:, 1])), shape=(k, k)),
                                      directed=False)
        return len(np.unique(lab[deg > 0])) == 1

    rng = np.random.default_rng(1)
    seen = set()
    for _ in range(600):
        k = int(rng.integers(3, 40))
        perm, pos, loops = rng.permutation(k), 0, []
        for _ in range(int(rng.integers(1, 4))):
            n = int(rng.integers(3, 8))
            if pos + n > k:
                break
            v = perm[pos:pos + n]
            pos += n
            loops.append(np.c_[v, np.roll(v, -1)])
        if not loops:
            continue
        B = np.concatenate(loops)[rng.permutation(sum(map(len, loops)))]
        flip = rng.random(len(B)) < 0.5
        B[flip] = B[flip][:, ::-1]
        if rng.random() < 0.1:
            B = np.r_[B, B[:1, ::-1]]
        want = by_graph(B, k)
        assert charts._one_simple_loop(B, k) == want
        monkeypatch.setattr(charts, "WALK_MAX", 0)  # the sparse path of the same function
        assert charts._one_simple_loop(B, k) == want
        monkeypatch.undo()
        seen.add(want)
    assert seen == {True, False}
