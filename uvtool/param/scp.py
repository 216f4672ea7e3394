"""Spectral conformal parameterization (Mullen, Tong, Alliez and Desbrun 2008)."""

import numpy as np
import scipy.sparse as sp

from ..errors import ProcessingError
from ..geometry.measures import signed_doublearea_2d
from ..solvers import SPDSolver
from ..topology import boundary_loops
from .conformal import conformal_energy_matrix


def boundary_mass(V, loop, n):
    """Boundary mass: half the adjacent boundary edge lengths at each boundary vertex, (n,).

    The diagonal of B in ``z^H B z`` (z = u + iv), the same weight for u and v.
    """
    P = V[loop]
    seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    d = np.zeros(n)
    d[loop] = 0.5 * (seg + np.roll(seg, 1))
    return d


def scp(V, F, iterations=200, tol=1e-10):
    """Spectral conformal parameterization.

    The map minimizing the conformal energy ``z^H H z`` (z = u + iv) subject to
    ``z^H B z = 1`` and zero B-weighted mean, B the boundary mass: the generalized
    eigenvector of ``H z = lambda B z`` with the smallest non-zero eigenvalue. No pins,
    so the result does not depend on an arbitrary choice of vertices. Computed by
    inverse iteration with one Cholesky factorization of ``H + eps B`` (the shift
    changes the eigenvalues, not the eigenvectors), in the complex form of the
    conformal energy (the same iterates as the real 2n form, half the unknowns).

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
    H = conformal_energy_matrix(V, F)
    b = boundary_mass(V, loop, n)
    eps = 1e-8 * H.diagonal().real.mean() / b[b > 0].mean()
    solver = SPDSolver(H + eps * sp.diags(b))

    def dot(y, z):  # the real inner product of [u; v] vectors, B-weighted
        return float(np.real(np.vdot(y, b * z)))

    def project(z):
        z = z - np.sum(b * z) / b.sum()  # B-orthogonal to the translations
        return z / np.sqrt(dot(z, z))

    # Start from a projection onto the mesh's two principal directions, oriented
    # like the faces: a mirrored start can be B-orthogonal to the conformal
    # eigenvectors (exactly so for a planar disk), and inverse iteration would miss them.
    C = V - V.mean(axis=0)
    _, _, Wt = np.linalg.svd(C[::max(1, n // 5000)], full_matrices=False)
    u, v = C @ Wt[0], C @ Wt[1]
    if signed_doublearea_2d(np.stack([u, v], axis=1), F).sum() < 0:
        v = -v
    z = project(u + 1j * v)
    lam = float(np.real(np.vdot(z, H @ z)))
    for _ in range(iterations):
        z_old = z
        z = project(solver.solve(b * z))
        new = float(np.real(np.vdot(z, H @ z)))
        # converged when the Rayleigh quotient settles or the B-unit vector stops
        # turning (near-planar inputs have lambda ~ 0, where a relative test never ends)
        cos = abs(dot(z, z_old))
        done = abs(new - lam) <= tol * max(abs(new), 1e-300) or 1.0 - cos <= tol
        lam = new
        if done:
            break
    if not np.all(np.isfinite(z)):
        raise ProcessingError("spectral conformal map did not converge")
    return np.stack([z.real, z.imag], axis=1)
