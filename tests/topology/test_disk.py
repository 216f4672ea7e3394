"""The disk check (`uvtool.topology.disk`)."""

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.errors import TopologyError
from uvtool.topology import check_disk, edge_face_counts


def test_check_disk_messages():
    V, F = synthetic.planar_disk(rings=4)
    with pytest.raises(TopologyError, match="2 connected components"):
        check_disk(np.vstack([F, F + len(V)]))
    # a third face on an interior edge makes it non-manifold
    counts, E = edge_face_counts(F)
    a, b = E[np.argmax(counts == 2)]
    with pytest.raises(TopologyError, match="not edge-manifold: 1 edges"):
        check_disk(np.vstack([F, [[a, b, len(V)]]]))
    Fo, info = check_disk(F)
    assert info["boundary_loops"] == 1 and info["genus"] == 0 and len(info["reoriented_faces"]) == 0


def test_check_disk_rejects_closed_and_annulus():
    V, F = synthetic.cylinder_patch(10, 5, angle=2 * np.pi)
    # merge the seam of the full cylinder: columns 0 and 9 coincide -> annulus
    F = np.where(F >= 9 * 5, F - 9 * 5, F)
    with pytest.raises(TopologyError, match="2 boundary loops"):
        check_disk(F)


def test_edge_pairs_agree_with_the_general_adjacency():
    """The one-sort counts and pairs of check_disk equal edge_face_counts and face_adjacency
    (independent sorts), on a disk with flipped faces, a degenerate face and a fin."""
    from uvtool.topology.adjacency import face_adjacency
    from uvtool.topology.disk import _edge_pairs

    rng = np.random.default_rng(3)
    V, F = synthetic.planar_disk(rings=6)
    F = F.copy()
    flip = rng.random(len(F)) < 0.3
    F[flip] = F[flip][:, [0, 2, 1]]
    counts, E = edge_face_counts(F)
    a, b = E[np.argmax(counts == 2)]
    G = np.vstack([F, [[a, b, len(V)]], [[0, 0, 1]]])
    c1, fa, fb, cons = _edge_pairs(G)
    slow = {}  # a slow loop: every half-edge between two different corners
    for f in G.tolist():
        for i, j in ((f[1], f[2]), (f[2], f[0]), (f[0], f[1])):
            if i != j:
                slow[(min(i, j), max(i, j))] = slow.get((min(i, j), max(i, j)), 0) + 1
    assert np.array_equal(c1, [slow[k] for k in sorted(slow)])
    ga, gb, gcons = face_adjacency(G[:-1])
    two = {(min(x, y), max(x, y)): c for x, y, c in zip(ga, gb, gcons)}
    mine = {(min(x, y), max(x, y)): c for x, y, c in zip(fa, fb, cons)}
    # face_adjacency chains the 3 faces of the fin edge; _edge_pairs keeps only two-face edges
    fin = {k for k in two if len(G) - 2 in k} | {k for k in two if k not in mine}
    assert {k: v for k, v in two.items() if k not in fin} == {k: v for k, v in mine.items() if k not in fin}
    assert len(mine) == int(np.sum(c1 == 2))


def test_check_disk_orients_a_disk_with_flipped_faces():
    V, F = synthetic.planar_disk(rings=5)
    F2 = F.copy()
    F2[1::3] = F2[1::3][:, [0, 2, 1]]
    Fo, info = check_disk(F2)
    assert len(info["reoriented_faces"]) in (len(F[1::3]), len(F) - len(F[1::3]))
    # consistent: every interior directed edge once
    H = np.concatenate([Fo[:, [0, 1]], Fo[:, [1, 2]], Fo[:, [2, 0]]])
    assert len(np.unique(H, axis=0)) == len(H)
