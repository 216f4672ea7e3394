"""Discrete harmonic map: cotangent weights with a fixed boundary."""

from ..operators import cotangent_stiffness
from .common import fixed_boundary_map


def harmonic(V, F, boundary="circle", boundary_uv=None, loop=None):
    """Harmonic map: minimizes the Dirichlet energy ``u^T S u`` with the boundary fixed.

    Reproduces planar meshes (linear precision). With a convex boundary it is
    bijective when all cotangent weights are positive (Rado-Kneser-Choquet holds
    in the smooth case; negative weights on obtuse meshes can fold triangles).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    boundary : {"circle", "square"}
    boundary_uv : (k, 2) float64, optional
        Explicit boundary positions for `loop`.

    Returns
    -------
    UV : (n, 2) float64
    """
    return fixed_boundary_map(cotangent_stiffness(V, F), V, F, boundary, boundary_uv, loop)
