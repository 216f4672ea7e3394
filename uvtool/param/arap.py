"""As-rigid-as-possible parameterization (Liu, Zhang, Xu, Gotsman and Gortler 2008)."""

import numpy as np
import scipy.sparse as sp

from ..compiled import Loops
from ..geometry import assemble_scalar_stiffness, local_gradients
from ..geometry.jacobian import triplets_to_csr
from ..solvers import FixedSolver
from ..solvers.cholesky import DENSE_MAX
from ..topology import boundary_loops
from .conformal import default_pins
from .lscm import lscm

#: The compiled small-chart path (``_arapc.arap_small``, built from ``_arapc.c`` by setup.py): the
#: same dense computation for charts of at most `COMPILED_MAX` vertices, without the numpy call
#: overhead that dominates there (about 2 ms a chart); None where it was not built, and the
#: numpy path below whenever it declines a chart (`Loops`).
LOOPS = Loops("uvtool.param._arapc")
COMPILED_MAX = 160


def arap(V, F, iterations=100, tol=1e-6, init=None, info=None):
    """ARAP parameterization by local/global iteration.

    Local step: the rotation nearest to each face's Jacobian. Global step: the
    Poisson problem ``S u = sum_f A_f G_f R_f`` with the cotangent stiffness S,
    factored once (one vertex pinned against translation). Starts from LSCM (two far
    boundary vertices pinned).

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
    if LOOPS.enabled and n <= COMPILED_MAX:
        out = _compiled(V, F, iterations, tol, init)
        if out is not None:
            UV, energies = out
            if info is not None:
                info["iterations"] = len(energies)
                info["energy"] = energies
            return UV
    G, A = local_gradients(V, F)
    if init is None:
        # LSCM with its first pin choice only (its least-stretch pick of two is a second
        # solve): a start, which the iterations below take to the same rigid map
        loops = boundary_loops(F)
        UV = lscm(V, F, *default_pins(V, loops[0])) if loops else lscm(V, F)
    else:
        UV = np.array(init, dtype=np.float64)
    tiny = n <= DENSE_MAX + 1  # (a small chart's matrices dense: sparse set-up would cost more than the solves)
    r, c, w = assemble_scalar_stiffness(G, A, F, n)
    if tiny:
        S = np.zeros((n, n))
        np.add.at(S, (r, c), w)
    else:
        S = triplets_to_csr(r, c, w, (n, n))
    pin = np.array([F[0, 0]])
    area = float(A.sum())
    solver = FixedSolver(S, pin)
    # J = [[a, b], [c, d]] of every face is D @ UV with D = [Dx; Dy] (2m, n), Dx and Dy the hat-function
    # gradient components scattered to the corners; the right-hand side sum_f A_f G_f R_f is D^T @ (A R)
    m = len(F)
    rows = np.tile(np.arange(m), 3)
    cols = F.T.ravel()
    dv = np.concatenate([G[:, :, 0].T.ravel(), G[:, :, 1].T.ravel()])
    dr, dc = np.concatenate([rows, rows + m]), np.concatenate([cols, cols])
    if tiny:
        D = np.zeros((2 * m, n))
        np.add.at(D, (dr, dc), dv)
        DT = D.T.copy()
    else:
        D = sp.csr_matrix((dv, (dr, dc)), shape=(2 * m, n))
        DT = D.T.tocsr()
    energies = []
    for _ in range(iterations):
        J = D @ UV
        a, c = J[:m, 0], J[:m, 1]
        b, d = J[m:, 0], J[m:, 1]
        # nearest rotation [[cs, -sn], [sn, cs]]: the similarity part of J, normalized
        x, y = a + d, c - b
        r = np.hypot(x, y)
        ok = r > 0
        cs = np.where(ok, x / np.where(ok, r, 1.0), 1.0)
        sn = np.where(ok, y / np.where(ok, r, 1.0), 0.0)
        energies.append(float(np.sum(A * ((a - cs) ** 2 + (b + sn) ** 2 + (c - sn) ** 2 + (d - cs) ** 2))))
        if energies[-1] <= 1e-12 * area:  # already an isometry (a developable input)
            break
        if len(energies) > 1 and energies[-2] - energies[-1] <= tol * energies[-2]:
            break
        Acs, Asn = A * cs, A * sn
        rhs = DT @ np.concatenate([np.stack([Acs, Asn], axis=1), np.stack([-Asn, Acs], axis=1)])
        UV = solver.solve(UV[pin], c=-rhs)
    if info is not None:
        info["iterations"] = len(energies)
        info["energy"] = energies
    return UV


def _compiled(V, F, iterations, tol, init):
    """`arap` by ``_arapc.arap_small``: (UV, energies), or None where it declines the chart (not
    one simple boundary loop without a start, a system that is not positive definite)."""
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        return None
    if init is not None:
        init = np.ascontiguousarray(init, dtype=np.float64)
        if init.shape != (len(V), 2):
            return None
    out = LOOPS.native.arap_small(V, F, int(iterations), float(tol), init)
    if out is None:
        return None
    return np.frombuffer(out[0], dtype=np.float64).reshape(len(V), 2), out[1]
