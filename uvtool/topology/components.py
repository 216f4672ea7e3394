"""Connected components, Euler characteristic and genus."""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components as _cc

from .edges import unique_edges, edge_face_counts


def connected_components(F, n=None):
    """Label the faces by edge-connected component.

    Two faces are connected when they share an edge. Labels are numbered in order
    of each component's first face.

    Returns
    -------
    count : int
    face_labels : (m,) int64
    """
    m = len(F)
    if m == 0:
        return 0, np.zeros(0, dtype=np.int64)
    _, he_to_edge = unique_edges(F)
    faces = np.tile(np.arange(m), 3)
    # face-edge incidence; faces sharing an edge are connected through it
    ne = he_to_edge.max() + 1
    A = sp.coo_matrix((np.ones(3 * m), (faces, m + he_to_edge)), shape=(m + ne, m + ne))
    count, labels = _cc(A, directed=False)
    face_labels = labels[:m]
    # renumber by first occurrence so labels are deterministic
    _, first = np.unique(face_labels, return_index=True)
    order = np.argsort(first)
    remap = np.empty(len(order), dtype=np.int64)
    remap[face_labels[np.sort(first)]] = np.arange(len(order))
    return len(order), remap[face_labels]


def euler_characteristic(F):
    """V - E + F over the vertices that faces reference."""
    E, _ = unique_edges(F)
    return len(np.unique(F)) - len(E) + len(F)


def genus(F, n_boundary_loops):
    """Genus of one connected, orientable, edge-manifold component: (2 - chi - b) / 2."""
    return (2 - euler_characteristic(F) - n_boundary_loops) / 2


def describe(F):
    """Topology summary of a mesh as a dict (JSON-ready).

    Keys: faces, vertices (referenced), edges, components, euler_characteristic,
    nonmanifold_edges, boundary_edges.
    """
    counts, E = edge_face_counts(F)
    ncomp, _ = connected_components(F)
    return {
        "faces": int(len(F)),
        "vertices": int(len(np.unique(F))),
        "edges": int(len(E)),
        "components": int(ncomp),
        "euler_characteristic": int(euler_characteristic(F)),
        "nonmanifold_edges": int(np.sum(counts > 2)),
        "boundary_edges": int(np.sum(counts == 1)),
    }
