"""Discrete conformal parameterization with natural boundary (Desbrun, Meyer and Alliez 2002)."""

import numpy as np
import scipy.sparse as sp

from ..operators import cotangent_stiffness
from ..topology import boundary_edges
from .conformal import hermitian, solve_pinned


def dcp_matrix(V, F):
    """Hermitian matrix of Desbrun's conformal energy ``E_D - A``, as ``1/2 z^H H z``, z = u + iv.

    ``E_D = 1/2 (u^T S u + v^T S v)`` is the Dirichlet energy (cotangent stiffness
    S) and ``A = 1/2 sum_(i->j on the boundary) (u_i v_j - u_j v_i)`` the signed
    area of the image, a term that lives on the boundary only. Its minimizers
    satisfy Desbrun et al.'s natural conformal boundary conditions. The same
    quadratic form as LSCM's, assembled from different pieces (and, like it, solved
    in complex form: `conformal.hermitian`).

    Returns
    -------
    H : (n, n) scipy.sparse.csr_matrix, complex128
    """
    n = len(V)
    S = cotangent_stiffness(V, F)
    B = boundary_edges(F)
    # area form u^T C v: C_ij = 1/2 and C_ji = -1/2 for each boundary half-edge i -> j
    C = sp.coo_matrix((np.full(len(B), 0.5), (B[:, 0], B[:, 1])), shape=(n, n))
    C = (C - C.T).tocsr()
    return hermitian(S, -C)


def dcp(V, F, pins=None, pin_uv=None):
    """Discrete conformal parameterization with natural boundary conditions.

    Minimizes the Dirichlet energy minus the image area (cotangent formulation)
    with two pinned vertices. Desbrun et al. show this is the same minimizer as
    LSCM; it is assembled independently here (cotangent weights plus boundary
    terms), and the tests check the two agree.

    Returns
    -------
    UV : (n, 2) float64
    """
    return solve_pinned(dcp_matrix(V, F), V, F, pins, pin_uv)
