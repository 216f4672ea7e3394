"""Coarse-to-fine segmentation of large pieces.

Top-down splitting flattens every level of the chart tree at full resolution:
on a million faces most of the time goes into factorizing big charts that are
split anyway. Large pieces are therefore segmented first on a simplified copy
(quadric edge collapse, Garland and Heckbert 1997, by the fast-simplification
library); the coarse charts are carried back to the full mesh by nearest face
(with matching normals), cleaned into connected regions, and then checked and,
where needed, split further at full resolution like any other chart.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

from ..operators.geometry import face_normals
from .charts import local_mesh

#: Pieces with more faces than this are segmented on a simplified copy first.
COARSE_ABOVE = 60_000
#: Faces of the simplified copy.
COARSE_FACES = 20_000


def simplify(V, F, target):
    """Quadric-error simplification to about `target` faces: (V', F') or None if unavailable."""
    try:
        import fast_simplification
    except ImportError:  # optional speed-up: without it, plain top-down splitting
        return None
    reduction = 1.0 - target / len(F)
    if reduction <= 0:
        return None
    Vc, Fc = fast_simplification.simplify(np.ascontiguousarray(V, dtype=np.float64),
                                          np.ascontiguousarray(F, dtype=np.int64), reduction, agg=7)
    Vc, Fc = np.asarray(Vc, dtype=np.float64), np.asarray(Fc, dtype=np.int64)
    Fc = _collapse_short_edges(Vc, Fc)
    if len(Fc) < 4:
        return None
    return Vc, Fc


def _collapse_short_edges(V, F, rel=1e-6):
    """Merge the ends of (near) zero-length edges and drop the faces that vanish.

    Edge collapse leaves a few slivers whose two vertices (almost) coincide;
    they would flatten to flipped triangles. Merging each such vertex group
    into its lowest vertex removes them without opening holes.
    """
    L = np.stack([np.linalg.norm(V[F[:, (k + 1) % 3]] - V[F[:, k]], axis=1) for k in range(3)], axis=1)
    short = L < rel * np.median(L)
    if not short.any():
        return F
    f, k = np.nonzero(short)
    a, b = F[f, k], F[f, (k + 1) % 3]
    n = len(V)
    _, label = connected_components(sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    rep = np.full(label.max() + 1, n, dtype=np.int64)
    np.minimum.at(rep, label, np.arange(n))
    F = rep[label][F]
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])]
    _, first = np.unique(np.sort(F, axis=1), axis=0, return_index=True)
    return F[np.sort(first)]


def transfer_labels(V, F, Vc, Fc, labels_c, W):
    """Carry face labels from a simplified copy to the full mesh, as connected regions.

    Each face takes the label of the nearest coarse face (centroid distance)
    among the 4 nearest whose normal agrees with its own (else the nearest).
    Then each label keeps only its largest connected region (through the dual
    graph W); the faces of smaller fragments go to the nearest kept region, so
    every label is one connected region.

    Parameters
    ----------
    V, F : full mesh (F consistently wound)
    Vc, Fc : simplified mesh
    labels_c : (mc,) int64
        Label of each coarse face.
    W : (m, m) csr_matrix
        Dual graph of the full mesh.

    Returns
    -------
    labels : (m,) int64
    """
    C = V[F].mean(axis=1)
    Cc = Vc[Fc].mean(axis=1)
    N, Nc = face_normals(V, F), face_normals(Vc, Fc)
    k = min(4, len(Fc))
    _, idx = cKDTree(Cc).query(C, k=k)
    idx = idx.reshape(len(F), k)
    agree = np.einsum("fj,fkj->fk", N, Nc[idx]) > 0.3
    pick = np.where(agree.any(axis=1), idx[np.arange(len(F)), agree.argmax(axis=1)], idx[:, 0])
    labels = labels_c[pick]
    # keep the largest connected region of each label
    Wc = W.tocoo()
    same = labels[Wc.row] == labels[Wc.col]
    G = sp.coo_matrix((np.ones(int(same.sum())), (Wc.row[same], Wc.col[same])), shape=W.shape)
    _, region = connected_components(G, directed=False)
    size = np.bincount(region)
    best = np.zeros(labels.max() + 1, dtype=np.int64)
    # per label, the region with most faces (ties: lowest region id)
    order = np.lexsort((region, -size[region], labels))
    first = np.r_[True, labels[order][1:] != labels[order][:-1]]
    best[labels[order][first]] = region[order][first]
    kept = best[labels] == region
    if not kept.all():
        # fragments join the region of the nearest kept face
        _, _, src = dijkstra(W, directed=False, indices=np.flatnonzero(kept), min_only=True,
                             return_predecessors=True)
        lost = ~kept & (src >= 0)
        labels = labels.copy()
        labels[lost] = labels[src[lost]]
    return labels


def coarse_parts(V, F, W, segment_fn):
    """Initial charts of one large piece from a segmentation of its simplified copy.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        The piece (connected, consistently wound where orientable).
    W : (m, m) csr_matrix
        The piece's dual graph.
    segment_fn : callable
        ``segment_fn(V, F) -> list of face-id arrays`` (the charts of a mesh).

    Returns
    -------
    list of (k,) int64 arrays or None
        Face ids of each part (local to F), or None when no simplified copy
        could be made.
    """
    verts, Fl = local_mesh(F)
    simple = simplify(V[verts], Fl, COARSE_FACES)
    if simple is None:
        return None
    Vc, Fc = simple
    parts_c = segment_fn(Vc, Fc)
    labels_c = np.zeros(len(Fc), dtype=np.int64)
    for i, p in enumerate(parts_c):
        labels_c[p] = i
    labels = transfer_labels(V[verts], Fl, Vc, Fc, labels_c, W)
    order = np.argsort(labels, kind="stable")
    cuts = np.flatnonzero(np.diff(labels[order])) + 1
    return [np.sort(p) for p in np.split(order, cuts)]
