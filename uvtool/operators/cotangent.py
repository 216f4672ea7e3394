"""Cotangent weights and the cotangent stiffness matrix."""

import numpy as np
import scipy.sparse as sp

from .geometry import doublearea, edge_lengths


def cotangent_weights(V, F):
    """Cotangent of the angle at each corner, (m, 3) float64.

    Computed from edge lengths (works in 2D and 3D): cot(a_i) = (l_j^2 + l_k^2 - l_i^2) / (4 A).
    Degenerate faces get zero cotangents, so they contribute nothing.
    """
    L = edge_lengths(V, F)
    L2 = L * L
    dblA = doublearea(V, F)
    num = np.stack([L2[:, 1] + L2[:, 2] - L2[:, 0],
                    L2[:, 2] + L2[:, 0] - L2[:, 1],
                    L2[:, 0] + L2[:, 1] - L2[:, 2]], axis=1)
    denom = 2.0 * dblA[:, None]
    return np.divide(num, denom, out=np.zeros_like(num), where=denom > 0)


def cotangent_stiffness(V, F, n=None):
    """Cotangent stiffness matrix S (the notes' S), positive semi-definite.

    ``u^T S u = sum_faces area * |grad u|^2`` (twice the Dirichlet energy), so
    ``S_ij = -(cot a_ij + cot b_ij) / 2`` for an edge ij and ``S_ii = -sum_j S_ij``.
    Weak (integrated) operator; constants are in its kernel. This is the
    negative of libigl's ``cotmatrix``.

    Parameters
    ----------
    V : (n, 2|3) float64
    F : (m, 3) int64
    n : int, optional
        Number of vertices (defaults to ``len(V)``).

    Returns
    -------
    S : (n, n) scipy.sparse.csr_matrix, symmetric
    """
    n = len(V) if n is None else n
    C = 0.5 * cotangent_weights(V, F)
    # corner i's cotangent weighs the opposite edge (j, k)
    I = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    J = np.concatenate([F[:, 2], F[:, 0], F[:, 1]])
    W = np.concatenate([C[:, 0], C[:, 1], C[:, 2]])
    # one COO pass: both off-diagonal entries of each edge, and its share of both diagonals
    rows = np.concatenate([I, J, I, J])
    cols = np.concatenate([J, I, I, J])
    vals = np.concatenate([-W, -W, W, W])
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
