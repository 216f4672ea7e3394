"""Boundary first flattening with zero boundary scale factors (Sawhney and Crane 2017).

R. Sawhney and K. Crane, "Boundary First Flattening", ACM Transactions on Graphics 37(1),
2017. A conformal map is fixed by its boundary data: given the log scale factor ``u`` on the
boundary, the Yamabe equation ``Delta u = K`` (the flat target metric ``e^{2u} g``) fixes
``u`` inside, its normal derivative fixes the boundary's curvature in the plane, and the
boundary curve with those curvatures and lengths ``e^u l``, extended into the interior,
is the flattening. ``u = 0`` on the boundary keeps the boundary lengths and gives the
conformal map of least area distortion (Springborn, Schroeder and Pinkall 2008), with a
free boundary shape and no pinned vertices.

Discretely everything runs through one sparse Cholesky factorization: the block ``A_II`` of
the cotangent stiffness A over the interior vertices, a real matrix half the size of the
complex system of LSCM (and cheaper to factor: benchmarks/scaling.py), solved three times.
"""

import numpy as np

from ..operators.cotangent import corner_dots, cotangents, triplets_from_weights
from ..solvers import FixedSolver
from ..topology import boundary_loops


def bff(V, F, info=None):
    """Conformal flattening with the boundary lengths kept (scale factor 0 on the boundary).

    Steps (Sawhney and Crane 2017, with ``u_B = 0``):

    1. angle defects: ``K_i = 2 pi - sum theta`` at interior vertices, the turning angles
       ``k_i = pi - sum theta`` at boundary ones (together ``2 pi`` by Gauss-Bonnet);
    2. scale factors: ``A_II u_I = -K_I`` (the Yamabe equation; A the positive
       semi-definite cotangent stiffness, so ``-A`` is the integrated Laplacian);
    3. target boundary curvature ``k~ = k + (A u)_B`` (the Dirichlet-to-Neumann map of u;
       it sums to ``2 pi``, so the tangent turns once);
    4. the boundary polygon: edge j along ``exp(i sum_{i <= j} k~_i)`` with its 3D length,
       the lengths changed least (weighted by ``1 / l``) so that the polygon closes;
    5. the interior by harmonic extension of both coordinates (``A_II x_I = -A_IB x_B``).

    On a developable disk ``K = 0``, so ``u = 0``, the boundary keeps its 3D lengths and
    angles, and the harmonic extension reproduces the isometric development (linear
    functions are cotangent-harmonic on a flat mesh). Elsewhere the map is conformal up to
    the discretization (the harmonic extension of y is not the exact conjugate of x); it is
    not guaranteed to be bijective on strongly curved disks (nor is any free-boundary
    conformal map): check it (SLIM does, `uvtool.param.slim.start_map`).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        A disk, consistently oriented.
    info : dict, optional
        Filled with ``max_abs_scale_factor`` (max |u|) and ``closing_change`` (the largest
        relative change of a boundary length that closing the polygon took).

    Returns
    -------
    UV : (n, 2) float64
        Counter-clockwise where the faces are (the boundary runs with the surface on its left).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n = len(V)
    loops = boundary_loops(F)
    if len(loops) != 1:
        raise ValueError(f"bff needs a disk (one boundary loop), not {len(loops)} loops")
    loop = loops[0]
    dots, dbl = corner_dots(V, F)  # the corner angles and the cotangent weights from one pass
    theta = np.arctan2(dbl[:, None], dots)
    cot = cotangents(dots, dbl)
    full = np.full(n, 2 * np.pi)
    full[loop] = np.pi
    curvature = full - np.bincount(F.ravel(), weights=theta.ravel(), minlength=n)
    rows, cols, vals = triplets_from_weights(F, 0.5 * cot, half=True)  # `cotangent_triplets`
    solver = FixedSolver.from_triplets(n, rows, cols, vals, loop, half=True)
    # u_B = 0: A_II u_I = -K_I (FixedSolver solves Q_uu x_u = -Q_uk x_k - c_u)
    u = solver.solve(np.zeros(len(loop)), c=curvature)
    k_target = curvature[loop] + solver.Q_uk.T @ u[solver.unknown]
    nxt = np.roll(loop, -1)
    length = np.linalg.norm(V[nxt] - V[loop], axis=1)
    phi = np.cumsum(k_target)
    T = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    # closest lengths (in sum (l* - l)^2 / l) with sum l*_j T_j = 0
    M = T.T @ (length[:, None] * T)
    lam = np.linalg.solve(M, -(T.T @ length))
    closed = length + length * (T @ lam)
    if not np.all(closed > 0):
        raise ValueError("bff: the boundary polygon does not close with positive edge lengths")
    gamma = np.concatenate([np.zeros((1, 2)), np.cumsum(closed[:, None] * T, axis=0)[:-1]])
    UV = solver.solve(gamma)
    if info is not None:
        info["max_abs_scale_factor"] = float(np.abs(u).max()) if len(u) else 0.0
        info["closing_change"] = float(np.abs(closed / length - 1).max())
    return UV
