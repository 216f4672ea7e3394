"""Factor-once / solve-many sparse solvers.

`SPDSolver` factors symmetric (or complex Hermitian) positive definite
matrices (CHOLMOD through cvxopt or cholespy, or QDLDL's LDL^T); `LUSolver` is SuperLU for general square
matrices (non-symmetric systems such as mean-value coordinates, KKT systems).
"""

import contextlib
import os
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ProcessingError
from ..sorting import unique_inverse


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


class SPDSolver:
    """Sparse Cholesky-type factorization of a symmetric (or Hermitian) positive definite matrix.

    Three backends, one interface:

    * ``"cholmod"``: CHOLMOD's supernodal Cholesky through cvxopt, whose wheels bundle
      it with OpenBLAS; the only backend for complex Hermitian matrices (LSCM's
      u + iv system) and the fastest at every size measured (benchmarks/solvers.py,
      docs/benchmarks.md: 1.2-3x faster than QDLDL on disk Laplacians of 2k-25k
      unknowns, 11x on a closed mesh of 164k);
    * ``"cholespy"``: the same CHOLMOD through cholespy, which bundles the reference BLAS:
      2-5x slower to factor, but it solves several right-hand sides in one pass over the
      factor where cvxopt solves column by column (3 columns at 41k unknowns: 5 vs 18 ms),
      so it suits one factor with many multi-column solves (ARAP deformation, morph frames);
    * ``"ldl"``: QDLDL's AMD-ordered simplicial LDL^T (qdldl).

    All three keep the symbolic analysis for `refactor` (same pattern, new values),
    as SLIM needs every iteration. ``"auto"`` is ``"cholmod"``.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix, float64 or complex128
        Symmetric (Hermitian if complex) positive definite. Only one triangle is read.
    backend : {"auto", "cholmod", "cholespy", "ldl"}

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
        A = sp.csc_matrix(A)
        if A.shape[0] != A.shape[1]:
            raise ValueError("matrix must be square")
        self._setup(A.shape[0], backend, np.iscomplexobj(A.data))
        self._factor(sp.triu(A, format="csc"))

    @classmethod
    def from_upper(cls, U, backend="auto"):
        """Factor the symmetric (Hermitian) matrix whose upper triangle is the csc matrix U."""
        self = cls.__new__(cls)
        U = sp.csc_matrix(U)
        self._setup(U.shape[0], backend, np.iscomplexobj(U.data))
        self._factor(U)
        return self

    @classmethod
    def from_triplets(cls, n, rows, cols, vals, backend="auto"):
        """Factor the symmetric (Hermitian) matrix whose upper triangle has these COO triplets.

        Duplicates are summed; every triplet must have ``rows <= cols``. The ``cholmod``
        backend takes the triplets as they are (one assembly instead of two).
        """
        self = cls.__new__(cls)
        vals = np.asarray(vals)
        self._setup(n, backend, np.iscomplexobj(vals))
        if self.backend != "cholmod":
            self._factor(sp.csc_matrix((vals, (rows, cols)), shape=(n, n)))
            return self
        _check_finite(vals)
        self._factor_cvxopt(rows, cols, vals)
        return self

    def _setup(self, n, backend, complex_):
        self.n = n
        self.dtype = np.complex128 if complex_ else np.float64
        self.backend = "cholmod" if backend == "auto" else backend
        if self.backend not in ("cholmod", "cholespy", "ldl"):
            raise ValueError(f"unknown backend {backend!r}")
        if complex_ and self.backend != "cholmod":
            raise ValueError("complex Hermitian matrices need the cholmod backend")
        self._symbolic = self._pattern = self._M = None

    def refactor(self, U, check=True):
        """New values in the same pattern (upper triangle, csc).

        ``cholmod`` and ``ldl`` keep their ordering and symbolic analysis; ``cholespy``
        factors afresh. ``check=False`` skips the LDL backend's positive-definiteness test
        (it copies the factor) and the cholmod backend's test of D (where CHOLMOD chose a
        simplicial LDL^T) for matrices that are SPD by construction; cholespy always
        detects a non-positive pivot.
        """
        U = sp.csc_matrix(U)
        if self.backend == "ldl":
            _check_finite(U.data)
            self._solver.update(U, upper=True)
            if check:
                self._check_ldl()
        else:
            self._factor(U, check)

    def _factor(self, U, check=True):
        _check_finite(U.data)
        if self.backend == "cholmod":
            self._factor_cvxopt_csc(U, check)
        elif self.backend == "ldl":
            self._factor_ldl(U)
        else:
            L = sp.coo_matrix(U).T
            self._factor_cholespy(L.row, L.col, L.data)

    def _factor_cvxopt_csc(self, U, check=True):
        """CHOLMOD on a csc upper triangle; the same canonical pattern again only swaps the values."""
        import cvxopt

        if not U.has_canonical_format:
            U = U.copy()
            U.sum_duplicates()
        same = (self._symbolic is not None and self._pattern is not None
                and np.array_equal(self._pattern[0], U.indptr) and np.array_equal(self._pattern[1], U.indices))
        if not same:
            self._factor_cvxopt(U.indices, np.repeat(np.arange(self.n), np.diff(U.indptr)), U.data)
            # cvxopt keeps explicit zeros, so its column-major values line up with U.data
            self._pattern = (U.indptr.copy(), U.indices.copy()) if len(self._M.V) == U.nnz else None
            return
        self._M.V = cvxopt.matrix(np.asarray(U.data, dtype=self.dtype), tc=self._M.typecode)
        self._numeric(check)

    def _factor_cvxopt(self, rows, cols, vals):
        """CHOLMOD through cvxopt on the upper triangle given as triplets (duplicates summed)."""
        import cvxopt
        import cvxopt.cholmod

        tc = "z" if self.dtype == np.complex128 else "d"
        self._M = cvxopt.spmatrix(cvxopt.matrix(np.asarray(vals, dtype=self.dtype), tc=tc),
                                  cvxopt.matrix(np.asarray(rows, dtype=np.int64)),
                                  cvxopt.matrix(np.asarray(cols, dtype=np.int64)), (self.n, self.n), tc)
        self._pattern = None
        opts = cvxopt.cholmod.options
        saved = opts.get("supernodal")
        # CHOLMOD_AUTO: simplicial LDL^T where the factor is too sparse for dense blocks to pay
        # (tree-like meshes, small systems: 1.5x faster there), supernodal LL^T elsewhere
        opts["supernodal"] = 1
        try:
            self._symbolic = cvxopt.cholmod.symbolic(self._M, uplo="U")
        except (ValueError, TypeError) as exc:
            raise ProcessingError(f"Cholesky factorization failed: {exc}") from None
        finally:
            if saved is None:
                opts.pop("supernodal", None)
            else:
                opts["supernodal"] = saved
        self._numeric()

    def _numeric(self, check=True):
        import cvxopt
        import cvxopt.cholmod

        try:
            cvxopt.cholmod.numeric(self._M, self._symbolic)
        except ArithmeticError:
            raise ProcessingError("matrix is not positive definite (degenerate geometry?)") from None
        except (ValueError, TypeError) as exc:
            raise ProcessingError(f"Cholesky factorization failed: {exc}") from None
        if check:
            # a simplicial LDL^T does not stop at a negative pivot: test D (D = I for LL^T)
            d = cvxopt.matrix(np.ones(self.n, dtype=self.dtype), tc=self._M.typecode)
            cvxopt.cholmod.solve(self._symbolic, d, sys=6)
            d = np.array(d).real
            if not np.all(d > 0) or not np.all(np.isfinite(d)):
                raise ProcessingError("matrix is not positive definite (degenerate geometry?)")

    def _factor_ldl(self, U):
        import qdldl

        try:
            self._solver = qdldl.Solver(U, upper=True)
        except (ValueError, RuntimeError) as exc:
            raise ProcessingError(f"LDL factorization failed: {exc}") from None
        self._check_ldl()

    def _check_ldl(self):
        D = self._solver.factors()[1]
        if not np.all(D > 0):
            raise ProcessingError("matrix is not positive definite (degenerate geometry?)")

    def _factor_cholespy(self, rows, cols, vals):
        import cholespy

        try:
            with _quiet_stderr():
                self._solver = cholespy.CholeskySolverD(
                    self.n, np.ascontiguousarray(rows, dtype=np.int32), np.ascontiguousarray(cols, dtype=np.int32),
                    np.ascontiguousarray(vals, dtype=np.float64), cholespy.MatrixType.COO)
        except ValueError as exc:
            raise ProcessingError(f"Cholesky factorization failed: {exc}") from None

    def solve(self, b):
        """Solve A x = b for b of shape (n,) or (n, k); returns x of the same shape."""
        b = np.asarray(b)
        if np.iscomplexobj(b) and self.dtype == np.float64:  # real matrix: real and imaginary parts apart
            return self.solve(b.real) + 1j * self.solve(b.imag)
        dtype = self.dtype
        squeeze = b.ndim == 1
        B = np.asarray(b.reshape(self.n, -1), dtype=dtype)
        if self.backend == "cholmod":
            import cvxopt
            import cvxopt.cholmod

            Bc = cvxopt.matrix(B, tc="z" if dtype == np.complex128 else "d")
            cvxopt.cholmod.solve(self._symbolic, Bc)
            X = np.array(Bc, dtype=dtype).reshape(self.n, -1)
        elif self.backend == "ldl":
            X = np.stack([self._solver.solve(B[:, j]) for j in range(B.shape[1])], axis=1)
        else:
            B = np.ascontiguousarray(B)
            X = np.zeros_like(B)
            self._solver.solve(B, X)
        return X[:, 0] if squeeze else X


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
        uniq, self._slot = unique_inverse(key)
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
