"""Cotangent weights and the cotangent stiffness matrix."""

import numpy as np
import scipy.sparse as sp



def cotangent_weights(V, F):
    """Cotangent of the angle at each corner, (m, 3) float64.

    ``cot(a_i) = <e_j, e_k> / |e_j x e_k|`` with e_j, e_k the two edges leaving
    corner i (works in 2D and 3D). Degenerate faces get zero cotangents, so they
    contribute nothing.
    """
    V = np.asarray(V, dtype=np.float64)
    if V.shape[1] == 2:
        V = np.hstack([V, np.zeros((len(V), 1))])
    P0, P1, P2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    a, b, c = P2 - P1, P0 - P2, P1 - P0  # edges opposite corners 0, 1, 2
    dbl = np.linalg.norm(np.cross(c, -b), axis=1)  # twice the area, the same |cross| at every corner
    dots = np.stack([-np.einsum("ij,ij->i", b, c), -np.einsum("ij,ij->i", c, a),
                     -np.einsum("ij,ij->i", a, b)], axis=1)
    return np.divide(dots, dbl[:, None], out=np.zeros_like(dots), where=dbl[:, None] > 0)


def cotangent_triplets(V, F):
    """COO triplets (rows, cols, vals) of the cotangent stiffness S, duplicates not summed.

    Both off-diagonal entries of each face edge, then the n diagonal entries;
    summing duplicates gives `cotangent_stiffness`. For callers that assemble a block of
    S directly (e.g. only the free unknowns of a constrained solve).
    """
    C = 0.5 * cotangent_weights(V, F)
    # corner i's cotangent weighs the opposite edge (j, k)
    I = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    J = np.concatenate([F[:, 2], F[:, 0], F[:, 1]])
    W = np.concatenate([C[:, 0], C[:, 1], C[:, 2]])
    n = int(F.max()) + 1 if len(F) else 0
    diag = np.bincount(I, weights=W, minlength=n) + np.bincount(J, weights=W, minlength=n)
    d = np.arange(n)
    return np.concatenate([I, J, d]), np.concatenate([J, I, d]), np.concatenate([-W, -W, diag])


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
    rows, cols, vals = cotangent_triplets(V, F)
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
