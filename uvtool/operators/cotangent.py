"""Cotangent weights and the cotangent stiffness matrix."""

import numpy as np
import scipy.sparse as sp



def cotangent_weights(V, F, with_doublearea=False):
    """Cotangent of the angle at each corner, (m, 3) float64.

    ``cot(a_i) = <e_j, e_k> / |e_j x e_k|`` with e_j, e_k the two edges leaving
    corner i (works in 2D and 3D). Degenerate faces get zero cotangents, so they
    contribute nothing. ``with_doublearea=True`` also returns twice the face areas
    (m,), computed on the way.
    """
    dots, dbl = corner_dots(V, F)
    cot = cotangents(dots, dbl)
    return (cot, dbl) if with_doublearea else cot


def cotangents(dots, dbl):
    """Corner cotangents (m, 3) from `corner_dots`' results; zero on degenerate faces."""
    return dots * np.divide(1.0, dbl, out=np.zeros_like(dbl), where=dbl > 0)[:, None]


def corner_dots(V, F):
    """Dot products of the two edges leaving each corner (m, 3), and twice the face areas (m,).

    The corner angle is ``atan2(doublearea, dot)`` and its cotangent ``dot / doublearea``.
    """
    # one contiguous array per coordinate: gathers and products on (m,) arrays run
    # about 3x faster than on (m, 3) rows with cross / einsum
    X = np.ascontiguousarray(np.asarray(V, dtype=np.float64).T)
    if len(X) == 2:
        X = np.vstack([X, np.zeros(X.shape[1])])
    f0, f1, f2 = (np.ascontiguousarray(F[:, k]) for k in range(3))
    a = [x[f2] - x[f1] for x in X]  # edges opposite corners 0, 1, 2
    b = [x[f0] - x[f2] for x in X]
    c = [x[f1] - x[f0] for x in X]
    cx = b[1] * c[2] - b[2] * c[1]
    cy = b[2] * c[0] - b[0] * c[2]
    cz = b[0] * c[1] - b[1] * c[0]
    dbl = np.sqrt(cx * cx + cy * cy + cz * cz)  # twice the area, the same |cross| at every corner
    dots = np.empty((len(F), 3))
    dots[:, 0] = -(b[0] * c[0] + b[1] * c[1] + b[2] * c[2])
    dots[:, 1] = -(c[0] * a[0] + c[1] * a[1] + c[2] * a[2])
    dots[:, 2] = -(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
    return dots, dbl


def corner_angles(V, F):
    """Angle at each corner of each face, (m, 3) float64 radians (atan2: exact near 0 and pi)."""
    dots, dbl = corner_dots(V, F)
    return np.arctan2(dbl[:, None], dots)


def cotangent_triplets(V, F, half=False):
    """COO triplets (rows, cols, vals) of the cotangent stiffness S, duplicates not summed.

    Both off-diagonal entries of each face edge, then the n diagonal entries;
    summing duplicates gives `cotangent_stiffness`. For callers that assemble a block of
    S directly (e.g. only the free unknowns of a constrained solve). ``half=True``
    lists each face edge once (the triplet (i, j) standing for (j, i) too, as
    `FixedSolver.from_triplets` takes with ``half=True``).
    """
    return triplets_from_weights(F, 0.5 * cotangent_weights(V, F), half)


def triplets_from_weights(F, C, half=False):
    """Laplacian triplets from per-corner weights C (m, 3), weighing each corner's opposite edge.

    ``S_ij = -sum C`` over the corners opposite edge ij, ``S_ii = -sum_j S_ij``; the
    layout of `cotangent_triplets` (the 3m half-edges i -> j of the faces first).
    """
    I = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    J = np.concatenate([F[:, 2], F[:, 0], F[:, 1]])
    W = np.concatenate([C[:, 0], C[:, 1], C[:, 2]])
    n = int(F.max()) + 1 if len(F) else 0
    diag = np.bincount(I, weights=W, minlength=n) + np.bincount(J, weights=W, minlength=n)
    d = np.arange(n)
    if half:
        return np.concatenate([I, d]), np.concatenate([J, d]), np.concatenate([-W, diag])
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
