"""Cut graphs: edges along which a closed surface opens into one topological disk.

Gu, Gortler and Hoppe, "Geometry Images", SIGGRAPH 2002 (cutting): an initial cut through
the genus, then augmentation through the point of worst geometric stretch.

- Through the genus (`homology_cut`): the greedy homology basis of Erickson and Whittlesey
  (SODA 2005), a tree-cotree decomposition (Eppstein 2003) with a shortest-path tree T of the
  vertices from a root and a *maximum* spanning tree C of the faces across the other edges,
  weighted by the length of the loop each edge closes in T. The 2g edges in neither close the
  generator loops; their union (T paths to the root) pruned of dangling branches is a cut graph
  whose complement is a disk.
- Genus 0 has no generators: the initial cut is the shortest path between two high-curvature
  points (`uvtool.param.cetm.place_cones`).
- `connect_point` adds the shortest edge path from a vertex to the cut (the augmentation step).
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra, minimum_spanning_tree

from ..topology.edges import unique_edges


def edge_graph(V, F):
    """Unique edges, their lengths and the symmetric vertex graph weighted by them.

    Returns
    -------
    E : (e, 2) int64
        ``E[:, 0] < E[:, 1]``, sorted.
    w : (e,) float64
        Edge lengths (at least 1e-300: scipy drops zero weights).
    G : (n, n) csr float64
    """
    E, _ = unique_edges(F)
    n = len(V)
    w = np.maximum(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1), 1e-300)
    G = sp.coo_matrix((np.r_[w, w], (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])), shape=(n, n)).tocsr()
    return E, w, G


def _edge_ids(E, n, a, b):
    keys = E[:, 0] * n + E[:, 1]
    return np.searchsorted(keys, np.minimum(a, b) * n + np.maximum(a, b))


def prune(cut):
    """Remove dangling branches: edges with an end of degree 1, repeatedly.

    Parameters
    ----------
    cut : (c, 2) int64

    Returns
    -------
    (c', 2) int64
        The edges left (a union of cycles and the paths between them), sorted.
    """
    cut = np.unique(np.sort(np.asarray(cut, dtype=np.int64).reshape(-1, 2), axis=1), axis=0)
    alive = np.ones(len(cut), bool)
    while alive.any():
        v, deg = np.unique(cut[alive].ravel(), return_counts=True)
        leaf = v[deg == 1]
        drop = alive & (np.isin(cut[:, 0], leaf) | np.isin(cut[:, 1], leaf))
        if not drop.any():
            break
        alive &= ~drop
    return cut[alive]


def homology_cut(V, F, root=0):
    """The cut graph through the genus of a closed, connected, edge-manifold surface.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    root : int
        Root of the shortest-path tree.

    Returns
    -------
    cut : (c, 2) int64
        Cut edges (``c = 0`` for genus 0), pruned of dangling branches.
    generators : int
        Number of generator loops (2 g).
    """
    n, m = len(V), len(F)
    E, w, G = edge_graph(V, F)
    dist, pred = dijkstra(G, indices=int(root), return_predecessors=True)
    child = np.flatnonzero(pred >= 0)
    in_t = np.zeros(len(E), bool)
    in_t[_edge_ids(E, n, child, pred[child])] = True
    # the two faces of every edge (closed and edge-manifold: exactly two half-edges each)
    _, inv = unique_edges(F)
    order = np.argsort(inv, kind="stable")
    ef = (order % m).reshape(-1, 2)  # directed_edges row k m + f is a half-edge of face f
    dual = np.flatnonzero(~in_t)
    loop = dist[E[dual, 0]] + dist[E[dual, 1]] + w[dual]
    # maximum spanning tree of the dual graph by loop length (scipy finds minimum ones; > 0 weights)
    weight = loop.max() - loop + 1.0 + 1e-9 * np.arange(len(dual)) / max(len(dual), 1)
    f0, f1 = ef[dual, 0], ef[dual, 1]
    D = sp.coo_matrix((weight, (f0, f1)), shape=(m, m)).tocsr()
    T = minimum_spanning_tree(D + D.T).tocoo()
    tr, tc = T.row.astype(np.int64), T.col.astype(np.int64)  # scipy's int32 indices: keys overflow
    tree_pairs = np.unique(np.minimum(tr, tc) * m + np.maximum(tr, tc))
    pair = np.minimum(f0, f1) * m + np.maximum(f0, f1)
    in_c = np.isin(pair, tree_pairs)
    # faces sharing two edges: only one of them is the tree's (the one scipy kept: the lighter)
    if len(np.unique(pair)) < len(pair):
        srt = np.lexsort((weight, pair))
        first = np.r_[True, pair[srt][1:] != pair[srt][:-1]]
        keep = np.zeros(len(pair), bool)
        keep[srt[first]] = True
        in_c &= keep
    gens = dual[~in_c]
    edges = []
    seen = np.zeros(n, bool)
    seen[int(root)] = True
    for g in gens.tolist():
        edges.append(E[g])
        for v in E[g].tolist():
            while not seen[v]:
                seen[v] = True
                edges.append((v, pred[v]))
                v = int(pred[v])
    cut = np.array(edges, dtype=np.int64).reshape(-1, 2)
    return prune(cut), len(gens)


def connect_point(G, cut_vertices, v):
    """The shortest edge path from vertex `v` to the nearest of `cut_vertices`.

    Parameters
    ----------
    G : (n, n) csr
        Vertex graph weighted by edge lengths (`edge_graph`).
    cut_vertices : (k,) int64
        Vertices already on the cut (k >= 1).
    v : int

    Returns
    -------
    (p, 2) int64
        The path's edges (empty if `v` is on the cut).
    """
    _, pred, _ = dijkstra(G, indices=np.asarray(cut_vertices, dtype=np.int64), return_predecessors=True,
                          min_only=True)
    out = []
    v = int(v)
    while pred[v] >= 0:
        out.append((v, int(pred[v])))
        v = int(pred[v])
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def cut_vertices(cut):
    """The vertices of a cut's edges, sorted."""
    return np.unique(np.asarray(cut, dtype=np.int64).ravel())
