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
    H = directed_edges(F)  # half-edge k*m + f runs from corner (f, k+1) to (f, k+2)
    # the half-edges of each undirected edge, edges numbered in key order (as `unique_edges`):
    # one stable sort of the edge keys serves both the numbering and the grouping
    Hs = np.sort(H, axis=1)
    key = Hs[:, 0] * (int(F.max()) + 1) + Hs[:, 1]
    order = np.argsort(key, kind="stable")
    ks = key[order]
    es = np.cumsum(np.r_[True, ks[1:] != ks[:-1]]) - 1  # edge id of each sorted half-edge
    counts = np.bincount(es)
    two = counts[es] == 2
    first = two & np.r_[True, es[1:] != es[:-1]]
    h1 = order[first]
    h2 = order[np.flatnonzero(first) + 1]
    f1, k1 = h1 % m, h1 // m
    f2, k2 = h2 % m, h2 // m
    c1s, c1t = 3 * f1 + (k1 + 1) % 3, 3 * f1 + (k1 + 2) % 3
    c2s, c2t = 3 * f2 + (k2 + 1) % 3, 3 * f2 + (k2 + 2) % 3
    same_dir = H[h1, 0] == H[h2, 0]  # inconsistent winding across this edge
    a = np.r_[c1s, c1t]
    b = np.r_[np.where(same_dir, c2s, c2t), np.where(same_dir, c2t, c2s)]
    nc = 3 * m
    G = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(nc, nc))
    _, comp = connected_components(G, directed=False)
    # number split vertices by (input vertex, first corner): deterministic, input order
    corner_vertex = F.ravel()
    key = np.lexsort((np.arange(nc), corner_vertex))
    seen_order = comp[key]
    first_seen = np.empty(comp.max() + 1, dtype=np.int64)
    first_seen[np.argsort(first_index(seen_order), kind="stable")] = np.arange(len(first_seen))
    Fm = first_seen[comp].reshape(m, 3)
    vertex = np.empty(len(first_seen), dtype=np.int64)
    vertex[Fm.ravel()] = corner_vertex
    split_vertices = int(len(vertex) - np.count_nonzero(np.bincount(corner_vertex)))

    glued = np.stack([f1, f2], axis=1)
    edge_a = Fm.ravel()[c1s]
    edge_b = Fm.ravel()[c1t]
    glued_edge = np.stack([edge_a, edge_b], axis=1)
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
                  reoriented=flip, nonmanifold_edges=int(np.sum(counts > 2)),
                  split_vertices=split_vertices)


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
