"""Tutte's embedding: uniform (graph) weights with a fixed convex boundary."""

from ..operators import uniform_laplacian
from .common import fixed_boundary_map


def tutte(V, F, boundary="circle", boundary_uv=None, loop=None):
    """Tutte embedding.

    Each interior vertex is the average of its neighbours. With the boundary on a
    convex curve the map is bijective (Tutte 1963), but it does not reproduce a
    planar mesh.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    boundary : {"circle", "square"}

    Returns
    -------
    UV : (n, 2) float64
    """
    return fixed_boundary_map(uniform_laplacian(F, len(V)), V, F, boundary, boundary_uv, loop)
