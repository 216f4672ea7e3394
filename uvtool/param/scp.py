"""Spectral conformal parameterization (Mullen, Tong, Alliez and Desbrun 2008)."""

import numpy as np
import scipy.sparse as sp

from ..errors import ProcessingError
from ..operators.geometry import signed_doublearea_2d
from ..solvers import SPDSolver
from ..topology import boundary_loops
from .conformal import conformal_energy_matrix


def boundary_mass(V, loop, n):
    """Diagonal boundary mass for x = [u; v]: half the adjacent boundary edge lengths, (2n, 2n)."""
    P = V[loop]
    seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    w = 0.5 * (seg + np.roll(seg, 1))
    d = np.zeros(n)
    d[loop] = w
    return sp.diags(np.concatenate([d, d])).tocsr()


def scp(V, F, iterations=200, tol=1e-10):
    """Spectral conformal parameterization.

    The map minimizing the conformal energy ``x^T Q x`` subject to ``x^T B x = 1``
    and zero B-weighted mean, B the boundary mass: the generalized eigenvector
    of ``Q x = lambda B x`` with the smallest non-zero eigenvalue. No pins, so
    the result does not depend on an arbitrary choice of vertices. Computed by
    inverse iteration with one Cholesky factorization of ``Q + eps B`` (the shift
    changes the eigenvalues, not the eigenvectors).

    Parameters
    ----------
    iterations : int
        Maximum inverse iterations.
    tol : float
        Stop when the Rayleigh quotient changes by less than this (relative), or
        the normalized iterate turns by less than this (1 - cos).

    Returns
    -------
    UV : (n, 2) float64
    """
    n = len(V)
    loop = boundary_loops(F)[0]
    Q = conformal_energy_matrix(V, F)
    B = boundary_mass(V, loop, n)
    bdiag = B.diagonal()
    eps = 1e-8 * Q.diagonal().mean() / bdiag[bdiag > 0].mean()
    solver = SPDSolver(Q + eps * B)
    e = [np.r_[np.ones(n), np.zeros(n)], np.r_[np.zeros(n), np.ones(n)]]

    def project(y):
        for ek in e:  # B-orthogonal to the translations
            y = y - (ek @ (bdiag * y)) / (ek @ (bdiag * ek)) * ek
        return y / np.sqrt(y @ (bdiag * y))

    # Start from a projection onto the mesh's two principal directions, oriented
    # like the faces: a mirrored start can be B-orthogonal to the conformal
    # eigenvectors (exactly so for a planar disk), and inverse iteration would miss them.
    C = V - V.mean(axis=0)
    _, _, Wt = np.linalg.svd(C[::max(1, n // 5000)], full_matrices=False)
    u, v = C @ Wt[0], C @ Wt[1]
    if signed_doublearea_2d(np.stack([u, v], axis=1), F).sum() < 0:
        v = -v
    x = project(np.concatenate([u, v]))
    lam = x @ (Q @ x)
    for _ in range(iterations):
        x_old = x
        x = project(solver.solve(bdiag * x))
        new = x @ (Q @ x)
        # converged when the Rayleigh quotient settles or the B-unit vector stops
        # turning (near-planar inputs have lambda ~ 0, where a relative test never ends)
        cos = abs(x @ (bdiag * x_old))
        done = abs(new - lam) <= tol * max(abs(new), 1e-300) or 1.0 - cos <= tol
        lam = new
        if done:
            break
    if not np.all(np.isfinite(x)):
        raise ProcessingError("spectral conformal map did not converge")
    return np.stack([x[:n], x[n:]], axis=1)
