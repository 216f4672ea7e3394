"""Factor-once / solve-many sparse solvers.

`SPDSolver` factors symmetric positive definite matrices (CHOLMOD through
cholespy, or QDLDL's LDL^T); `LUSolver` is SuperLU for general square
matrices (non-symmetric systems such as mean-value coordinates, KKT systems).
"""

import contextlib
import os
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ProcessingError


@contextlib.contextmanager
def _quiet_stderr():
    """Silence C-level writes to stderr (CHOLMOD prints warnings there) for a block."""
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


#: systems up to this size go to the simplicial LDL^T backend under ``backend="auto"``.
#: Measured in benchmarks/solvers.py (docs/benchmarks.md): on disk-like meshes (what
#: unwrap factors) LDL takes 0.45-0.8x of CHOLMOD's time from 10k to 200k unknowns; on
#: closed, sphere-like meshes with more fill CHOLMOD's supernodal code wins from ~40k
#: (LDL 1.3x slower at 41k, 2.6x at 164k). cholespy ships the reference BLAS, which
#: limits CHOLMOD. Size alone is a crude rule; callers that know better pass `backend`.
#: Lowered from 250k for atlases, whose charts of big closed meshes are curved: on spot
#: subdivided twice (369k faces, charts of up to 185k LSCM unknowns) the segmentation took
#: 34 s with 250k and 22 s with 20k; charts under 100k unknowns keep LDL (LSCM on
#: mountain.obj, 51k unknowns: LDL 0.28 s, CHOLMOD 0.38 s).
AUTO_LDL_MAX = 100_000


class SPDSolver:
    """Sparse Cholesky-type factorization of a symmetric positive definite matrix.

    Two backends, one interface:

    * ``"cholmod"``: CHOLMOD's supernodal Cholesky through cholespy;
    * ``"ldl"``: QDLDL's AMD-ordered simplicial LDL^T (qdldl), which can also
      refactor a matrix with the same pattern without redoing the ordering
      (`refactor`), as SLIM does every iteration.

    ``"auto"`` picks ``ldl`` up to `AUTO_LDL_MAX` unknowns, ``cholmod`` above.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix
        Symmetric positive definite. Only one triangle is read.
    backend : {"auto", "cholmod", "ldl"}

    Raises
    ------
    ProcessingError
        If the matrix is not (numerically) positive definite.

    Examples
    --------
    >>> import scipy.sparse as sp, numpy as np
    >>> s = SPDSolver(sp.diags([2.0, 4.0]))
    >>> s.solve(np.array([2.0, 2.0])).tolist()
    [1.0, 0.5]
    """

    def __init__(self, A, backend="auto"):
        A = sp.csr_matrix(A)
        if A.shape[0] != A.shape[1]:
            raise ValueError("matrix must be square")
        self.n = A.shape[0]
        self.backend = _pick(backend, self.n)
        if self.backend == "ldl":
            self._factor_ldl(sp.triu(A, format="csc"))
        else:
            L = sp.tril(A).tocoo()
            self._factor_cholmod(L.row, L.col, L.data)

    @classmethod
    def from_upper(cls, U, backend="auto"):
        """Factor the symmetric matrix whose upper triangle is the csc matrix U."""
        self = cls.__new__(cls)
        self.n = U.shape[0]
        self.backend = _pick(backend, self.n)
        if self.backend == "ldl":
            self._factor_ldl(sp.csc_matrix(U))
        else:
            L = sp.coo_matrix(U).T
            self._factor_cholmod(L.row, L.col, L.data)
        return self

    def refactor(self, U, check=True):
        """New values in the same pattern (upper triangle, csc).

        The ``ldl`` backend keeps its ordering and symbolic analysis; ``cholmod``
        factors afresh. ``check=False`` skips the positive-definiteness test (it
        copies the factor) for matrices that are SPD by construction.
        """
        if self.backend != "ldl":
            L = sp.coo_matrix(U).T
            return self._factor_cholmod(L.row, L.col, L.data)
        _check_finite(U.data)
        self._solver.update(sp.csc_matrix(U), upper=True)
        if check:
            self._check_ldl()

    def _factor_ldl(self, U):
        import qdldl

        _check_finite(U.data)
        try:
            self._solver = qdldl.Solver(U, upper=True)
        except (ValueError, RuntimeError) as exc:
            raise ProcessingError(f"LDL factorization failed: {exc}") from None
        self._check_ldl()

    def _check_ldl(self):
        D = self._solver.factors()[1]
        if not np.all(D > 0):
            raise ProcessingError("matrix is not positive definite (degenerate geometry?)")

    def _factor_cholmod(self, rows, cols, vals):
        import cholespy

        vals = np.ascontiguousarray(vals, dtype=np.float64)
        _check_finite(vals)
        try:
            with _quiet_stderr():
                self._solver = cholespy.CholeskySolverD(
                    self.n, np.ascontiguousarray(rows, dtype=np.int32), np.ascontiguousarray(cols, dtype=np.int32),
                    vals, cholespy.MatrixType.COO)
        except ValueError as exc:
            raise ProcessingError(f"Cholesky factorization failed: {exc}") from None

    def solve(self, b):
        """Solve A x = b for b of shape (n,) or (n, k); returns x of the same shape."""
        b = np.asarray(b, dtype=np.float64)
        squeeze = b.ndim == 1
        B = np.ascontiguousarray(b.reshape(self.n, -1))
        if self.backend == "ldl":
            X = np.stack([self._solver.solve(B[:, j]) for j in range(B.shape[1])], axis=1)
        else:
            X = np.zeros_like(B)
            self._solver.solve(B, X)
        return X[:, 0] if squeeze else X


def _pick(backend, n):
    if backend == "auto":
        return "ldl" if n <= AUTO_LDL_MAX else "cholmod"
    if backend not in ("ldl", "cholmod"):
        raise ValueError(f"unknown backend {backend!r}")
    return backend


def _check_finite(vals):
    if not np.all(np.isfinite(vals)):
        raise ProcessingError("system matrix has non-finite entries (degenerate geometry?)")


class LUSolver:
    """Sparse LU factorization (SuperLU) of a general square matrix, solved many times."""

    def __init__(self, A):
        A = sp.csc_matrix(A)
        if not np.all(np.isfinite(A.data)):
            raise ProcessingError("system matrix has non-finite entries (degenerate geometry?)")
        try:
            self._lu = spla.splu(A)
        except RuntimeError as exc:
            raise ProcessingError(f"LU factorization failed: {exc}") from None
        self.n = A.shape[0]

    def solve(self, b):
        """Solve A x = b for b of shape (n,) or (n, k)."""
        return self._lu.solve(np.asarray(b, dtype=np.float64))


class TripletPattern:
    """Sum COO triplets with a fixed pattern into CSC storage, fast and repeatably.

    Built once from the row and column indices; `csc` then turns a new value
    array into a matrix with exactly the same pattern (explicit zeros kept), as
    `SPDSolver.refactor` needs.
    """

    def __init__(self, rows, cols, n):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        key = cols * n + rows  # column-major order is CSC order
        uniq, self._slot = np.unique(key, return_inverse=True)
        self._slot = self._slot.ravel()
        self.n = n
        self.indices = (uniq % n).astype(np.int32)
        c = uniq // n
        self.indptr = np.searchsorted(c, np.arange(n + 1)).astype(np.int32)

    def csc(self, vals):
        """The (n, n) csc matrix with these triplet values summed into the pattern."""
        return self.from_data(np.bincount(self._slot, weights=vals, minlength=len(self.indices)))

    def from_data(self, data):
        """The (n, n) csc matrix with `data` already in slot (CSC) order."""
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def gather_matrix(self, weights, groups, n_groups):
        """Sparse (slots, n_groups) matrix M with ``M @ p`` = the data of ``sum_g p_g * weights_g``.

        For triplets whose values are a per-group scalar times fixed weights
        (``vals = p[groups] * weights``), this turns re-assembly into one sparse
        matrix-vector product.
        """
        return sp.csr_matrix((weights, (self._slot, groups)), shape=(len(self.indices), n_groups))
