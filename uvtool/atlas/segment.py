"""Seam-aware splitting of a chart in two, on the mesh's dual graph.

The dual graph joins faces glued along an edge. Its edge lengths are centroid
distances made longer across sharp edges, so shortest-path regions stop at
creases: a bisector between two far-apart seeds then runs along sharp (convex
or concave) edges where there are any, and is short where there are not.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..geometry.measures import face_normals

#: How much longer a dual edge is across a 90-degree crease (per unit of 1 - cos).
CREASE_WEIGHT = 8.0


def dual_graph(V, F, glued, crease_weight=CREASE_WEIGHT):
    """Weighted dual graph of glued face pairs.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        Consistently wound faces (per piece).
    glued : (g, 2) int64
        Face pairs sharing an edge.

    Returns
    -------
    W : (m, m) scipy.sparse.csr_matrix
        Symmetric; ``W[f, g] = |c_f - c_g| (1 + crease_weight (1 - n_f . n_g))``
        with c the centroids and n the unit normals (length units of V).
    """
    m = len(F)
    if len(glued) == 0:
        return sp.csr_matrix((m, m))
    C = V[F].mean(axis=1)
    N = face_normals(V, F)
    f, g = glued[:, 0], glued[:, 1]
    d = np.linalg.norm(C[f] - C[g], axis=1)
    cos = np.clip(np.sum(N[f] * N[g], axis=1), -1.0, 1.0)
    w = np.maximum(d, 1e-12) * (1.0 + crease_weight * (1.0 - cos))
    W = sp.coo_matrix((w, (f, g)), shape=(m, m))
    return (W + W.T).tocsr()


def bisect(W, faces):
    """Split a connected set of faces into two connected halves.

    Two seeds far apart (the face farthest from the first face, then the face
    farthest from that one), then each face goes to the nearer seed in the
    dual-graph metric. Both halves are connected: the shortest path from a seed
    to any face of its half stays in that half.

    Parameters
    ----------
    W : (m, m) csr_matrix
        From `dual_graph`.
    faces : (k,) int64
        Sorted face ids, k >= 2, connected in W.

    Returns
    -------
    a, b : int64 arrays
        Sorted face ids of the two halves (both non-empty).
    """
    sub = W[faces][:, faces]
    d0 = dijkstra(sub, directed=False, indices=0)
    reach = np.isfinite(d0)
    if not reach.all():  # not connected: split off the first face's component
        return faces[reach], faces[~reach]
    s1 = int(np.argmax(np.where(np.isfinite(d0), d0, -1)))
    d1 = dijkstra(sub, directed=False, indices=s1)
    s2 = int(np.argmax(np.where(np.isfinite(d1), d1, -1)))
    d2 = dijkstra(sub, directed=False, indices=s2)
    side = d2 < d1
    if not side.any() or side.all():  # ties everywhere (e.g. two faces at zero distance)
        side = np.zeros(len(faces), dtype=bool)
        side[s2] = True
    return faces[~side], faces[side]

