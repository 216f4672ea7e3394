"""Jacobians of piecewise-linear maps from a triangle mesh to the plane."""

import numpy as np
import scipy.sparse as sp

from .measures import face_frames


def local_gradients(V, F):
    """Gradients of the three hat functions of each face, in the face's own 2D frame.

    Parameters
    ----------
    V : (n, 2|3) float64
    F : (m, 3) int64

    Returns
    -------
    G : (m, 3, 2) float64
        ``G[f, k]`` is the gradient of corner k's hat function (units 1/length).
        Degenerate faces get zeros.
    area : (m,) float64
        Face areas.
    """
    X = face_frames(V, F)
    # the frame puts corner 0 at the origin: columns of D are the edges from corner 0
    a, b = X[:, 1, 0], X[:, 2, 0]
    c = X[:, 2, 1]
    det = a * c  # = twice the area
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=det > 0)
    # inverse of D = [[a, b], [0, c]]: [[c, -b], [0, a]] / det; rows give grads of corners 1, 2
    G = np.zeros((len(F), 3, 2))
    G[:, 1, 0] = c * inv
    G[:, 1, 1] = -b * inv
    G[:, 2, 1] = a * inv
    G[:, 0] = -(G[:, 1] + G[:, 2])
    return G, 0.5 * det


def jacobians(G, UV, F):
    """Per-face Jacobian of the map to UV, (m, 2, 2): ``J[f] = sum_k UV[F[f,k]] G[f,k]^T``."""
    J = np.empty((len(F), 2, 2))
    f0, f1, f2 = F[:, 0], F[:, 1], F[:, 2]
    for r in (0, 1):
        # one coordinate at a time, corners written out: 5x faster than sums over (m, 3, 2) gathers
        x = np.ascontiguousarray(UV[:, r])
        a, b, c = x[f0], x[f1], x[f2]
        for k in (0, 1):
            J[:, r, k] = a * G[:, 0, k] + b * G[:, 1, k] + c * G[:, 2, k]
    return J


def singular_values_2x2(J):
    """Signed singular values of 2x2 matrices: s1 >= |s2|, s2 < 0 where det J < 0.

    Parameters
    ----------
    J : (m, 2, 2)

    Returns
    -------
    s1, s2 : (m,) float64
    """
    a, b, c, d = J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1]
    # J = similarity [[E,-H],[H,E]] + anti-similarity [[F,G],[G,-F]]
    E, Fh, Gh, H = (a + d) / 2, (a - d) / 2, (c + b) / 2, (c - b) / 2
    Q, R = np.hypot(E, H), np.hypot(Fh, Gh)
    return Q + R, Q - R


def svd_2x2(J):
    """Signed SVD of 2x2 matrices, ``J = U diag(s) Vt`` with U, Vt rotations.

    ``s[:, 0] >= |s[:, 1]|``; ``s[:, 1] < 0`` exactly where ``det J < 0``.

    Returns
    -------
    U : (m, 2, 2), s : (m, 2), Vt : (m, 2, 2)
    """
    a, b, c, d = J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1]
    E, Fh, Gh, H = (a + d) / 2, (a - d) / 2, (c + b) / 2, (c - b) / 2
    Q, R = np.hypot(E, H), np.hypot(Fh, Gh)
    a1, a2 = np.arctan2(Gh, Fh), np.arctan2(H, E)
    theta, phi = (a2 + a1) / 2, (a2 - a1) / 2
    U = _rot(theta)
    Vt = _rot(phi)
    return U, np.stack([Q + R, Q - R], axis=1), Vt


def _rot(angle):
    c, s = np.cos(angle), np.sin(angle)
    R = np.empty(angle.shape + (2, 2))
    R[..., 0, 0] = c
    R[..., 0, 1] = -s
    R[..., 1, 0] = s
    R[..., 1, 1] = c
    return R


def closest_rotations(J):
    """Rotation nearest to each J in the Frobenius norm (the ARAP local step), (m, 2, 2).

    In 2D it is the rotation by ``atan2(J10 - J01, J00 + J11)``: the rotation part of
    J's similarity component.
    """
    return _rot(np.arctan2(J[:, 1, 0] - J[:, 0, 1], J[:, 0, 0] + J[:, 1, 1]))


def gram(G):
    """Per-face Gram matrices ``G_f G_f^T`` of the hat-function gradients, (m, 3, 3).

    Written as two broadcast products: several times faster than the equivalent einsum.
    """
    g0, g1 = G[:, :, 0], G[:, :, 1]
    return g0[:, :, None] * g0[:, None, :] + g1[:, :, None] * g1[:, None, :]


def assemble_scalar_stiffness(G, w, F, n):
    """Assemble ``sum_f w_f * G_f G_f^T`` into an (n, n) matrix (COO triplets summed).

    With ``w`` the face areas this is the cotangent stiffness S of the notes.
    Returns (rows, cols, vals) triplets so callers can place blocks themselves.
    """
    K = gram(G) * w[:, None, None]
    rows = np.repeat(F, 3, axis=1).ravel()
    cols = np.tile(F, (1, 3)).ravel()
    return rows, cols, K.ravel()


def triplets_to_csr(rows, cols, vals, shape):
    """Sum COO triplets into a csr matrix."""
    return sp.coo_matrix((vals, (rows, cols)), shape=shape).tocsr()
