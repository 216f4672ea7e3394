"""As-rigid-as-possible parameterization (Liu, Zhang, Xu, Gotsman and Gortler 2008)."""

import numpy as np

from ..geometry import assemble_rhs, assemble_scalar_stiffness, closest_rotations, jacobians, local_gradients
from ..geometry.jacobian import triplets_to_csr
from ..solvers import FixedSolver
from .lscm import lscm


def arap_energy(J, R, A):
    """``sum_f A_f |J_f - R_f|_F^2``."""
    return float(np.sum(A * np.sum((J - R) ** 2, axis=(1, 2))))


def arap(V, F, iterations=100, tol=1e-6, init=None, info=None):
    """ARAP parameterization by local/global iteration.

    Local step: the rotation nearest to each face's Jacobian. Global step: the
    Poisson problem ``S u = sum_f A_f G_f R_f`` with the cotangent stiffness S,
    factored once (one vertex pinned against translation). Starts from LSCM.

    Parameters
    ----------
    iterations : int
        Maximum local/global iterations.
    tol : float
        Stop when the energy drops by less than this fraction (or is below
        1e-12 of the area: an isometry).
    init : (n, 2) float64, optional
    info : dict, optional
        Filled with ``iterations`` and ``energy`` (per iteration).

    Returns
    -------
    UV : (n, 2) float64
    """
    n = len(V)
    G, A = local_gradients(V, F)
    UV = lscm(V, F) if init is None else np.array(init, dtype=np.float64)
    S = triplets_to_csr(*assemble_scalar_stiffness(G, A, F, n), (n, n))
    pin = np.array([F[0, 0]])
    area = float(A.sum())
    solver = FixedSolver(S, pin)
    energies = []
    for _ in range(iterations):
        J = jacobians(G, UV, F)
        R = closest_rotations(J)
        energies.append(arap_energy(J, R, A))
        if energies[-1] <= 1e-12 * area:  # already an isometry (a developable input)
            break
        if len(energies) > 1 and energies[-2] - energies[-1] <= tol * energies[-2]:
            break
        UV = solver.solve(UV[pin], c=-assemble_rhs(G, R, A, F, n))
    if info is not None:
        info["iterations"] = len(energies)
        info["energy"] = energies
    return UV

