"""Edges of a triangle mesh."""

import numpy as np
import scipy.sparse as sp


def directed_edges(F):
    """Directed half-edges (i -> j) of each face, (3m, 2) int64; half-edge k of face f is row k*m + f."""
    return np.concatenate([F[:, [1, 2]], F[:, [2, 0]], F[:, [0, 1]]], axis=0)


def unique_edges(F):
    """Undirected edges, sorted, with the map from half-edges to them.

    Returns
    -------
    E : (e, 2) int64
        Unique undirected edges with ``E[:, 0] < E[:, 1]``, lexicographically sorted.
    he_to_edge : (3m,) int64
        Index into E of each half-edge of `directed_edges`.
    """
    H = np.sort(directed_edges(F), axis=1)
    n = int(F.max()) + 1 if len(F) else 1
    # one int64 key per edge: a 1D unique is much faster than a row-wise one
    key = H[:, 0].astype(np.int64) * n + H[:, 1]
    uniq, inv = np.unique(key, return_inverse=True)
    E = np.stack([uniq // n, uniq % n], axis=1)
    return E, inv.ravel()


def edge_face_counts(F):
    """Number of faces incident to each unique edge, and the edges: (counts (e,), E (e, 2))."""
    E, inv = unique_edges(F)
    return np.bincount(inv, minlength=len(E)), E


def boundary_edges(F, n=None):
    """Directed boundary half-edges (consistent with face orientation), (b, 2) int64.

    A boundary edge is one used by exactly one face. Counted with sparse
    matrices (linear-time COO to CSR) rather than a sort of all edges: with A the
    directed half-edge counts, ``A .* (A + A^T)`` is 1 exactly on boundary half-edges
    (2 on interior ones, more on non-manifold or inconsistently oriented ones).
    Returned in row-major (source, target) order.
    """
    if len(F) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    n = int(F.max()) + 1 if n is None else n
    H = directed_edges(F)
    A = sp.csr_matrix((np.ones(len(H)), (H[:, 0], H[:, 1])), shape=(n, n))
    E = A.multiply(A + A.T).tocoo()
    keep = E.data == 1
    return np.stack([E.row[keep], E.col[keep]], axis=1).astype(np.int64)
