"""Boundary loops."""

import numpy as np
import scipy.sparse as sp

from .edges import boundary_edges


#: from this many boundary edges on (and for at most `SEARCH_MAX_LOOPS` loops), loops are
#: ordered by scipy's compiled depth-first search instead of a Python pointer walk (faster on
#: long loops, slower on short ones).
LONG_BOUNDARY = 2000
SEARCH_MAX_LOOPS = 32


def boundary_loops(F):
    """Ordered boundary loops of an edge-manifold, consistently oriented mesh.

    Each loop follows the faces' orientation (the surface lies to its left), and
    starts at its smallest vertex index so the result is deterministic. Loops are
    sorted longest first.

    Parameters
    ----------
    F : (m, 3) int64

    Returns
    -------
    list of (k,) int64 arrays

    Raises
    ------
    ValueError
        If a boundary vertex has more than one outgoing boundary edge (a pinch
        vertex), where loops are ambiguous.
    """
    return loops_from_edges(boundary_edges(F))


def loops_from_edges(B):
    """`boundary_loops` from the directed boundary half-edges B (b, 2), in row-major order."""
    if len(B) == 0:
        return []
    src = B[:, 0]  # sorted: boundary_edges returns row-major order
    if np.any(src[1:] == src[:-1]):
        _, counts = np.unique(src, return_counts=True)
        raise ValueError(f"{int(np.sum(counts > 1))} boundary vertices are pinch points")
    loops = ordered_by_search(src, B[:, 1]) if len(src) >= LONG_BOUNDARY else None
    if loops is None:
        loops = _walk(src, B[:, 1])
    loops.sort(key=lambda L: (-len(L), int(L[0])))
    return loops


def _walk(src, dst):
    """Loops by following the pointers src -> dst in Python, each from its smallest vertex."""
    nxt = np.full(int(max(src.max(), dst.max())) + 1, -1, dtype=np.int64)
    nxt[src] = dst
    nxt_list = nxt.tolist()  # plain ints: the pointer walk below is a tight Python loop
    visited = np.zeros(len(nxt), dtype=bool)
    loops = []
    for start in np.sort(src).tolist():
        if visited[start]:
            continue
        loop = [start]
        v = nxt_list[start]
        while v != start:
            if v < 0 or len(loop) > len(src):
                raise ValueError("boundary edges do not form closed loops")
            loop.append(v)
            v = nxt_list[v]
        arr = np.array(loop, dtype=np.int64)
        if visited[arr].any():
            raise ValueError("boundary edges do not form closed loops")
        visited[arr] = True
        loops.append(arr)
    return loops


def ordered_by_search(src, dst):
    """The same loops by depth-first search of the boundary graph; None for many loops.

    ``src`` sorted and unique. Each vertex must be entered exactly once (every edge
    then lies on a closed loop); a depth-first search from a loop's smallest vertex
    visits it in loop order.
    """
    from scipy.sparse.csgraph import connected_components, depth_first_order

    k = len(src)
    local = np.full(int(max(src.max(), dst.max())) + 1, -1, dtype=np.int64)
    local[src] = np.arange(k)
    succ = local[dst]
    if np.any(succ < 0) or np.any(np.bincount(succ, minlength=k) != 1):
        raise ValueError("boundary edges do not form closed loops")
    G = sp.csr_matrix((np.ones(k), (np.arange(k), succ)), shape=(k, k))
    n_loops, label = connected_components(G, directed=True, connection="weak")
    if n_loops > SEARCH_MAX_LOOPS:
        return None
    starts = np.unique(label, return_index=True)[1]  # first in vertex order: the smallest vertex
    return [src[depth_first_order(G, s, directed=True, return_predecessors=False)] for s in starts]
