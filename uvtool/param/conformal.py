"""The conformal energy matrix shared by LSCM and SCP, and pinning helpers."""

import numpy as np
import scipy.sparse as sp

from ..geometry import local_gradients
from ..solvers import FixedSolver


def conformal_energy_matrix(V, F):
    """Matrix Q of the least squares conformal energy, ``E_C = 1/2 x^T Q x``.

    ``x = [u; v]`` (2n,). Per face (Levy et al. 2002), with the gradients in the
    face's own frame, ``E_C = 1/2 sum_f A_f ((u_x - v_y)^2 + (u_y + v_x)^2)``: the
    squared violation of the Cauchy-Riemann equations. Q is symmetric positive
    semi-definite; its kernel holds the translations (and, for degenerate inputs,
    more).

    Returns
    -------
    Q : (2n, 2n) scipy.sparse.csr_matrix
    """
    n = len(V)
    G, A = local_gradients(V, F)
    a, b = G[:, :, 0], G[:, :, 1]  # (m, 3)

    def outer(p, q):
        return np.einsum("fk,fl->fkl", p, q) * A[:, None, None]

    R = np.repeat(F, 3, axis=1).ravel()
    C = np.tile(F, (1, 3)).ravel()
    D = sp.coo_matrix(((outer(a, a) + outer(b, b)).ravel(), (R, C)), shape=(n, n)).tocsr()
    X = sp.coo_matrix(((outer(b, a) - outer(a, b)).ravel(), (R, C)), shape=(n, n)).tocsr()
    # Each interior edge's two faces contribute +-1/2 and cancel exactly in exact
    # arithmetic (the image area lives on the boundary); drop the round-off left
    # over so u and v couple only at the boundary, which keeps the factor sparse.
    X.data[np.abs(X.data) < 1e-8] = 0.0
    X.eliminate_zeros()
    return sp.bmat([[D, X], [X.T, D]], format="csr")


def solve_pinned(Q, V, F, pins=None, pin_uv=None):
    """Minimize ``1/2 x^T Q x`` (x = [u; v]) with vertices pinned; returns UV (n, 2).

    Defaults: two far-apart boundary vertices placed on the u axis at their 3D
    distance (`default_pins`), which removes the similarity null space of the
    conformal energy without biasing its shape.
    """
    n = len(V)
    if pins is None:
        from ..topology import boundary_loops

        pins, default_uv = default_pins(V, boundary_loops(F)[0])
        pin_uv = default_uv if pin_uv is None else pin_uv
    pins = np.asarray(pins, dtype=np.int64)
    pin_uv = np.asarray(pin_uv, dtype=np.float64)
    known = np.concatenate([pins, pins + n])
    x = FixedSolver(Q, known).solve(np.concatenate([pin_uv[:, 0], pin_uv[:, 1]]))
    return np.stack([x[:n], x[n:]], axis=1)


def default_pins(V, loop):
    """Two far-apart boundary vertices, placed at their 3D distance on the u axis."""
    from .common import farthest_boundary_pair

    p, q = farthest_boundary_pair(V, loop)
    d = float(np.linalg.norm(V[p] - V[q]))
    return np.array([p, q]), np.array([[0.0, 0.0], [d if d > 0 else 1.0, 0.0]])
