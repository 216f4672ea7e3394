"""Atlas pre-processing (`uvtool.atlas.preprocess`): welding, manifold pieces, pinch vertices, orientation."""

import numpy as np
from conftest import icosphere

from uvtool.atlas.charts import disk_faces, local_mesh
from uvtool.atlas.preprocess import manifold_pieces, weld_coincident
from uvtool.synthetic import moebius
from uvtool.topology import describe


def test_weld_keeps_lowest_index_and_merges_signed_zero():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.0, -0.0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)
    assert weld_coincident(V).tolist() == [0, 1, 0, 1, 4]


def test_soup_welds_into_one_manifold_piece():
    V, F = icosphere(2)
    soup_V = V[F].reshape(-1, 3)  # every corner its own vertex, as STL stores it
    soup_F = np.arange(len(soup_V)).reshape(-1, 3)
    w = weld_coincident(soup_V)
    P = manifold_pieces(soup_V, w[soup_F])
    assert P.labels.max() == 0 and P.nonmanifold_edges == 0
    assert describe(P.F)["euler_characteristic"] == 2


def test_pinch_vertex_is_split_and_pieces_separate():
    # two triangles touching at vertex 0 only (a bow tie)
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    P = manifold_pieces(V, F)
    assert P.split_vertices == 1
    assert P.labels.tolist() == [0, 1]
    assert len(set(P.F[0]) & set(P.F[1])) == 0
    assert np.array_equal(V[P.vertex[P.F]], V[F])  # every corner keeps its position


def test_nonmanifold_edge_is_cut():
    # three triangles on edge (0, 1)
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]], dtype=float)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    P = manifold_pieces(V, F)
    assert P.nonmanifold_edges == 1
    assert len(np.unique(P.labels)) == 3
    assert len(P.glued) == 0


def test_inconsistent_winding_is_reoriented_minority_only():
    V, F = icosphere(2)
    F = F.copy()
    bad = np.array([3, 17, 40])
    F[bad] = F[bad][:, [0, 2, 1]]
    P = manifold_pieces(V, F)
    assert np.flatnonzero(P.reoriented).tolist() == bad.tolist()


def test_moebius_is_one_nonorientable_piece():
    V, F = moebius()
    P = manifold_pieces(V, F)
    assert P.labels.max() == 0
    verts, Fl = local_mesh(P.F)
    assert disk_faces(Fl) is None  # chi = 0


def test_first_index_matches_unique():
    from uvtool.atlas.preprocess import first_index

    rng = np.random.default_rng(0)
    x = rng.permutation(np.repeat(np.arange(50), rng.integers(1, 5, 50)))
    assert np.array_equal(first_index(x), np.unique(x, return_index=True)[1])
