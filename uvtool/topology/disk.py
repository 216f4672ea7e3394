"""Checking that a mesh is a single topological disk, the input `unwrap` flattens."""

import numpy as np

from ..errors import TopologyError
from .boundary import boundary_loops
from .adjacency import sorted_half_edges
from .orientation import orient_faces

_ATLAS = "not a single disk (uvtool unwrap makes an atlas of it)"


def check_disk(F, path=None):
    """Validate that F is one edge-manifold, orientable disk; orient it consistently.

    Parameters
    ----------
    F : (m, 3) int64

    Returns
    -------
    F_oriented : (m, 3) int64
        Faces with a consistent orientation (the first face's winding is kept).
    info : dict
        ``boundary_loops``, ``boundary_vertices``, ``euler_characteristic``,
        ``genus``, ``components``, and ``reoriented_faces`` (ids of faces flipped).

    Raises
    ------
    TopologyError
        With a message saying what the mesh is instead.
    """
    F = np.asarray(F, dtype=np.int64)
    counts, fa, fb, consistent = _edge_pairs(F)
    nm = int(np.sum(counts > 2))
    if nm:
        raise TopologyError(f"not edge-manifold: {nm} edges are shared by more than two faces; {_ATLAS}", path)
    ncomp = _components(len(F), fa, fb)
    if ncomp != 1:
        raise TopologyError(f"{ncomp} connected components; {_ATLAS}", path)
    # cheap counts first (closed meshes and holes are common atlas inputs); orientation last
    chi = int(np.count_nonzero(np.bincount(F.ravel()))) - len(counts) + len(F)
    if not np.any(counts == 1):
        raise TopologyError(f"closed surface (genus {(2 - chi) / 2:g}) with no boundary to flatten; {_ATLAS}", path)
    if consistent.all():  # (nearly every file): no search, nothing to flip
        F2, flipped, orientable = F, np.zeros(len(F), dtype=bool), True
    else:
        F2, flipped, orientable = orient_faces(F)
    if not orientable:
        raise TopologyError(f"not orientable (like a Moebius strip); {_ATLAS}", path)
    try:
        loops = boundary_loops(F2)
    except ValueError as exc:
        raise TopologyError(f"boundary is not a simple loop ({exc}); {_ATLAS}", path) from None
    b = len(loops)
    genus = (2 - chi - b) / 2
    if b > 1:
        raise TopologyError(f"{b} boundary loops (a disk has one); {_ATLAS}", path)
    if chi != 1:
        raise TopologyError(f"one boundary loop but genus {genus:g} (Euler characteristic {chi}); {_ATLAS}", path)
    return F2, {
        "components": 1,
        "boundary_loops": 1,
        "boundary_vertices": int(len(loops[0])),
        "euler_characteristic": int(chi),
        "genus": 0,
        "reoriented_faces": np.flatnonzero(flipped),
    }


def _edge_pairs(F):
    """Faces per undirected edge, and the face pairs of the two-face edges, from one sort.

    Returns
    -------
    counts : (e,) int64
        Faces of each edge (repeated corners of a degenerate face count as no edge).
    fa, fb : (p,) int64
        The two faces of each edge used twice (different faces).
    consistent : (p,) bool
        Whether the two run the edge in opposite directions (their windings agree).
    """
    H, face, _, order, sk = sorted_half_edges(F)
    first = np.flatnonzero(np.r_[True, sk[1:] != sk[:-1]])
    counts = np.diff(np.r_[first, len(sk)])
    two = first[counts == 2]
    a, b = order[two], order[two + 1]
    fa, fb = face[a], face[b]
    consistent = H[a, 0] == H[b, 1]
    other = fa != fb
    return counts, fa[other], fb[other], consistent[other]


def _components(m, fa, fb):
    """Number of edge-connected components of m faces with adjacent pairs (fa, fb)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    A = sp.coo_matrix((np.ones(len(fa), dtype=np.int8), (fa, fb)), shape=(m, m))
    return int(connected_components(A, directed=False)[0])
