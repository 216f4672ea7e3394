"""Quadratic minimization under linear constraints.

Minimize ``E(x) = 1/2 x^T Q x + x^T c`` subject to constraints, with

* hard constraints by elimination: ``x[known] = values`` (`FixedSolver`);
* soft constraints: ``E(x) + w/2 |A x - a|^2``, i.e. ``(Q + w A^T A) x = w A^T a - c``
  (`soft_constraint_system`).
"""

import numpy as np
import scipy.sparse as sp

from .backends import named_in_environment
from .cholesky import DENSE_MAX, DenseSPD, LUSolver, SPDSolver


def _dense(n, backend):
    """Whether a system of n unknowns is factored dense: small, and no backend asked for (by
    the call or by ``UVTOOL_SPD_BACKEND``, which tests and benchmarks use to pick one)."""
    return n <= DENSE_MAX and backend is None and not named_in_environment()


class FixedSolver:
    """Prefactored minimizer of 1/2 x^T Q x + x^T c with ``x[known]`` fixed.

    The free block ``Q_uu`` is factored once (Cholesky, or LU with ``spd=False``
    for a non-symmetric "Q" used as a linear system ``Q x = -c``); each `solve`
    then costs one back-substitution.

    Parameters
    ----------
    Q : (n, n) sparse, float64 or complex128
        Complex: Hermitian, minimizing ``1/2 x^H Q x + Re(x^H c)`` (LSCM's u + iv form).
    known : (k,) int
        Indices of the fixed unknowns.
    spd : bool
        Whether ``Q_uu`` is symmetric positive definite.
    columns : int
        How many right-hand-side columns a typical `solve` has (`SPDSolver` picks
        its backend from it).
    backend : `uvtool.solvers.backends.CholeskyBackend` subclass, optional
        Override of `SPDSolver`'s choice (tests, benchmarks).
    """

    def __init__(self, Q, known, spd=True, columns=1, backend=None):
        n = Q.shape[0]
        self.n = n
        self.known = np.asarray(known, dtype=np.int64)
        mask = np.ones(n, dtype=bool)
        mask[self.known] = False
        self.unknown = np.flatnonzero(mask)
        if spd and _dense(len(self.unknown), backend):  # (a tiny system: dense blocks, no sparse set-up)
            Qd = Q.toarray() if sp.issparse(Q) else np.asarray(Q)
            self._dense_blocks(Qd)
            return
        Q = sp.csr_matrix(Q)
        Qu = Q[self.unknown]
        self.Q_uu = Qu[:, self.unknown]
        self.Q_uk = Qu[:, self.known]
        # every unknown may be fixed (a disk with no interior vertex): nothing to factor
        self.factor = None
        if len(self.unknown):
            self.factor = SPDSolver(self.Q_uu, columns=columns, backend=backend) if spd else LUSolver(self.Q_uu)

    @classmethod
    def from_triplets(cls, n, rows, cols, vals, known, half=False, columns=1, backend=None):
        """SPD `FixedSolver` built straight from COO triplets of a symmetric (Hermitian) Q.

        Assembles only the upper triangle of the free block (handed to the
        factorization as triplets) and the free-known block, skipping the full matrix
        and its slicing (the fast path for a freshly assembled Laplacian).

        Parameters
        ----------
        n : int
        rows, cols : (t,) int64
        vals : (t,) float64 or complex128
            Duplicates are summed. With ``half=False`` the triplets hold every entry of
            Q; with ``half=True`` each off-diagonal triplet (i, j, v) stands for both
            ``Q_ij = v`` and ``Q_ji = conj(v)`` (half the triplets to assemble), diagonal
            ones once.
        known : (k,) int
        columns, backend
            As for the constructor.
        """
        self = cls.__new__(cls)
        self.n = n
        self.known = np.asarray(known, dtype=np.int64)
        free = np.ones(n, dtype=bool)
        free[self.known] = False
        self.unknown = np.flatnonzero(free)
        nu, nk = len(self.unknown), len(self.known)
        if _dense(nu, backend):  # (a tiny system: the dense matrix straight from the triplets)
            vals = np.asarray(vals)
            T = np.zeros((n, n), dtype=np.result_type(vals.dtype, np.float64))
            np.add.at(T, (np.asarray(rows), np.asarray(cols)), vals)
            if half:  # each off-diagonal triplet stands for its mirrored entry too
                d = T.diagonal().copy()
                T = T + T.conj().T
                T[np.diag_indices(n)] = d
            self._dense_blocks(T)
            return self
        # local index of each unknown among the free ones (>= 0) or the known ones (< 0: -1 - index)
        local = np.empty(n, dtype=np.int64)
        local[self.unknown] = np.arange(nu)
        local[self.known] = -1 - np.arange(nk)
        lr, lc = local[rows], local[cols]
        if half:
            lo, hi = np.minimum(lr, lc), np.maximum(lr, lc)
            uu = lo >= 0
            uk = (lo < 0) & (hi >= 0)  # one end free (hi), the other known (lo)
            ur, uc, kr, kc = lo[uu], hi[uu], hi[uk], -1 - lo[uk]
            uu_vals, uk_vals = vals[uu], vals[uk]
            if np.iscomplexobj(vals):  # Hermitian: the mirrored entry of (i, j) is conj(v)
                uu_vals = np.where(lr[uu] > lc[uu], np.conj(uu_vals), uu_vals)
                uk_vals = np.where(lr[uk] > lc[uk], uk_vals, np.conj(uk_vals))
        else:
            uu = (lr >= 0) & (lc >= lr)  # both free, upper triangle (local order is global order)
            uk = (lr >= 0) & (lc < 0)
            ur, uc, kr, kc = lr[uu], lc[uu], lr[uk], -1 - lc[uk]
            uu_vals, uk_vals = vals[uu], vals[uk]
        self.Q_uk = sp.csr_matrix((uk_vals, (kr, kc)), shape=(nu, nk))
        self.factor = SPDSolver.from_triplets(nu, ur, uc, uu_vals, columns=columns, backend=backend) if nu else None
        return self

    def _dense_blocks(self, Q):
        """The free and free-known blocks of the dense Q (n, n), the free one factored."""
        self.Q_uu = Q[np.ix_(self.unknown, self.unknown)]
        self.Q_uk = Q[np.ix_(self.unknown, self.known)]
        self.factor = DenseSPD(self.Q_uu) if len(self.unknown) else None

    def solve(self, values, c=None):
        """Minimizer with ``x[known] = values``; values (k,) or (k, d), c like x or None."""
        values = np.asarray(values)
        shape = (self.n,) + values.shape[1:]
        rhs = -(self.Q_uk @ values)
        if c is not None:
            rhs = rhs - np.asarray(c)[self.unknown]
        x = np.empty(shape, dtype=np.result_type(values.dtype, rhs.dtype, np.float64))
        x[self.known] = values
        x[self.unknown] = self.factor.solve(rhs) if self.factor is not None else rhs
        return x


def soft_constraint_system(Q, A, a, weight, c=None):
    """Matrix and right-hand side of the soft-constrained problem.

    Returns ``(Q + w A^T A, w A^T a - c)``; factor the matrix once and re-solve
    with new targets ``a`` by recomputing only the right-hand side.
    """
    A = sp.csr_matrix(A)
    H = (sp.csr_matrix(Q) + weight * (A.T @ A)).tocsr()
    rhs = weight * (A.T @ np.asarray(a, dtype=np.float64))
    if c is not None:
        rhs = rhs - c
    return H, rhs
