"""Coarse-to-fine segmentation (`uvtool.atlas.coarse`): simplification, label transfer, smoothing, map interpolation."""

import numpy as np
from conftest import grid, icosphere

from uvtool.atlas.preprocess import manifold_pieces
from uvtool.atlas.segment import dual_graph
from uvtool.topology import connected_components, describe


def test_collapse_short_edges_removes_slivers_without_holes():
    from uvtool.atlas.coarse import collapse_short_edges

    V, F = icosphere(2)
    V = np.vstack([V, V[F[0, 0]] + 1e-14])  # a copy of a vertex, a hair away
    # two slivers on the hair-thin edge (v, copy), as edge collapse leaves them
    v = F[0, 0]
    F2 = np.vstack([F, [[v, len(V) - 1, F[0, 1]]], [[len(V) - 1, v, F[0, 2]]]])
    out = collapse_short_edges(V, F2)
    assert len(out) == len(F)  # the two slivers vanished, nothing else
    assert describe(out)["euler_characteristic"] == 2 and describe(out)["boundary_edges"] == 0


def test_transfer_labels_gives_connected_regions_matching_the_coarse_ones():
    import trimesh

    from uvtool.atlas.coarse import transfer_labels

    Vc, Fc = icosphere(2)
    Vf, Ff = trimesh.remesh.subdivide(Vc, Fc)
    Vf = Vf / np.linalg.norm(Vf, axis=1, keepdims=True)
    lab_c = (Vc[Fc].mean(axis=1)[:, 2] > 0.1).astype(np.int64) + 2 * (Vc[Fc].mean(axis=1)[:, 0] > 0.5)
    P = manifold_pieces(Vf, Ff)
    W = dual_graph(Vf[P.vertex], P.F, P.glued)
    lab = transfer_labels(Vf, Ff, Vc, Fc, lab_c, W)
    # subdivision splits each coarse face into 4 children (trimesh orders them face by face)
    parent = np.repeat(np.arange(len(Fc)), 4) if len(Ff) == 4 * len(Fc) else None
    assert parent is not None
    assert np.mean(lab == lab_c[parent]) > 0.97
    for L in np.unique(lab):
        assert connected_components(Ff[lab == L])[0] == 1


def test_smooth_labels_removes_spikes_and_notches_and_keeps_regions_connected():
    from uvtool.atlas.coarse import face_neighbours, smooth_labels

    V, F = grid(20, 20)
    P = manifold_pieces(V, F)
    W = dual_graph(V[P.vertex], P.F, P.glued)
    C = V[F].mean(axis=1)
    lab = (C[:, 0] > 10).astype(np.int64)  # two halves along the grid line x = 10
    rng = np.random.default_rng(1)
    noisy = lab.copy()
    nb = face_neighbours(W)
    # one-face spikes and notches along the cut: flip single faces next to the other side
    edge = np.flatnonzero(np.any((nb >= 0) & (lab[np.maximum(nb, 0)] != lab[:, None]), axis=1))
    flip = rng.choice(edge, size=12, replace=False)
    noisy[flip] = 1 - noisy[flip]

    def cut(L):
        return int(np.sum((nb >= 0) & (L[np.maximum(nb, 0)] != L[:, None]))) // 2

    out = smooth_labels(noisy, W)
    assert cut(out) < cut(noisy)
    # no face is left with at most one neighbour of its own label while two share another
    own = np.sum((nb >= 0) & (out[np.maximum(nb, 0)] == out[:, None]), axis=1)
    L = np.where(nb >= 0, out[np.maximum(nb, 0)], -1)
    two_other = ((L[:, 0] == L[:, 1]) & (L[:, 0] >= 0)) | ((L[:, 0] == L[:, 2]) & (L[:, 0] >= 0)) | \
                ((L[:, 1] == L[:, 2]) & (L[:, 1] >= 0))
    assert not np.any((own <= 1) & two_other)
    for k in np.unique(out):
        assert connected_components(F[out == k])[0] == 1
    assert np.array_equal(smooth_labels(lab, W), lab)  # a straight cut stays
    assert np.array_equal(smooth_labels(noisy, W), out)  # deterministic


def test_interpolate_map_reproduces_affine_maps_inside_and_beyond_the_chart():
    from uvtool.atlas.coarse import interpolate_map

    Vc, Fc = grid(6, 5)
    A = np.array([[0.8, -0.3], [0.2, 1.1]])
    UVc = Vc[:, :2] @ A.T + [0.5, -2.0]
    rng = np.random.default_rng(0)
    P = np.c_[rng.uniform(-0.5, 5.5, (200, 2)), rng.normal(0, 1e-3, 200)]  # some beyond the boundary
    UV = interpolate_map(Vc, Fc, UVc, P)
    assert np.allclose(UV, P[:, :2] @ A.T + [0.5, -2.0], atol=1e-9)


def test_face_locator_takes_the_face_a_point_lies_over():
    from uvtool.atlas.coarse import FaceLocator

    V, F = icosphere(2)
    rng = np.random.default_rng(3)
    f = rng.integers(len(F), size=300)
    w = rng.dirichlet([2, 2, 2], size=300)
    P = np.einsum("pc,pcj->pj", w, V[F[f]]) * 1.001
    face, bary = FaceLocator(V, F, 4).locate(P)
    assert np.array_equal(face, f)
    assert np.allclose(bary, w, atol=1e-3)
    # a filter can rule candidates out: then the next one it accepts is taken
    loc = FaceLocator(V, F, 4)
    face2, _ = loc.locate(P, accept=lambda p, t: t != f[p])
    assert not np.any(face2 == f)


def test_transferred_labels_have_no_one_face_spikes_or_notches():
    import trimesh

    from uvtool.atlas.coarse import face_neighbours, transfer_labels

    Vc, Fc = icosphere(2)
    Vf, Ff = trimesh.remesh.subdivide(*trimesh.remesh.subdivide(Vc, Fc))
    Vf = Vf / np.linalg.norm(Vf, axis=1, keepdims=True)
    Cc = Vc[Fc].mean(axis=1)
    lab_c = (Cc[:, 2] > 0.1).astype(np.int64) + 2 * (Cc[:, 0] + 0.3 * Cc[:, 1] > 0.2)
    P = manifold_pieces(Vf, Ff)
    W = dual_graph(Vf[P.vertex], P.F, P.glued)
    lab = transfer_labels(Vf, Ff, Vc * 0.98, Fc, lab_c, W)  # (a coarse copy inside the fine sphere)
    nb = face_neighbours(W)
    L = np.where(nb >= 0, lab[np.maximum(nb, 0)], -1)
    own = np.sum(L == lab[:, None], axis=1)
    two_other = ((L[:, 0] == L[:, 1]) & (L[:, 0] >= 0)) | ((L[:, 0] == L[:, 2]) & (L[:, 0] >= 0)) | \
                ((L[:, 1] == L[:, 2]) & (L[:, 1] >= 0))
    assert not np.any((own <= 1) & two_other)
    for k in np.unique(lab):
        assert connected_components(Ff[lab == k])[0] == 1
