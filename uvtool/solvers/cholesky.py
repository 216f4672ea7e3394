"""Factor-once / solve-many sparse solvers.

`SPDSolver` factors symmetric (or complex Hermitian) positive definite matrices
with the backend (`uvtool.solvers.backends`) that suits what the call needs;
`LUSolver` is SuperLU for general square matrices (non-symmetric systems such as
mean-value coordinates).
"""

import numpy as np
import scipy.sparse as sp

from ..errors import ProcessingError
from .backends import NOT_SPD, make_backend

#: systems of at most this many unknowns are factored dense (`DenseSPD`) by `FixedSolver`:
#: the charts of low-poly assets, a few to a few tens of vertices each, where assembling and
#: slicing sparse matrices and setting up a sparse factorization cost milliseconds for
#: microseconds of arithmetic
DENSE_MAX = 48


class DenseSPD:
    """Dense Cholesky factorization (LAPACK through numpy) of a small SPD (HPD) matrix.

    The factor's inverse is kept, so a solve is two small matrix products. For the tiny
    systems of `DENSE_MAX` unknowns at most.

    Parameters
    ----------
    A : (n, n) ndarray, float64 or complex128
        Symmetric (Hermitian) positive definite; read whole.

    Raises
    ------
    ProcessingError
        Not (numerically) positive definite, or non-finite entries.
    """

    backend = "dense"

    def __init__(self, A):
        A = np.asarray(A)
        if not np.all(np.isfinite(A)):
            raise ProcessingError("system matrix has non-finite entries (degenerate geometry?)")
        self.n = len(A)
        self.dtype = np.complex128 if np.iscomplexobj(A) else np.float64
        try:
            L = np.linalg.cholesky(A.astype(self.dtype))
            self._Linv = np.linalg.inv(L)
        except np.linalg.LinAlgError:
            raise ProcessingError(NOT_SPD) from None
        if not np.all(np.isfinite(self._Linv)):
            raise ProcessingError(NOT_SPD)
        self._LinvH = self._Linv.conj().T

    def solve(self, b):
        """Solve A x = b for b of shape (n,) or (n, k)."""
        b = np.asarray(b)
        if np.iscomplexobj(b) and self.dtype == np.float64:
            return self.solve(b.real) + 1j * self.solve(b.imag)
        return self._LinvH @ (self._Linv @ b.astype(self.dtype, copy=False))


class SPDSolver:
    """Sparse Cholesky-type factorization of a symmetric (or Hermitian) positive definite matrix.

    The backend is chosen from what the call needs and what is installed
    (`uvtool.solvers.backends.choose_backend`): CHOLMOD through cvxopt when the
    ``uvtool[cholmod]`` extra is installed (real and complex Hermitian), cholespy's
    CHOLMOD for ``columns > 1`` (one factor, many multi-column solves: it solves them
    in one pass over the factor), and otherwise the permissive QDLDL (complex
    Hermitian through the real 2n x 2n embedding), SuperLU as the last resort.
    Every backend keeps what it can for `refactor` (same pattern, new values), as
    SLIM needs every iteration.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix, float64 or complex128
        Symmetric (Hermitian if complex) positive definite. Only the upper triangle is read.
    columns : int
        How many right-hand-side columns a typical `solve` has.
    backend : `uvtool.solvers.backends.CholeskyBackend` subclass, optional
        Override of the choice (tests, benchmarks); so is the ``UVTOOL_SPD_BACKEND``
        environment variable (a backend name, or ``permissive``).

    Raises
    ------
    ProcessingError
        If the matrix is not (numerically) positive definite or has non-finite entries.

    Examples
    --------
    >>> import scipy.sparse as sp, numpy as np
    >>> s = SPDSolver(sp.diags([2.0, 4.0]))
    >>> s.solve(np.array([2.0, 2.0])).tolist()
    [1.0, 0.5]
    """

    def __init__(self, A, columns=1, backend=None):
        A = sp.csc_matrix(A)
        if A.shape[0] != A.shape[1]:
            raise ValueError("matrix must be square")
        self._setup(A.shape[0], np.iscomplexobj(A.data), columns, backend)
        self._impl.factor(_canonical(sp.triu(A, format="csc")))

    @classmethod
    def from_upper(cls, U, columns=1, backend=None):
        """Factor the symmetric (Hermitian) matrix whose upper triangle is the csc matrix U."""
        self = cls.__new__(cls)
        U = sp.csc_matrix(U)
        self._setup(U.shape[0], np.iscomplexobj(U.data), columns, backend)
        self._impl.factor(_canonical(U))
        return self

    @classmethod
    def from_triplets(cls, n, rows, cols, vals, columns=1, backend=None):
        """Factor the symmetric (Hermitian) matrix whose upper triangle has these COO triplets.

        Duplicates are summed; every triplet must have ``rows <= cols``. CHOLMOD through
        cvxopt takes the triplets as they are (one assembly instead of two).
        """
        self = cls.__new__(cls)
        vals = np.asarray(vals)
        self._setup(n, np.iscomplexobj(vals), columns, backend)
        _check_finite(vals)
        self._impl.factor_triplets(rows, cols, vals)
        return self

    def _setup(self, n, complex_, columns, backend):
        self.n = n
        self.dtype = np.complex128 if complex_ else np.float64
        self._impl = make_backend(n, complex_, columns, backend)
        self.backend = self._impl.name  #: the backend's name, for reports

    def refactor(self, U, check=True):
        """New values, normally in the same pattern (upper triangle, csc).

        The backends keep their ordering and symbolic analysis for the same pattern
        (cholespy factors afresh). ``check=False`` skips the positive-definiteness test
        of an LDL^T's D where it costs extra (QDLDL copies its factor for it; CHOLMOD's
        simplicial LDL^T) for matrices that are SPD by construction.
        """
        self._impl.refactor(_canonical(sp.csc_matrix(U)), check)

    def solve(self, b):
        """Solve A x = b for b of shape (n,) or (n, k); returns x of the same shape."""
        b = np.asarray(b)
        if np.iscomplexobj(b) and self.dtype == np.float64:  # real matrix: real and imaginary parts apart
            return self.solve(b.real) + 1j * self.solve(b.imag)
        squeeze = b.ndim == 1
        X = self._impl.solve(np.asarray(b.reshape(self.n, -1), dtype=self.dtype))
        return X[:, 0] if squeeze else X


def _canonical(U):
    """U with sorted indices and summed duplicates (a copy if it had to change), values finite."""
    if not U.has_canonical_format:
        U = U.copy()
        U.sum_duplicates()
    _check_finite(U.data)
    return U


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
            import scipy.sparse.linalg as spla  # (SuperLU only: its import is 0.1 s, with scipy.linalg)

            self._lu = spla.splu(A)
        except RuntimeError as exc:
            raise ProcessingError(f"LU factorization failed: {exc}") from None
        self.n = A.shape[0]

    def solve(self, b):
        """Solve A x = b for b of shape (n,) or (n, k)."""
        return self._lu.solve(np.asarray(b, dtype=np.float64))
