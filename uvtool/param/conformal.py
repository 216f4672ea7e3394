"""The conformal energy matrix shared by LSCM and SCP, and pinning helpers."""

import numpy as np
import scipy.sparse as sp

from ..operators import cotangent_stiffness
from ..operators.geometry import doublearea
from ..topology.edges import directed_edges
from ..solvers import FixedSolver


def conformal_energy_matrix(V, F):
    """Matrix Q of the least squares conformal energy, ``E_C = 1/2 x^T Q x``.

    ``x = [u; v]`` (2n,). Per face (Levy et al. 2002), with the gradients of the
    hat functions in the face's own frame,
    ``E_C = 1/2 sum_f A_f ((u_x - v_y)^2 + (u_y + v_x)^2)``: the squared violation of
    the Cauchy-Riemann equations. Expanding the square per face, the u-u and v-v
    blocks are ``sum_f A_f G_f G_f^T`` (the cotangent stiffness S) and the u-v block
    is ``-sum_f A_f G_f x G_f``, which for every non-degenerate triangle is the
    constant antisymmetric pattern ``-1/2`` on each half-edge i->j and ``+1/2`` on
    j->i. Summed in exact arithmetic (halves add exactly), the contributions of an
    interior edge's two faces cancel, so u and v couple only on the boundary, which
    keeps the factor sparse. Q is symmetric positive semi-definite; its kernel
    holds the translations.

    Returns
    -------
    Q : (2n, 2n) scipy.sparse.csr_matrix
    """
    n = len(V)
    S = cotangent_stiffness(V, F)
    H = directed_edges(F[doublearea(V, F) > 0])
    X = sp.csr_matrix((np.r_[np.full(len(H), -0.5), np.full(len(H), 0.5)],
                       (np.r_[H[:, 0], H[:, 1]], np.r_[H[:, 1], H[:, 0]])), shape=(n, n))
    X.eliminate_zeros()
    return sp.bmat([[S, X], [X.T, S]], format="csr")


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
