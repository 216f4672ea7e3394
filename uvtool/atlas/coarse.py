"""Coarse-to-fine segmentation of large pieces.

Top-down splitting flattens every level of the chart tree at full resolution:
on a million faces most of the time goes into factorizing big charts that are
split anyway. Large pieces are therefore segmented first on a simplified copy
(quadric edge collapse, Garland and Heckbert 1997, by the fast-simplification
library); the coarse charts are carried back to the full mesh by the coarse
face each fine face lies over (with matching normals), cleaned into connected
regions with straightened boundaries (`smooth_labels`), and then checked and,
where needed, split further at full resolution like any other chart. Each
coarse chart's flattening, carried to the fine vertices (`interpolate_map`),
starts the flattening of its fine chart.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

from ..geometry.measures import face_normals
from .charts import local_mesh

#: Pieces with more faces than this are segmented on a simplified copy first.
COARSE_ABOVE = 60_000
#: Faces of the simplified copy.
COARSE_FACES = 20_000


def simplify(V, F, target):
    """Quadric-error simplification to about `target` faces: (V', F') or None if unavailable."""
    try:
        import fast_simplification
    except ImportError:  # optional speed-up: without it, plain top-down splitting
        return None
    reduction = 1.0 - target / len(F)
    if reduction <= 0:
        return None
    Vc, Fc = fast_simplification.simplify(np.ascontiguousarray(V, dtype=np.float64),
                                          np.ascontiguousarray(F, dtype=np.int64), reduction, agg=7)
    Vc, Fc = np.asarray(Vc, dtype=np.float64), np.asarray(Fc, dtype=np.int64)
    Fc = collapse_short_edges(Vc, Fc)
    if len(Fc) < 4:
        return None
    return Vc, Fc


def collapse_short_edges(V, F, rel=1e-6):
    """Merge the ends of (near) zero-length edges and drop the faces that vanish.

    Edge collapse leaves a few slivers whose two vertices (almost) coincide;
    they would flatten to flipped triangles. Merging each such vertex group
    into its lowest vertex removes them without opening holes.
    """
    L = np.stack([np.linalg.norm(V[F[:, (k + 1) % 3]] - V[F[:, k]], axis=1) for k in range(3)], axis=1)
    short = L < rel * np.median(L)
    if not short.any():
        return F
    f, k = np.nonzero(short)
    a, b = F[f, k], F[f, (k + 1) % 3]
    n = len(V)
    _, label = connected_components(sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    rep = np.full(label.max() + 1, n, dtype=np.int64)
    np.minimum.at(rep, label, np.arange(n))
    F = rep[label][F]
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])]
    _, first = np.unique(np.sort(F, axis=1), axis=0, return_index=True)
    return F[np.sort(first)]


def transfer_labels(V, F, Vc, Fc, labels_c, W):
    """Carry face labels from a simplified copy to the full mesh, as connected regions.

    Each face takes the label of the coarse face its centroid lies over, among
    the 4 with the nearest centroids whose normals agree with its own
    (`FaceLocator`): so the fine boundaries follow the coarse charts' edges,
    not the zigzags of a nearest-centroid (Voronoi) assignment.
    Then each label keeps only its largest connected region (through the dual
    graph W); the faces of smaller fragments go to the nearest kept region, so
    every label is one connected region.

    Parameters
    ----------
    V, F : full mesh (F consistently wound)
    Vc, Fc : simplified mesh
    labels_c : (mc,) int64
        Label of each coarse face.
    W : (m, m) csr_matrix
        Dual graph of the full mesh.

    Returns
    -------
    labels : (m,) int64
    """
    N = face_normals(V, F)
    loc = FaceLocator(Vc, Fc, 4)
    pick, _ = loc.locate(V[F].mean(axis=1), accept=lambda f, t: np.sum(N[f] * loc.N[t], axis=1) > 0.3)
    labels = labels_c[pick]
    # keep the largest connected region of each label
    Wc = W.tocoo()
    same = labels[Wc.row] == labels[Wc.col]
    G = sp.coo_matrix((np.ones(int(same.sum())), (Wc.row[same], Wc.col[same])), shape=W.shape)
    _, region = connected_components(G, directed=False)
    size = np.bincount(region)
    best = np.zeros(labels.max() + 1, dtype=np.int64)
    # per label, the region with most faces (ties: lowest region id)
    order = np.lexsort((region, -size[region], labels))
    first = np.r_[True, labels[order][1:] != labels[order][:-1]]
    best[labels[order][first]] = region[order][first]
    kept = best[labels] == region
    if not kept.all():
        # fragments join the region of the nearest kept face
        _, _, src = dijkstra(W, directed=False, indices=np.flatnonzero(kept), min_only=True,
                             return_predecessors=True)
        lost = ~kept & (src >= 0)
        labels = labels.copy()
        labels[lost] = labels[src[lost]]
    return smooth_labels(labels, W)


def face_neighbours(W):
    """Up to three glued neighbours of each face from a manifold dual graph: (m, 3) int64, -1 padded."""
    W = sp.csr_matrix(W)
    m = W.shape[0]
    deg = np.diff(W.indptr)
    if len(deg) and deg.max() > 3:
        raise ValueError("a face with more than three glued neighbours")
    row = np.repeat(np.arange(m), deg)
    nb = np.full((m, 3), -1, dtype=np.int64)
    nb[row, np.arange(len(row)) - W.indptr[row]] = W.indices
    return nb


def smooth_labels(labels, W, iterations=100):
    """Straighten region boundaries: a face with at most one neighbour of its own label joins the
    label of two of its neighbours.

    Labels carried from a coarse mesh leave staircase boundaries at the fine scale,
    with one-face spikes (a boundary vertex of 60 degrees in the chart) next to
    one-face notches (300 degrees); flattened, such a boundary folds over itself
    easily. Moving such a face removes two cut dual edges and adds at most one, so
    the cut shrinks with every move and the loop ends; moves of one round are an
    independent set (a face waits for a lower-numbered neighbouring candidate), so
    the result does not depend on an update order. A label's region stays
    connected (it only loses faces with at most one neighbour in it, and gains
    faces next to it); a label may vanish (a lone face).

    Parameters
    ----------
    labels : (m,) int64
    W : (m, m) sparse
        Dual graph (faces with at most three neighbours).

    Returns
    -------
    labels : (m,) int64
        A new array.
    """
    labels = np.array(labels, dtype=np.int64)
    nb = face_neighbours(W)
    valid = nb >= 0
    nbc = np.where(valid, nb, 0)
    # only faces on a region boundary can move, and only their neighbours become candidates
    L = np.where(valid, labels[nbc], -1)
    active = np.flatnonzero(np.any(valid & (L != labels[:, None]), axis=1))
    for _ in range(iterations):
        if len(active) == 0:
            break
        La = np.where(valid[active], labels[nbc[active]], -1)
        own = np.sum(La == labels[active, None], axis=1)
        maj = np.where((La[:, 0] == La[:, 1]) | (La[:, 0] == La[:, 2]), La[:, 0],
                       np.where(La[:, 1] == La[:, 2], La[:, 1], -1))
        move = (own <= 1) & (maj >= 0)
        c, target = active[move], maj[move]
        if len(c) == 0:
            break
        cand = np.zeros(len(labels), dtype=bool)
        cand[c] = True
        blocked = np.any(valid[c] & cand[nbc[c]] & (nbc[c] < c[:, None]), axis=1)
        c, target = c[~blocked], target[~blocked]
        labels[c] = target
        nxt = np.r_[active[move][blocked], nbc[c][valid[c]]]
        active = np.unique(nxt)
    return labels


class FaceLocator:
    """Finds, for points near a triangle mesh, a face each lies over and its barycentric coordinates.

    A point's candidates are the `k` faces with the nearest centroids, tried in
    that order: it takes the first it lies over (its projection onto the
    face's plane inside the face) whose normal passes `accept`; failing that,
    the accepted candidate it is least far from (distance to the plane plus
    how far the projection lies outside, in units of the face's size); failing
    that, the nearest.
    """

    def __init__(self, Vc, Fc, k):
        self.Fc = Fc
        self.k = min(k, len(Fc))
        from scipy.spatial import cKDTree  # (only large pieces get here: its import is 0.2 s)

        self.tree = cKDTree(Vc[Fc].mean(axis=1))
        A = Vc[Fc[:, 0]]
        e1, e2 = Vc[Fc[:, 1]] - A, Vc[Fc[:, 2]] - A
        n = np.cross(e1, e2)
        size = np.linalg.norm(n, axis=1)
        self.ok = size > 1e-300
        n = n / np.where(self.ok, size, 1.0)[:, None]
        # rows of inv([e1 e2 n]): barycentric b1, b2 and the signed plane distance of P - A
        M = np.stack([e1, e2, n], axis=2)
        M[~self.ok] = np.eye(3)
        self.Minv = np.linalg.inv(M)
        self.A = A
        self.N = n
        self.size = np.sqrt(size)

    def locate(self, P, accept=None):
        """(faces (p,), barycentric coordinates (p, 3), unclamped) for points P (p, 3).

        ``accept(points, faces) -> (q,) bool`` (optional) vets candidate pairs.
        """
        P = np.asarray(P, dtype=np.float64)
        p = len(P)
        face = np.zeros(p, dtype=np.int64)
        bary = np.zeros((p, 3))
        best = np.full(p, np.inf)
        # most points lie over the face of the nearest centroid: look further only for the others
        _, T0 = self.tree.query(P, k=1)
        todo = np.arange(p)
        T = np.asarray(T0, dtype=np.int64).reshape(p, 1)
        for j in range(self.k):
            if j == 1:
                _, T = self.tree.query(P[todo], k=self.k)
                T = T.reshape(len(todo), self.k)
            t = T[:, j]
            c = np.einsum("pij,pj->pi", self.Minv[t], P[todo] - self.A[t])
            b = np.stack([1.0 - c[:, 0] - c[:, 1], c[:, 0], c[:, 1]], axis=1)
            out = np.maximum(0.0, -b.min(axis=1))
            good = self.ok[t] & (True if accept is None else accept(todo, t))
            score = np.where(good, np.abs(c[:, 2]) + out * self.size[t], np.inf)
            if j == 0:
                face[todo], bary[todo] = t, b  # the nearest, when no candidate is good
            better = score < best[todo]
            face[todo[better]], bary[todo[better]], best[todo[better]] = t[better], b[better], score[better]
            over = good & (out == 0.0)
            todo, T = todo[~over], T[~over]
            if len(todo) == 0:
                break
        return face, bary


def interpolate_map(Vc, Fc, UVc, P, k=6):
    """Carry a coarse chart's map to points near it: (p, 2) float64.

    Each point takes the affine map of a coarse face near it (`FaceLocator`:
    the one it lies over, else the one it is least outside of), with the
    barycentric coordinates unclamped, so points beyond the coarse chart's
    boundary extend its map linearly rather than pile up on the boundary.

    Parameters
    ----------
    Vc, Fc, UVc : the coarse chart: (k, 3) positions, (mc, 3) faces, (k, 2) map
    P : (p, 3) float64
        Points (the fine chart's vertices).
    """
    face, bary = FaceLocator(Vc, Fc, k).locate(P)
    return np.einsum("pc,pcj->pj", bary, UVc[Fc[face]])


def coarse_parts(V, F, W, segment_fn, simplified=None):
    """Initial charts of one large piece from a segmentation of its simplified copy.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        The piece (connected, consistently wound where orientable).
    W : (m, m) csr_matrix
        The piece's dual graph.
    segment_fn : callable
        ``segment_fn(V, F) -> list of (faces, chart)``: the charts of a mesh,
        each its face ids and None or its flattening ``(Vk, Fk, UVk)``
        (positions, local faces, map).
    simplified : tuple, optional
        ``(verts, Fl, simple)``: `local_mesh` of F and `simplify` of that
        (``simplify(V[verts], Fl, COARSE_FACES)``), or a future of it, when
        made beforehand.

    Returns
    -------
    list of ((k,) int64, chart) pairs or None
        Face ids of each part (local to F) with the flattening of the coarse
        chart it came from (or None), or None when no simplified copy could be
        made.
    """
    if simplified is None:
        verts, Fl = local_mesh(F, len(V))
        simple = simplify(V[verts], Fl, COARSE_FACES)
    else:
        verts, Fl, simple = simplified
        if hasattr(simple, "result"):  # made in a worker
            simple = simple.result()
    if simple is None:
        return None
    Vc, Fc = simple
    parts_c = segment_fn(Vc, Fc)
    labels_c = np.zeros(len(Fc), dtype=np.int64)
    for i, (p, _) in enumerate(parts_c):
        labels_c[p] = i
    labels = transfer_labels(V[verts], Fl, Vc, Fc, labels_c, W)
    order = np.argsort(labels, kind="stable")
    cuts = np.flatnonzero(np.diff(labels[order])) + 1
    groups = np.split(order, cuts)
    return [(np.sort(p), parts_c[int(labels[p[0]])][1]) for p in groups]
