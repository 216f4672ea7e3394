"""Discrete harmonic map: cotangent weights with a fixed boundary."""

import numpy as np

from ..operators.cotangent import cotangent_edge_weights, edge_triplets
from ..solvers import FixedSolver
from ..topology import boundary_half_edges, loops_from_edges
from .boundary import SHAPES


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
    # one sort of the edge keys serves the cotangent weights per edge and the boundary
    E, w, he_to_edge = cotangent_edge_weights(V, F)
    if loop is None:
        loops = loops_from_edges(boundary_half_edges(F, he_to_edge, len(E)))
        if not loops:
            raise ValueError("mesh has no boundary")
        loop = loops[0]
    loop = np.asarray(loop, dtype=np.int64)
    if boundary_uv is None:
        boundary_uv = SHAPES[boundary](V, loop)
    # assemble the interior block of S directly (no full matrix to slice)
    solver = FixedSolver.from_triplets(len(V), *edge_triplets(E, w, len(V)), loop, half=True)
    return solver.solve(np.asarray(boundary_uv, dtype=np.float64))
