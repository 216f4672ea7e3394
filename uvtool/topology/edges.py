"""Edges of a triangle mesh."""

import numpy as np

from ..sorting import unique_inverse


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
    H = directed_edges(F).astype(np.int64, copy=False)
    n = int(F.max()) + 1 if len(F) else 1
    # one int64 key per edge: a 1D unique is much faster than a row-wise one
    key = np.minimum(H[:, 0], H[:, 1]) * n + np.maximum(H[:, 0], H[:, 1])
    uniq, inv = unique_inverse(key)
    E = np.stack([uniq // n, uniq % n], axis=1)
    return E, inv


def edge_face_counts(F):
    """Number of faces incident to each unique edge, and the edges: (counts (e,), E (e, 2))."""
    E, inv = unique_edges(F)
    return np.bincount(inv, minlength=len(E)), E


def boundary_edges(F, n=None):
    """Directed boundary half-edges (consistent with face orientation), (b, 2) int64.

    A boundary edge is one used by exactly one face (an edge used twice, by
    consistently or inconsistently oriented faces, or more often is not). One int64
    key per half-edge, ``(min * n + max) * 2 + (i > j)``, sorted: the two half-edges
    of an edge become neighbours and a key with no neighbour of the same edge is a
    boundary half-edge. The stable sort (timsort) is several times faster than the
    default one here because face lists come in long ordered runs.
    Returned in row-major (source, target) order.
    """
    if len(F) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    F = np.asarray(F, dtype=np.int64)
    n = int(F.max()) + 1 if n is None else n
    i = F.ravel()
    j = F[:, [1, 2, 0]].ravel()
    key = (np.minimum(i, j) * n + np.maximum(i, j)) * 2 + (i > j)
    key.sort(kind="stable")
    edge = key >> 1
    same = edge[1:] == edge[:-1]
    single = np.ones(len(key), dtype=bool)
    single[1:] &= ~same
    single[:-1] &= ~same
    key = key[single]
    lo, hi = np.divmod(key >> 1, n)
    flip = (key & 1).astype(bool)
    src, dst = np.where(flip, hi, lo), np.where(flip, lo, hi)
    order = np.argsort(src * n + dst, kind="stable")
    return np.stack([src[order], dst[order]], axis=1)
