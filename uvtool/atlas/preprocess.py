"""Topology pre-processing for atlases: weld, split into manifold pieces, orient.

Only the connectivity used for segmentation and flattening changes here; the
caller still writes the file's own vertex list, in order, and maps every corner
back to its file vertex.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..geometry.measures import doublearea
from ..topology.edges import directed_edges


def weld_coincident(V):
    """Label vertices by exact position: coincident copies get one id.

    Soups (STL) and files that split vertices at material or normal seams repeat
    positions; the surface they describe is connected there.

    Parameters
    ----------
    V : (n, 3) float64

    Returns
    -------
    weld : (n,) int64
        The lowest index of a vertex at the same position, so labels keep the
        file's order.
    """
    V = np.ascontiguousarray(V, dtype=np.float64) + 0.0  # +0.0 merges -0.0 with 0.0
    row = V.view(np.dtype((np.void, V.dtype.itemsize * 3))).ravel()
    _, first, inv = np.unique(row, return_index=True, return_inverse=True)
    return first[inv.ravel()].astype(np.int64)


@dataclass
class Pieces:
    """A mesh cut into edge-manifold pieces.

    Attributes
    ----------
    F : (m, 3) int64
        Faces over the split vertices (same face order as the input, windings
        made consistent where the piece is orientable).
    vertex : (n', ) int64
        Input vertex of each split vertex.
    glued : (g, 2) int64
        Pairs of faces glued along an edge (the dual graph's edges).
    glued_edge : (g, 2) int64
        The shared edge of each pair, in split-vertex ids.
    labels : (m,) int64
        Manifold piece of each face (edge-connected through glued edges).
    reoriented : (m,) bool
        Faces whose winding was reversed to agree with their neighbours.
    nonmanifold_edges : int
        Edges of the welded mesh with more than two faces (cut apart).
    split_vertices : int
        Welded vertices that became more than one vertex (pinches, non-manifold
        edges' ends).
    """

    F: np.ndarray
    vertex: np.ndarray
    glued: np.ndarray
    glued_edge: np.ndarray
    labels: np.ndarray
    reoriented: np.ndarray
    nonmanifold_edges: int
    split_vertices: int


def manifold_pieces(V, F):
    """Cut a triangle soup into edge-manifold pieces, splitting pinch vertices.

    Two faces are glued along an edge exactly when that edge has two faces. Each
    face corner starts as its own vertex; corners on the same vertex are merged
    across glued edges. Corners of one vertex that stay apart (a pinch, the ends
    of a non-manifold edge) become separate vertices. Gluing ignores winding, so
    inconsistently wound and non-orientable surfaces stay connected; each
    orientable piece is then wound consistently, keeping the winding of the
    larger area.

    Parameters
    ----------
    V : (n, 3) float64
        Positions (for the orientation vote).
    F : (m, 3) int64
        Faces with three distinct vertices each.

    Returns
    -------
    Pieces
    """
    m = len(F)
    if m == 0:
        z = np.zeros((0, 2), dtype=np.int64)
        return Pieces(F=np.zeros((0, 3), dtype=np.int64), vertex=np.zeros(0, dtype=np.int64), glued=z,
                      glued_edge=z, labels=np.zeros(0, dtype=np.int64), reoriented=np.zeros(0, dtype=bool),
                      nonmanifold_edges=0, split_vertices=0)
    h1, h2, nonmanifold = _glued_half_edges(F)
    f1, k1 = h1 % m, h1 // m
    f2, k2 = h2 % m, h2 // m
    del h1, h2
    # half-edge k of face f runs from corner (f, k+1) to corner (f, k+2)
    c1s, c1t = 3 * f1 + (k1 + 1) % 3, 3 * f1 + (k1 + 2) % 3
    same_dir = F[f1, (k1 + 1) % 3] == F[f2, (k2 + 1) % 3]  # inconsistent winding across this edge
    comp = _corner_components(m, c1s, c1t, np.where(same_dir, 3 * f2 + (k2 + 1) % 3, 3 * f2 + (k2 + 2) % 3),
                              np.where(same_dir, 3 * f2 + (k2 + 2) % 3, 3 * f2 + (k2 + 1) % 3))
    del k1, k2
    # number split vertices by (input vertex, first corner): deterministic, input order
    corner_vertex = F.ravel()
    seen_order = comp[np.argsort(corner_vertex, kind="stable")]
    first_seen = np.empty(comp.max() + 1, dtype=np.int64)
    first_seen[np.argsort(first_index(seen_order), kind="stable")] = np.arange(len(first_seen))
    del seen_order
    Fm = first_seen[comp].reshape(m, 3)
    del comp, first_seen
    vertex = np.empty(int(Fm.max()) + 1, dtype=np.int64)
    vertex[Fm.ravel()] = corner_vertex
    split_vertices = int(len(vertex) - np.count_nonzero(np.bincount(corner_vertex)))

    glued = np.stack([f1, f2], axis=1)
    edge_a = Fm.ravel()[c1s]
    edge_b = Fm.ravel()[c1t]
    glued_edge = np.stack([edge_a, edge_b], axis=1)
    del c1s, c1t, edge_a, edge_b
    D = sp.coo_matrix((np.ones(len(f1)), (f1, f2)), shape=(m, m))
    _, labels = connected_components(D, directed=False)
    firstf = first_index(labels)
    relabel = np.empty(len(firstf), dtype=np.int64)
    relabel[labels[np.sort(firstf)]] = np.arange(len(firstf))
    labels = relabel[labels]

    flip = orientation_parity(m, glued, same_dir, labels, doublearea(V, F))
    Fo = Fm.copy()
    Fo[flip] = Fo[flip][:, [0, 2, 1]]
    return Pieces(F=Fo, vertex=vertex, glued=glued, glued_edge=glued_edge, labels=labels,
                  reoriented=flip, nonmanifold_edges=nonmanifold,
                  split_vertices=split_vertices)


def _glued_half_edges(F):
    """The half-edge pairs of the edges with exactly two faces, and the number of edges with more.

    Half-edge ``k*m + f`` is edge k of face f (`directed_edges`); pairs come in the
    order of their edge's key (as `unique_edges` numbers edges), the lower
    half-edge first. (A function of its own so that its temporaries, about 40
    bytes a half-edge, are gone before the corners are grouped.)

    Returns
    -------
    h1, h2 : (g,) int64
    nonmanifold : int
    """
    H = directed_edges(F)
    key = np.minimum(H[:, 0], H[:, 1]) * (int(F.max()) + 1) + np.maximum(H[:, 0], H[:, 1])
    del H
    order = np.argsort(key, kind="stable")
    ks = key[order]
    del key
    starts = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])
    del ks
    counts = np.diff(np.r_[starts, len(order)])
    two = starts[counts == 2]
    return order[two], order[two + 1], int(np.count_nonzero(counts > 2))


def _corner_components(m, a1, a2, b1, b2):
    """Connected components of the 3m face corners glued pairwise (a1-b1, a2-b2): (3m,) int32."""
    nc = 3 * m
    n = len(a1)
    idx = np.int32 if nc < 2**31 else np.int64  # (csgraph works on 32-bit indices anyway)
    row = np.empty(2 * n, dtype=idx)
    col = np.empty(2 * n, dtype=idx)
    row[:n], row[n:], col[:n], col[n:] = a1, a2, b1, b2
    G = sp.coo_matrix((np.ones(2 * n), (row, col)), shape=(nc, nc))
    del row, col
    G = G.tocsr()
    return connected_components(G, directed=False)[1]


def first_index(labels):
    """Position of the first occurrence of each of the labels 0..L-1 (all used): (L,) int64.

    What ``np.unique(labels, return_index=True)[1]`` gives, without a sort.
    """
    first = np.full(int(labels.max()) + 1, len(labels), dtype=np.int64)
    np.minimum.at(first, labels, np.arange(len(labels)))
    return first


def orientation_parity(m, glued, same_dir, labels, area):
    """Faces to flip so glued faces agree, per piece, keeping the larger area's winding.

    A spanning forest of the glued dual graph propagates parity: the tree
    distance from each piece's root, with inconsistent edges weighted
    ``1 + big``, counts the inconsistent edges on the path. Pieces where some
    glued edge still disagrees are non-orientable; they keep the forest's
    result (their charts are re-oriented one by one later).

    Returns
    -------
    flip : (m,) bool
    """
    from scipy.sparse.csgraph import dijkstra, minimum_spanning_tree

    if len(glued) == 0:
        return np.zeros(m, dtype=bool)
    big = float(m + 1)
    W = sp.coo_matrix((np.where(same_dir, 1.0 + big, 1.0), (glued[:, 0], glued[:, 1])), shape=(m, m)).tocsr()
    T = minimum_spanning_tree(W)
    roots = first_index(labels)
    d = dijkstra(T, directed=False, indices=roots, min_only=True)
    flip = (np.floor(d / big).astype(np.int64) % 2) == 1
    # keep the winding of the larger area in each piece
    fl_area = np.bincount(labels, weights=area * flip, minlength=labels.max() + 1)
    tot = np.bincount(labels, weights=area, minlength=labels.max() + 1)
    invert = fl_area > 0.5 * tot
    return flip ^ invert[labels]
