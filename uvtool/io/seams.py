"""Vertices split at UV seams, for formats with one texture coordinate per vertex (glTF, PLY)."""

import numpy as np


def split_at_seams(F, FUV, n):
    """Vertex rows of a mesh after splitting it where its corners' UVs differ.

    Each of the `n` vertices keeps its slot and takes the UV of its first corner (in face
    order); every other (vertex, UV) pair becomes a vertex appended after them, in order of first
    use. So the first `n` rows are the input's vertices in their order.

    Parameters
    ----------
    F : (m, 3) int64
        Vertex of each corner, in ``range(n)``.
    FUV : (m, 3) int64
        UV index of each corner.
    n : int
        Number of vertices.

    Returns
    -------
    src : (n1,) int64
        The input vertex of every output vertex (``src[:n] == arange(n)``).
    uv : (n1,) int64
        The UV index of every output vertex (-1: a vertex no face uses).
    F1 : (m, 3) int64
        The faces over the output vertices.
    """
    F = np.asarray(F, dtype=np.int64)
    if len(F) == 0:
        return np.arange(n), np.full(n, -1, dtype=np.int64), F.reshape(0, 3)
    pairs, first, inv = np.unique(np.column_stack([F.ravel(), np.asarray(FUV, dtype=np.int64).ravel()]), axis=0,
                                  return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # pairs in order of first use
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    pv, pt = pairs[order, 0], pairs[order, 1]
    _, lead_at = np.unique(pv, return_index=True)  # a vertex's first pair keeps its slot
    lead = np.zeros(len(pv), dtype=bool)
    lead[lead_at] = True
    slot = np.empty(len(pv), dtype=np.int64)
    slot[lead] = pv[lead]
    extra = np.flatnonzero(~lead)
    slot[extra] = n + np.arange(len(extra))
    src = np.concatenate([np.arange(n), pv[extra]])
    uv = np.full(len(src), -1, dtype=np.int64)
    uv[slot] = pt
    return src, uv, slot[rank[inv.ravel()]].reshape(F.shape)
