"""Face adjacency: which faces share an edge, and whether their windings agree across it."""

import numpy as np
import scipy.sparse as sp

from .edges import directed_edges


def face_adjacency(F, corners=False):
    """Pairs of faces across each edge, and whether the two run the edge in opposite ways.

    Parameters
    ----------
    F : (m, 3) int64
        Faces (or per-corner UV indices: then "edges" are UV edges and seams separate faces).

    Returns
    -------
    fa, fb : (p,) int64
        Faces sharing an edge, ``fa`` first in half-edge order (`directed_edges`). An edge of
        k > 2 faces gives the chain of its k - 1 consecutive pairs; a repeated corner
        (degenerate face) is no edge, and a face never pairs with itself.
    consistent : (p,) bool
        True where the two half-edges run in opposite directions (the faces' windings agree).
    ka, kb : (p,) int64
        With ``corners``: the corner of each face opposite the shared edge (the half-edge of
        `directed_edges` row ``k m + f``, which runs ``F[f, k+1] -> F[f, k+2]``).
    """
    H, face, corner, order, key = sorted_half_edges(F)
    same = np.flatnonzero(key[1:] == key[:-1])
    a, b = order[same], order[same + 1]
    fa, fb = face[a], face[b]
    consistent = H[a, 0] == H[b, 1]
    other = fa != fb
    if corners:
        return fa[other], fb[other], consistent[other], corner[a][other], corner[b][other]
    return fa[other], fb[other], consistent[other]


def sorted_half_edges(F):
    """The half-edges between two different corners, and their order by undirected edge.

    Returns
    -------
    H : (h, 2) int64
        Half-edges (`directed_edges` order, repeated corners left out).
    face, corner : (h,) int64
        The face of each and its opposite corner (half-edge of row ``k m + f``: corner k).
    order : (h,) int64
        Stable order of H by undirected edge (face lists come in runs: timsort).
    key : (h,) int64
        The undirected edge key ``min * n + max`` of each half-edge, in that order.
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    H = directed_edges(F)
    face = np.tile(np.arange(m, dtype=np.int64), 3)
    corner = np.repeat(np.arange(3, dtype=np.int64), m)
    keep = H[:, 0] != H[:, 1]
    H, face, corner = H[keep], face[keep], corner[keep]
    n = int(F.max()) + 1 if m else 1
    key = H.min(axis=1) * n + H.max(axis=1)
    order = np.argsort(key, kind="stable")
    return H, face, corner, order, key[order]


def face_graph(m, fa, fb, weights=None):
    """Symmetric (m, m) csr matrix of face pairs (`face_adjacency`), weight 1 or `weights`
    (p,) per pair (a pair listed twice sums)."""
    w = np.ones(len(fa)) if weights is None else np.asarray(weights, dtype=np.float64)
    W = sp.coo_matrix((w, (fa, fb)), shape=(m, m))
    return (W + W.T).tocsr()
