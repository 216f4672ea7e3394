"""Consistent face orientation."""

import numpy as np
from scipy.sparse.csgraph import breadth_first_tree, connected_components, dijkstra

from .adjacency import face_adjacency, face_graph
from .edges import directed_edges


def orient_faces(F):
    """Flip faces so that every interior edge is used once in each direction.

    Works per edge-connected component, keeping the orientation of the first face
    of each component. Only valid on edge-manifold meshes (each edge in at most two
    faces).

    Parameters
    ----------
    F : (m, 3) int64

    Returns
    -------
    F_out : (m, 3) int64
        Faces with the same corners, some with two corners swapped.
    flipped : (m,) bool
        Which faces were flipped.
    orientable : bool
        False if no consistent orientation exists (e.g. a Moebius strip); then
        `F_out` is the best effort of the spanning-tree propagation.
    """
    m = len(F)
    fa, fb, consistent = face_adjacency(F)
    # On a BFS spanning tree, weight consistent edges 1 and inconsistent ones 1 + big:
    # the tree distance from the root then counts the inconsistent edges on the path.
    flip = np.zeros(m, dtype=bool)
    if not consistent.all():  # (files are nearly always wound consistently: nothing to search)
        big = float(m + 1)
        W = face_graph(m, fa, fb, np.where(consistent, 1.0, 1.0 + big))
        ncomp, labels = connected_components(W, directed=False)
        _, roots = np.unique(labels, return_index=True)
        for root in roots:
            T = breadth_first_tree(W, int(root), directed=False)
            d = dijkstra(T, directed=False, indices=int(root))
            comp = np.isfinite(d)
            flip[comp] = (np.floor(d[comp] / big).astype(np.int64) % 2) == 1
    F_out = F.copy()
    F_out[flip] = F_out[flip][:, [0, 2, 1]]
    # consistent orientation <=> no directed edge is used twice
    H2 = directed_edges(F_out).astype(np.int64)
    key = np.sort(H2[:, 0] * (int(F.max()) + 1) + H2[:, 1])
    orientable = not bool(np.any(key[1:] == key[:-1]))
    return F_out, flip, orientable
