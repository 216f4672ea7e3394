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
    nxt = {}
    src, counts = np.unique(B[:, 0], return_counts=True)
    if np.any(counts > 1):
        raise ValueError(f"{int(np.sum(counts > 1))} boundary vertices are pinch points")
    order = np.argsort(B[:, 0])
    succ_src = B[order, 0]
    succ_dst = B[order, 1]
    nxt = dict(zip(succ_src.tolist(), succ_dst.tolist()))
    visited = set()
    loops = []
    for start in succ_src.tolist():
        if start in visited:
            continue
        loop = [start]
        visited.add(start)
        v = nxt[start]
        while v != start:
            if v in visited or v not in nxt:
                raise ValueError("boundary edges do not form closed loops")
            loop.append(v)
            visited.add(v)
            v = nxt[v]
        loops.append(np.array(loop, dtype=np.int64))
    loops.sort(key=lambda L: (-len(L), int(L[0])))
    return loops
