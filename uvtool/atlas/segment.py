"""Where charts are cut: hard edges first, then seam-aware bisection on the dual graph.

Hard edges (a dihedral angle above the hard angle, or the border of two face groups such
as materials) are where an artist puts seams: every one of them becomes a seam.
`feature_regions` cuts the pieces into the regions the hard edges enclose, and cuts
further a region that a hard edge enters without closing it, so that the edge lies
between two charts.

The dual graph joins faces glued along an edge. Its edge lengths are centroid
distances made longer across sharp edges, so shortest-path regions stop at
creases: a bisector between two far-apart seeds then runs along sharp (convex
or concave) edges where there are any, and is short where there are not.
"""

import heapq
import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

from ..geometry.measures import face_normals

#: How much longer a dual edge is across a 90-degree crease (per unit of 1 - cos).
CREASE_WEIGHT = 8.0
#: Default hard angle (degrees): glued faces whose normals differ by more are cut apart.
#: Below the 90 degrees of boxes and the caps of cylinders, above the 45 degrees between the
#: sides of an octagonal prism (which unroll as one band); Blender's Smart UV Project
#: defaults to 66.
HARD_ANGLE = 60.0


def pair_cosines(V, F, glued):
    """Cosine of the angle between the unit normals of each glued pair: (g,) float64 in [-1, 1]."""
    N = face_normals(V, F)
    return np.clip(np.sum(N[glued[:, 0]] * N[glued[:, 1]], axis=1), -1.0, 1.0)


def hard_pairs(V, F, glued, hard_angle=HARD_ANGLE, groups=None, cos=None, corner_keys=None):
    """Which glued face pairs are cut by a hard edge.

    Parameters
    ----------
    V, F, glued
        As `dual_graph`.
    hard_angle : float
        Degrees; pairs whose unit normals are more than this apart are hard (180: none).
    groups : (m,) int, optional
        A group per face (material, OBJ group): pairs of different groups are hard.
    cos : (g,) float64, optional
        `pair_cosines`, if already known.
    corner_keys : (m, 3) int64, optional
        The input's normal at each face corner, as an id (`split_normal_pairs`): pairs whose
        faces have different normals at a shared vertex are hard where one of them is
        smooth-shaded (the file splits its normals there).

    Returns
    -------
    (g,) bool
    """
    if len(glued) == 0:
        return np.zeros(0, dtype=bool)
    if hard_angle >= 180:
        hard = np.zeros(len(glued), dtype=bool)
    else:
        cos = pair_cosines(V, F, glued) if cos is None else cos
        hard = cos < np.cos(np.radians(float(hard_angle)))
    if groups is not None:
        groups = np.asarray(groups)
        hard |= groups[glued[:, 0]] != groups[glued[:, 1]]
    if corner_keys is not None:
        hard |= split_normal_pairs(F, glued, corner_keys)
    return hard


#: hard edges of a dense piece are noise when their length is less than this share of its
#: edges' (measured: scans and a terrain 0.10-0.13%, a CAD part 3.2%, featuretype 6.3%)
MIN_CREASE_SHARE = 0.005


def noise_creases(V, glued_edge, hard, piece, dense):
    """Hard glued pairs of the `dense` pieces whose hard edges are under `MIN_CREASE_SHARE` of
    the piece's glued edge length.

    Parameters
    ----------
    V : (n, 3) float64
    glued_edge : (g, 2) int64
    hard : (g,) bool
    piece : (g,) int64
        The piece of each pair.
    dense : (p,) bool

    Returns
    -------
    (g,) bool
    """
    L = np.linalg.norm(V[glued_edge[:, 0]] - V[glued_edge[:, 1]], axis=1)
    total = np.bincount(piece, L, minlength=len(dense))
    crease = np.bincount(piece, L * hard, minlength=len(dense))
    noise = dense & (crease < MIN_CREASE_SHARE * total)
    return hard & noise[piece]


#: a corner whose normal is within this many degrees of its face's is flat-shaded
FLAT_NORMAL_DEGREES = 5.0


def normal_keys(V, F, N):
    """Corner keys of `split_normal_pairs` from the input's corner normals.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    N : (m, 3, 3) float64
        Unit normal of each face corner (NaN: none).

    Returns
    -------
    (m, 3) int64
        Equal normals (to 1e-5) share an id; the corners of flat-shaded faces (every corner
        within `FLAT_NORMAL_DEGREES` of the face's normal) are coded ``-2 - id``, corners
        without a normal -1.
    """
    N = np.asarray(N, dtype=np.float64)
    has = np.isfinite(N).all(axis=2)
    keys = np.full(F.shape, -1, dtype=np.int64)
    if not has.any():
        return keys
    _, ids = np.unique(np.round(N[has] * 1e5).astype(np.int64), axis=0, return_inverse=True)
    fn = face_normals(V, F)
    # (either orientation: a face wound against its normals is still flat-shaded)
    # a face is flat-shaded when all its corners carry its own normal (a face beside a hard
    # edge of smooth shading has the edge's corners so, and its others not)
    cos = np.abs(np.einsum("mk,mck->mc", fn, np.nan_to_num(N)))
    flat = np.repeat((has & (cos >= np.cos(np.radians(FLAT_NORMAL_DEGREES)))).all(axis=1), 3).reshape(F.shape)
    ids = ids.ravel()
    keys[has] = np.where(flat[has], -2 - ids, ids)
    return keys


def split_normal_pairs(F, glued, corner_keys):
    """Glued face pairs whose faces name different normals at a vertex they share, where at
    least one of the two faces is smooth-shaded.

    In a flat-shaded region every edge splits its normals (each corner has its face's
    normal) and says nothing of where an artist wants a seam: the dihedral angle decides
    there (`hard_pairs`). Beside a smooth-shaded face, a split is a hard edge the file marks.

    Parameters
    ----------
    F : (m, 3) int64
    glued : (g, 2) int64
    corner_keys : (m, 3) int64
        Normal id of each corner: ``k >= 0`` normal k on a smooth-shaded face, ``-2 - k`` on a
        flat-shaded one, -1 none (never a split): `normal_keys`.

    Returns
    -------
    (g,) bool
    """
    K = np.asarray(corner_keys, dtype=np.int64)
    a, b = glued[:, 0], glued[:, 1]
    same = F[a][:, :, None] == F[b][:, None, :]  # (g, 3, 3): corner j of a is corner k of b
    ka, kb = K[a][:, :, None], K[b][:, None, :]
    ida, idb = np.where(ka >= 0, ka, -2 - ka), np.where(kb >= 0, kb, -2 - kb)
    known = (ka != -1) & (kb != -1)
    return (same & known & (ida != idb) & ((ka >= 0) | (kb >= 0))).any(axis=(1, 2))


def feature_regions(W, glued, hard, pieces, partner=None):
    """Cut face sets into regions whose every hard pair lies between two regions.

    First the connected regions of each set through the glued pairs that are not hard;
    then a region that still holds a hard pair (a crease that fades out inside it) is
    bisected (`bisect`) with the two faces of such a pair as seeds, until none is
    left.

    Parameters
    ----------
    W : (m, m) csr_matrix
        From `dual_graph`.
    glued : (g, 2) int64
    hard : (g,) bool
        From `hard_pairs`.
    pieces : list of (k,) int64
        Sorted, disjoint face sets (connected in W).
    partner : (m,) int64, optional
        Quad partners for `bisect`.

    Returns
    -------
    list of list of (k,) int64
        Per input set, its regions' sorted face ids, ordered by first face.
    """
    m = W.shape[0]
    soft = glued[~hard]
    G = sp.coo_matrix((np.ones(len(soft)), (soft[:, 0], soft[:, 1])), shape=(m, m))
    _, region = connected_components(G, directed=False)
    hp = glued[hard]
    inner = hp[region[hp[:, 0]] == region[hp[:, 1]]]  # hard pairs inside one region
    inner_of = {}
    for f, g in inner.tolist():
        inner_of.setdefault(int(region[f]), []).append((f, g))
    out = []
    for faces in pieces:
        r = region[faces]
        order = np.argsort(r, kind="stable")
        cuts = np.flatnonzero(np.diff(r[order])) + 1
        parts = sorted(np.split(faces[order], cuts), key=lambda a: a[0])
        cut = []
        for part in parts:
            pairs = inner_of.get(int(region[part[0]]))
            cut.extend(_split_at_pairs(W, part, pairs, partner) if pairs else [part])
        out.append(sorted(cut, key=lambda a: a[0]))
    return out


def _split_at_pairs(W, faces, pairs, partner=None):
    """Bisect `faces` until no pair of `pairs` has both faces in one part."""
    todo, done = [faces], []
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    while todo:
        part = todo.pop()
        inside = np.isin(pairs[:, 0], part) & np.isin(pairs[:, 1], part)
        if not inside.any() or len(part) < 2:
            done.append(part)
            continue
        f, g = pairs[np.flatnonzero(inside)[0]]
        seeds = np.searchsorted(part, [f, g])
        todo.extend(bisect(W, part, seeds=seeds, partner=partner))
    return sorted(done, key=lambda a: a[0])


def dual_graph(V, F, glued, crease_weight=CREASE_WEIGHT, cos=None):
    """Weighted dual graph of glued face pairs.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        Consistently wound faces (per piece).
    glued : (g, 2) int64
        Face pairs sharing an edge.
    cos : (g,) float64, optional
        `pair_cosines`, if already known.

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
    f, g = glued[:, 0], glued[:, 1]
    d = np.linalg.norm(C[f] - C[g], axis=1)
    cos = pair_cosines(V, F, glued) if cos is None else cos
    w = np.maximum(d, 1e-12) * (1.0 + crease_weight * (1.0 - cos))
    W = sp.coo_matrix((w, (f, g)), shape=(m, m))
    return (W + W.T).tocsr()


#: Glued triangles whose normals are within this angle (degrees) can be a planar quad.
QUAD_TOLERANCE = 1.0


def quad_diagonals(V, F, glued, glued_edge, cos=None):
    """Glued pairs that are the two triangles of a planar quad, split along its diagonal.

    The shared edge is the strictly longest edge of both triangles (by more than 1e-6, so
    that each triangle has one partner at most: the equal spokes of a fan are no
    diagonals) and the normals agree within `QUAD_TOLERANCE`: how triangulated quads of
    CAD and low-poly models look (a mesh of a quad's triangles carries no other trace of
    the quad).

    `cos`: `pair_cosines`, if already known.

    Returns
    -------
    (g,) bool
    """
    f, g = glued[:, 0], glued[:, 1]
    cos = pair_cosines(V, F, glued) if cos is None else cos
    E = np.sort(np.linalg.norm(V[np.roll(F, -1, axis=1)] - V[F], axis=2), axis=1)
    shared = np.linalg.norm(V[glued_edge[:, 0]] - V[glued_edge[:, 1]], axis=1)
    tie = 1.0 - 1e-9
    longest = (shared >= tie * E[f, 2]) & (shared >= tie * E[g, 2])
    strict = (E[f, 1] < (1 - 1e-6) * E[f, 2]) & (E[g, 1] < (1 - 1e-6) * E[g, 2])
    return (cos > np.cos(np.radians(QUAD_TOLERANCE))) & longest & strict


def bisect(W, faces, seeds=None, partner=None):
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
    seeds : (2,) int, optional
        The two seeds (positions in `faces`, distinct) instead of two far-apart faces.
    partner : (m,) int64, optional
        The other triangle of each face's planar quad (-1: none; `quad_partners`): a quad
        the halves would split goes whole to one of them (where both halves stay
        connected), so that cuts follow the quads' edges.

    Returns
    -------
    a, b : int64 arrays
        Sorted face ids of the two halves (both non-empty).
    """
    if len(faces) <= SMALL_GRAPH:
        sub = _SmallGraph(W, faces)
        paths = sub.dijkstra
    else:
        sub = W[faces][:, faces]

        def paths(i):
            return dijkstra(sub, directed=False, indices=i)
    d0 = paths(0 if seeds is None else int(seeds[0]))
    reach = np.isfinite(d0)
    if not reach.all():  # not connected: split off the first face's component
        return faces[reach], faces[~reach]
    if seeds is None:
        s1 = int(np.argmax(np.where(np.isfinite(d0), d0, -1)))
        d1 = paths(s1)
        s2 = int(np.argmax(np.where(np.isfinite(d1), d1, -1)))
    else:
        s1, s2, d1 = int(seeds[0]), int(seeds[1]), d0
    d2 = paths(s2)
    side = d2 < d1
    if not side.any() or side.all():  # ties everywhere (e.g. two faces at zero distance)
        side = np.zeros(len(faces), dtype=bool)
        side[s2] = True
    elif partner is not None:
        side = _whole_quads(sub, faces, side, partner, (s1, s2))
    return faces[~side], faces[side]


def _whole_quads(sub, faces, side, partner, seeds):
    """`side` with each split quad moved whole to one half, if both halves stay connected."""
    p = partner[faces]
    k = np.flatnonzero(p >= 0)
    pos = np.searchsorted(faces, p[k])
    inside = (pos < len(faces)) & (faces[np.minimum(pos, len(faces) - 1)] == p[k])
    f, g = k[inside], pos[inside]
    split = (side[f] != side[g]) & (f < g)
    if not split.any():
        return side
    f, g = f[split], g[split]
    new = side.copy()
    # the triangle on the larger half's side moves (never a seed)
    big = np.count_nonzero(side) > len(side) / 2
    move = np.where(side[f] == big, f, g)
    stay = np.where(move == f, g, f)
    keep_seed = ~np.isin(move, seeds)
    new[move[keep_seed]] = side[stay[keep_seed]]
    for half in (new, ~new):
        idx = np.flatnonzero(half)
        if len(idx) == 0:
            return side
        if isinstance(sub, _SmallGraph):
            if not sub.connected(half):
                return side
        elif connected_components(sub[idx][:, idx], directed=False)[0] != 1:
            return side
    return new


#: face sets of at most this many faces are bisected on Python adjacency lists (`_SmallGraph`):
#: a sparse submatrix and scipy's Dijkstra cost about 1 ms a split whatever the size
SMALL_GRAPH = 200


class _SmallGraph:
    """The dual graph restricted to a few faces, as adjacency lists: `bisect`'s paths without
    sparse slicing. Shortest distances are scipy's exactly: each is the least ``d[u] + w``
    over its neighbours' final distances, whatever the order the nodes are settled in."""

    def __init__(self, W, faces):
        start, end = W.indptr[faces], W.indptr[faces + 1]
        cnt = end - start
        e = np.repeat(start - np.cumsum(cnt) + cnt, cnt) + np.arange(int(cnt.sum()))
        cols = W.indices[e]
        pos = np.minimum(np.searchsorted(faces, cols), len(faces) - 1)
        ok = faces[pos] == cols
        row = np.repeat(np.arange(len(faces)), cnt)[ok]
        self.n = len(faces)
        self.adj = [[] for _ in range(self.n)]
        for a, b, w in zip(row.tolist(), pos[ok].tolist(), W.data[e][ok].tolist()):
            if a != b:
                self.adj[a].append((b, w))
                self.adj[b].append((a, w))  # (undirected, as dijkstra(directed=False))

    def dijkstra(self, source):
        """(n,) float64 shortest distances from local node `source` (inf where unreachable)."""
        dist = [math.inf] * self.n
        dist[source] = 0.0
        heap, done = [(0.0, source)], [False] * self.n
        while heap:
            d, u = heapq.heappop(heap)
            if done[u]:
                continue
            done[u] = True
            for v, w in self.adj[u]:
                nd = d + w
                if nd < dist[v]:
                    dist[v] = nd
                    heapq.heappush(heap, (nd, v))
        return np.array(dist)

    def connected(self, mask):
        """Whether the nodes where `mask` (n,) bool holds are one connected set."""
        keep = mask.tolist()
        first = keep.index(True)
        seen, stack = {first}, [first]
        while stack:
            u = stack.pop()
            for v, _ in self.adj[u]:
                if keep[v] and v not in seen:
                    seen.add(v)
                    stack.append(v)
        return len(seen) == int(mask.sum())


def quad_partners(V, F, glued, glued_edge, cos=None):
    """The other triangle of each face's planar quad, or -1: (m,) int64 (`quad_diagonals`)."""
    partner = np.full(len(F), -1, dtype=np.int64)
    if len(glued):
        q = glued[quad_diagonals(V, F, glued, glued_edge, cos)]
        partner[q[:, 0]], partner[q[:, 1]] = q[:, 1], q[:, 0]
    return partner

