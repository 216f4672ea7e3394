"""Boundary loops."""

import numpy as np

from .edges import boundary_edges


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
    B = boundary_edges(F)
    if len(B) == 0:
        return []
    src = B[:, 0]  # sorted: boundary_edges returns row-major order
    if np.any(src[1:] == src[:-1]):
        _, counts = np.unique(src, return_counts=True)
        raise ValueError(f"{int(np.sum(counts > 1))} boundary vertices are pinch points")
    n = int(max(src.max(), B[:, 1].max())) + 1
    nxt = np.full(n, -1, dtype=np.int64)
    nxt[src] = B[:, 1]
    nxt_list = nxt.tolist()  # plain ints: the pointer walk below is a tight Python loop
    visited = np.zeros(n, dtype=bool)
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
    loops.sort(key=lambda L: (-len(L), int(L[0])))
    return loops
