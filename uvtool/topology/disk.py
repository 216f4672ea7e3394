"""Checking that a mesh is a single topological disk, the input `unwrap` flattens."""

import numpy as np

from ..errors import TopologyError
from .boundary import boundary_loops
from .components import connected_components, euler_characteristic
from .edges import edge_face_counts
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
    counts, E = edge_face_counts(F)
    nm = int(np.sum(counts > 2))
    if nm:
        raise TopologyError(f"not edge-manifold: {nm} edges are shared by more than two faces; {_ATLAS}", path)
    ncomp, _ = connected_components(F)
    if ncomp != 1:
        raise TopologyError(f"{ncomp} connected components; {_ATLAS}", path)
    # cheap counts first (closed meshes and holes are common atlas inputs); orientation last
    chi = euler_characteristic(F)
    if not np.any(counts == 1):
        raise TopologyError(f"closed surface (genus {(2 - chi) / 2:g}) with no boundary to flatten; {_ATLAS}", path)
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
