"""One chart: its topology test, its flattening, and the checks it must pass.

A chart is accepted only when it is an edge-manifold, orientable topological
disk whose flattening has no flipped or degenerate triangle, a simple
(non-self-intersecting) boundary, and Sander L2 stretch within the bound. A
locally injective map of a disk with a simple boundary is globally injective,
so such a chart cannot overlap itself.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import ProcessingError
from ..geometry.measures import doublearea, signed_doublearea_2d
from ..metrics.distortion import boundary_self_intersections, face_singular_values
from ..topology.edges import directed_edges, unique_edges
from ..topology.orientation import orient_faces


def local_mesh(F, n=None):
    """Compact a face subset's vertex ids.

    Parameters
    ----------
    F : (m, 3) int64
    n : int, optional
        An upper bound on the vertex ids: with it, large subsets are compacted
        by a lookup table of n entries instead of a sort.

    Returns
    -------
    verts : (k,) int64
        Global vertex of each local vertex (sorted).
    Fl : (m, 3) int64
        Faces in local ids.
    """
    if n is not None and F.size * 8 >= n:
        used = np.zeros(n, dtype=bool)
        used[F] = True
        verts = np.flatnonzero(used)
        lut = np.cumsum(used, dtype=np.int64) - 1
        return verts, lut[F]
    verts, inv = np.unique(F, return_inverse=True)
    return verts, inv.reshape(F.shape).astype(np.int64)


def disk_faces(Fl, V=None):
    """Orient a chart's faces consistently if it is a topological disk, else None.

    Parameters
    ----------
    Fl : (m, 3) int64
        Local faces (ids 0..k-1, all used).
    V : (k, 3) float64, optional
        Positions; when given, a re-oriented chart keeps the winding of the
        larger area.

    Returns
    -------
    (m, 3) int64 or None
        The faces, with windings made consistent; None when the faces are not
        one edge-manifold orientable disk (Euler characteristic 1, one boundary
        loop through distinct vertices).
    """
    m = len(Fl)
    k = int(Fl.max()) + 1
    H = directed_edges(Fl)
    if m >= 256:  # (below, building sparse matrices costs more than the sort)
        A = sp.csr_matrix((np.ones(len(H)), (H[:, 0], H[:, 1])), shape=(k, k))  # half-edge counts, summed
        if A.data.max() <= 1:
            # the common case, a consistently wound chart of a piece: no sort of the edges needed.
            # Each directed edge appears once, so an edge has at most two faces, one each way.
            S = A + A.T
            if k - S.nnz // 2 + m != 1:
                return None
            Bh = A.multiply(S).tocoo()  # 1 on boundary half-edges (their twin is missing), 2 elsewhere
            b = Bh.data == 1
            return Fl if _one_simple_loop(np.stack([Bh.row[b], Bh.col[b]], axis=1), k) else None
    E, he = unique_edges(Fl)
    counts = np.bincount(he, minlength=len(E))
    if np.any(counts > 2) or k - len(E) + m != 1:
        return None
    key = H[:, 0] * k + H[:, 1]
    if len(np.unique(key)) != len(key):  # some edge runs the same way in two faces
        F2, flip, orientable = orient_faces(Fl)
        if not orientable:
            return None
        if V is not None:
            a = doublearea(V, Fl)
            if a[flip].sum() > 0.5 * a.sum():
                F2 = F2[:, [0, 2, 1]]
        Fl = F2
    return Fl if _one_simple_loop(E[counts == 1], k) else None


#: boundaries of at most this many edges are walked in Python (a sparse graph costs 1 ms)
WALK_MAX = 4096


def _one_simple_loop(B, k):
    """Whether boundary edges B (b, 2) over k vertices form one loop through distinct vertices."""
    if len(B) == 0:
        return False
    deg = np.bincount(B.ravel(), minlength=k)
    if np.any(deg[deg > 0] != 2):  # the boundary touches itself at a vertex
        return False
    if len(B) > WALK_MAX:
        A = sp.coo_matrix((np.ones(len(B)), (B[:, 0], B[:, 1])), shape=(k, k))
        _, lab = connected_components(A, directed=False)
        return len(np.unique(lab[deg > 0])) == 1
    # every boundary vertex ends two edges: walk from edge end to edge end around the loop of
    # edge 0 (end e of edge e // 2; its vertex's other end `partner[e]`); one loop if it
    # passes every edge
    s = np.argsort(B.ravel(), kind="stable")
    partner = np.empty(len(s), dtype=np.int64)
    partner[s[0::2]], partner[s[1::2]] = s[1::2], s[0::2]
    partner = partner.tolist()
    e, steps = partner[1], 1
    while e != 0:
        e = partner[e ^ 1]
        steps += 1
    return steps == len(B)


def triangle_chart(V, F):
    """Isometric UVs of one triangle, counter-clockwise: (3, 2) float64 (`triangle_charts`)."""
    UV = np.zeros((3, 2))
    UV[F[0]] = triangle_charts(V[F])[0]
    return UV


def triangle_charts(P):
    """Isometric UVs of many triangles at once, counter-clockwise, no solver needed.

    Corner 0 goes to the origin, corner 1 onto the positive u axis, corner 2 above it.

    Parameters
    ----------
    P : (m, 3, 3) float64
        Corner positions of each triangle (positive area).

    Returns
    -------
    (m, 3, 2) float64
        UV of each corner.
    """
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    l1 = np.sqrt((e1 * e1).sum(axis=1))
    x = e1 / l1[:, None]
    a = (e2 * x).sum(axis=1)
    h = e2 - a[:, None] * x
    UV = np.zeros((len(P), 3, 2))
    UV[:, 1, 0] = l1
    UV[:, 2, 0] = a
    UV[:, 2, 1] = np.sqrt((h * h).sum(axis=1))
    return UV


def bad_faces(UV, F):
    """Faces whose signed UV area is at most 1e-12 of the total (flipped or degenerate): (m,) bool."""
    a = signed_doublearea_2d(UV, F)
    return a <= 1e-12 * max(a.sum(), 1e-300)


def chart_stretch(V, F, UV):
    """Sander L2 stretch of a chart's map, normalized by its total areas (1 is isometric)."""
    s1, s2, area = face_singular_values(V, F, UV)
    a1, a2 = np.abs(s1), np.abs(s2)
    if np.any(a2 <= 0):
        return np.inf
    auv = np.sum(np.abs(signed_doublearea_2d(UV, F))) / 2
    w = area / area.sum()
    return float(np.sqrt(np.sum(w * (1 / a1 ** 2 + 1 / a2 ** 2) / 2)) * np.sqrt(auv / area.sum()))


def flatten_chart(V, Fl, flatten, max_stretch=np.inf, init=None):
    """Flatten a disk chart and check it.

    Parameters
    ----------
    V : (k, 3) float64
    Fl : (m, 3) int64
        Consistently oriented disk (from `disk_faces`).
    flatten : callable
        ``flatten(V, F) -> UV (k, 2)``, a registered method.
    max_stretch : float
        Bound on the chart's L2 stretch.
    init : (k, 2) float64, optional
        Starting map for iterative flatteners (passed as ``init=``).

    Returns
    -------
    UV : (k, 2) float64 or None
        Counter-clockwise, scaled so the UV area equals the 3D area; None when
        the solver failed or a triangle flipped (with "overlap" or "stretch"
        the map is returned: it is locally injective, a good start for the
        halves).
    status : str
        "ok", or what failed: "solver", "flipped", "overlap", "stretch".
    stretch : float
    """
    if len(Fl) == 1:
        return triangle_chart(V, Fl), "ok", 1.0
    try:
        with np.errstate(all="ignore"):
            UV = np.asarray(flatten(V, Fl) if init is None else flatten(V, Fl, init=init), dtype=np.float64)
    except (ProcessingError, ValueError, ArithmeticError, np.linalg.LinAlgError, RuntimeError):
        return None, "solver", np.inf
    if UV.shape != (len(V), 2) or not np.all(np.isfinite(UV)):
        return None, "solver", np.inf
    tot = signed_doublearea_2d(UV, Fl).sum()
    if tot < 0:  # a mirrored layout: reflect it back (the surface's own orientation)
        UV[:, 0] = -UV[:, 0]
        tot = -tot
    if tot <= 0 or bad_faces(UV, Fl).any():
        return None, "flipped", np.inf
    a3 = doublearea(V, Fl).sum()
    UV = (UV - UV.mean(axis=0)) * np.sqrt(a3 / tot)
    stretch = chart_stretch(V, Fl, UV)
    if not np.isfinite(stretch):
        return None, "flipped", stretch
    if boundary_self_intersections(UV, Fl, weld=False):
        return UV, "overlap", stretch
    if stretch > max_stretch:
        return UV, "stretch", stretch
    return UV, "ok", stretch
