"""Discrete harmonic map: cotangent weights with a fixed boundary."""

from ..operators.cotangent import cotangent_triplets
from ..solvers import FixedSolver
from .common import resolve_boundary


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
    loop, boundary_uv = resolve_boundary(V, F, boundary, boundary_uv, loop)
    # assemble the interior block of S directly (no full matrix to slice)
    return FixedSolver.from_triplets(len(V), *cotangent_triplets(V, F, half=True), loop, half=True).solve(boundary_uv)
