"""Sparse Cholesky-type backends behind `SPDSolver`, one small class each.

Every backend factors the matrix given by its upper triangle (a canonical csc
matrix whose values are already checked finite), keeps what it can for a
`refactor` with the same pattern, and solves ``(n, k)`` right-hand sides.
A non positive definite matrix raises `ProcessingError`.

========================  ==============  ==================  ===================================
class                     package         licence             notes
========================  ==============  ==================  ===================================
`CvxoptCholmod`           cvxopt          GPL-3.0-or-later    CHOLMOD + OpenBLAS; real and complex
                                                              Hermitian; solves column by column
`Cholespy`                cholespy        BSD-3 wrapper, but  CHOLMOD (Supernodal module: GPL-2+)
                                          bundles GPL code    + reference BLAS; real; one pass for
                                                              many right-hand-side columns
`QDLDL`                   qdldl           Apache-2.0 (+ AMD,  simplicial LDL^T, AMD ordering; real
                                          BSD-3)
`SuperLU`                 scipy           BSD-3               `splu` without pivoting in symmetric
                                                              mode; real; the last resort
========================  ==============  ==================  ===================================

The GPL backends come with the ``uvtool[cholmod]`` extra; without it uvtool only
uses the permissive ones. A complex Hermitian matrix on a real-only backend is
factored through `RealEmbedding` (the 2n x 2n real matrix ``[[Re, -Im], [Im, Re]]``,
SPD exactly when the Hermitian matrix is positive definite).
"""

import contextlib
import importlib
import os
import sys

import numpy as np
import scipy.sparse as sp

from ..errors import ProcessingError
from .pattern import TripletPattern

NOT_SPD = "matrix is not positive definite (degenerate geometry?)"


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


def _same_pattern(pattern, U):
    return pattern is not None and np.array_equal(pattern[0], U.indptr) and np.array_equal(pattern[1], U.indices)


class CholeskyBackend:
    """Base class: factor the SPD (HPD) matrix of a csc upper triangle, refactor, solve.

    Class attributes say what a backend can do, for `SPDSolver`'s choice:
    ``complex_hermitian`` (factors complex Hermitian matrices itself), ``multi_column``
    (solves several right-hand-side columns in one pass over the factor), ``gpl``
    (comes only with the ``uvtool[cholmod]`` extra).
    """

    name = "?"
    module = None  #: the package to import
    licence = "?"
    gpl = False
    complex_hermitian = False
    multi_column = False

    @classmethod
    def available(cls):
        """Whether the backend's package imports."""
        try:
            importlib.import_module(cls.module)
        except ImportError:
            return False
        return True

    def __init__(self, n, dtype=np.float64):
        self.n = n
        self.dtype = np.dtype(dtype)
        if self.dtype == np.complex128 and not self.complex_hermitian:
            raise ValueError(f"{self.name} factors real matrices only (use RealEmbedding)")

    def factor(self, U):
        """Factor the matrix whose upper triangle is U (canonical csc, finite values)."""
        raise NotImplementedError

    def factor_triplets(self, rows, cols, vals):
        """Factor from upper-triangle COO triplets (duplicates summed)."""
        U = sp.csc_matrix((np.asarray(vals, dtype=self.dtype), (rows, cols)), shape=(self.n, self.n))
        U.sum_duplicates()
        self.factor(U)

    def refactor(self, U, check=True):
        """New values, usually in the same pattern; ``check=False`` may skip a costly SPD test."""
        self.factor(U)

    def solve(self, B):
        """X with A X = B, for B of shape (n, k) and the backend's dtype."""
        raise NotImplementedError

    def __repr__(self):
        return f"{type(self).__name__}(n={self.n}, dtype={self.dtype})"


class CvxoptCholmod(CholeskyBackend):
    """CHOLMOD through cvxopt (its wheels bundle it with OpenBLAS); real and complex Hermitian.

    CHOLMOD chooses a supernodal LL^T or, where the factor is too sparse for dense
    blocks to pay, a simplicial LDL^T, whose D is then checked. The symbolic analysis is
    kept: a refactor with the same pattern only swaps the values.
    """

    name = "cvxopt-cholmod"
    module = "cvxopt"
    licence = "GPL-3.0-or-later (CHOLMOD Supernodal: GPL-2.0-or-later)"
    gpl = True
    complex_hermitian = True

    def __init__(self, n, dtype=np.float64):
        super().__init__(n, dtype)
        self._symbolic = self._pattern = self._M = None
        self._tc = "z" if self.dtype == np.complex128 else "d"

    def factor(self, U):
        self._triplets(U.indices, np.repeat(np.arange(self.n), np.diff(U.indptr)), U.data)
        # cvxopt keeps explicit zeros, so its column-major values line up with U.data
        self._pattern = (U.indptr.copy(), U.indices.copy()) if len(self._M.V) == U.nnz else None

    def factor_triplets(self, rows, cols, vals):
        self._triplets(rows, cols, vals)  # one assembly (cvxopt's) instead of two

    def refactor(self, U, check=True):
        import cvxopt

        if self._symbolic is None or not _same_pattern(self._pattern, U):
            self.factor(U)
            return
        self._M.V = cvxopt.matrix(np.asarray(U.data, dtype=self.dtype), tc=self._tc)
        self._numeric(check)

    def _triplets(self, rows, cols, vals):
        import cvxopt
        import cvxopt.cholmod

        self._M = cvxopt.spmatrix(cvxopt.matrix(np.asarray(vals, dtype=self.dtype), tc=self._tc),
                                  cvxopt.matrix(np.asarray(rows, dtype=np.int64)),
                                  cvxopt.matrix(np.asarray(cols, dtype=np.int64)), (self.n, self.n), self._tc)
        self._pattern = None
        opts = cvxopt.cholmod.options
        saved = opts.get("supernodal")
        # CHOLMOD_AUTO: simplicial LDL^T where the factor is too sparse for dense blocks to pay
        # (tree-like meshes, small systems), supernodal LL^T elsewhere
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
            raise ProcessingError(NOT_SPD) from None
        except (ValueError, TypeError) as exc:
            raise ProcessingError(f"Cholesky factorization failed: {exc}") from None
        if check:
            # a simplicial LDL^T does not stop at a negative pivot: test D (D = I for LL^T)
            d = cvxopt.matrix(np.ones(self.n, dtype=self.dtype), tc=self._tc)
            cvxopt.cholmod.solve(self._symbolic, d, sys=6)
            d = np.array(d).real
            if not np.all(d > 0) or not np.all(np.isfinite(d)):
                raise ProcessingError(NOT_SPD)

    def solve(self, B):
        import cvxopt
        import cvxopt.cholmod

        Bc = cvxopt.matrix(B, tc=self._tc)
        cvxopt.cholmod.solve(self._symbolic, Bc)
        return np.array(Bc, dtype=self.dtype).reshape(self.n, -1)


class Cholespy(CholeskyBackend):
    """CHOLMOD through cholespy (reference BLAS): slower to factor than cvxopt's, but it
    solves all right-hand-side columns in one pass over the factor (docs/benchmarks.md).
    Real only; a refactor factors afresh; always detects a
    non-positive pivot."""

    name = "cholespy"
    module = "cholespy"
    licence = "BSD-3-Clause wrapper bundling CHOLMOD incl. its GPL-2.0-or-later Supernodal module"
    gpl = True
    multi_column = True

    def factor(self, U):
        import cholespy

        L = sp.coo_matrix(U).T
        try:
            with _quiet_stderr():
                self._solver = cholespy.CholeskySolverD(
                    self.n, np.ascontiguousarray(L.row, dtype=np.int32), np.ascontiguousarray(L.col, dtype=np.int32),
                    np.ascontiguousarray(L.data, dtype=np.float64), cholespy.MatrixType.COO)
        except ValueError as exc:
            raise ProcessingError(f"Cholesky factorization failed: {exc}") from None

    def solve(self, B):
        B = np.ascontiguousarray(B, dtype=np.float64)
        X = np.zeros_like(B)
        self._solver.solve(B, X)
        return X


class QDLDL(CholeskyBackend):
    """QDLDL's AMD-ordered simplicial LDL^T (qdldl, Apache-2.0; its AMD is BSD-3).

    LDL^T does not stop at a negative pivot, so D is tested (``check``); a refactor
    with the same pattern keeps the ordering and elimination tree. Solves column by column.
    """

    name = "qdldl"
    module = "qdldl"
    licence = "Apache-2.0 (bundled AMD: BSD-3-Clause)"

    def __init__(self, n, dtype=np.float64):
        super().__init__(n, dtype)
        self._solver = self._pattern = None

    def factor(self, U):
        import qdldl

        try:
            self._solver = qdldl.Solver(U, upper=True)
        except (ValueError, RuntimeError) as exc:
            raise ProcessingError(f"LDL factorization failed: {exc}") from None
        self._pattern = (U.indptr.copy(), U.indices.copy())
        self._check()

    def refactor(self, U, check=True):
        if self._solver is None or not _same_pattern(self._pattern, U):
            self.factor(U)
            return
        try:
            self._solver.update(U, upper=True)
        except (ValueError, RuntimeError) as exc:
            raise ProcessingError(f"LDL factorization failed: {exc}") from None
        if check:
            self._check()

    def _check(self):
        D = self._solver.factors()[1]  # copies L too
        if not np.all(D > 0) or not np.all(np.isfinite(D)):
            raise ProcessingError(NOT_SPD)

    def solve(self, B):
        if B.shape[1] == 1:
            return self._solver.solve(np.ascontiguousarray(B[:, 0]))[:, None]
        return np.stack([self._solver.solve(np.ascontiguousarray(B[:, j])) for j in range(B.shape[1])], axis=1)


class SuperLU(CholeskyBackend):
    """scipy's `splu` (SuperLU, BSD-3) used as a symmetric factorization: symmetric mode,
    no pivoting away from the diagonal (``diag_pivot_thresh=0``), COLAMD ordering, so the
    pivots (the diagonal of U) are those of LDL^T and must be positive. The last resort
    (slower than QDLDL). It could factor complex matrices itself, but on LSCM's Hermitian
    system that is slower than its real 2n embedding, so complex Hermitian matrices go
    through `RealEmbedding`."""

    name = "superlu"
    module = "scipy.sparse.linalg"
    licence = "BSD-3-Clause"
    multi_column = True

    def factor(self, U):
        import scipy.sparse.linalg as spla

        lower = sp.triu(U, k=1, format="csc").conj().T
        A = (U + lower).tocsc()
        try:
            self._lu = spla.splu(A, diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        except RuntimeError:  # an exactly zero pivot
            raise ProcessingError(NOT_SPD) from None
        if not np.array_equal(self._lu.perm_r, self._lu.perm_c):
            raise ProcessingError(NOT_SPD)  # it had to pivot off the diagonal
        d = self._lu.U.diagonal()
        if not np.all(d.real > 0) or not np.all(np.isfinite(d)):
            raise ProcessingError(NOT_SPD)

    def solve(self, B):
        return self._lu.solve(np.asarray(B, dtype=self.dtype)).reshape(self.n, -1)


class RealEmbedding(CholeskyBackend):
    """A complex Hermitian H = A + iB factored as the real SPD ``[[A, -B], [B, A]]`` (2n x 2n)
    by a real-only backend; ``H z = b`` is ``[[A, -B], [B, A]] [Re z; Im z] = [Re b; Im b]``."""

    complex_hermitian = True

    def __init__(self, inner_cls, n):
        super().__init__(n, np.complex128)
        self.inner = inner_cls(2 * n, np.float64)
        self.name = f"{inner_cls.name} (real 2n embedding)"
        self.gpl = inner_cls.gpl
        self.licence = inner_cls.licence
        self._pattern = self._slots = self._imag = None

    def _embedding(self, U):
        """Upper triangle of the real embedding. Its pattern is fixed by U's and by which
        entries have a nonzero imaginary part (LSCM's: only the boundary edges; keeping the
        zeros would give the off-diagonal blocks H's full pattern and several times the fill)."""
        n = self.n
        v = U.data
        imag = v.imag != 0
        changed = not (_same_pattern(self._pattern, U) and np.array_equal(self._imag, imag))
        if changed:
            c = np.repeat(np.arange(n), np.diff(U.indptr))
            r = U.indices
            ri, ci = r[imag], c[imag]
            # H_rc = v (r <= c): Re v at (r, c) and (r + n, c + n); -Im H in the top-right
            # block: -Im v at (r, c + n) and, from H_cr = conj v, +Im v at (c, r + n)
            rows = np.concatenate([r, r + n, ri, ci])
            cols = np.concatenate([c, c + n, ci + n, ri + n])
            self._slots = TripletPattern(rows, cols, 2 * n)
            self._pattern = (U.indptr.copy(), U.indices.copy())
            self._imag = imag
        vi = v.imag[imag]
        return self._slots.csc(np.concatenate([v.real, v.real, -vi, vi])), changed

    def factor(self, U):
        M, _ = self._embedding(U)
        self.inner.factor(M)

    def refactor(self, U, check=True):
        M, changed = self._embedding(U)
        if changed:
            self.inner.factor(M)
        else:
            self.inner.refactor(M, check)

    def solve(self, B):
        X = self.inner.solve(np.concatenate([B.real, B.imag], axis=0))
        return X[: self.n] + 1j * X[self.n:]


#: every backend class, by name (the names `UVTOOL_SPD_BACKEND` takes)
BACKENDS = {cls.name: cls for cls in (CvxoptCholmod, Cholespy, QDLDL, SuperLU)}

#: the orders of preference (measured in benchmarks/solvers.py; figures in docs/benchmarks.md):
#: the first installed one wins. One right-hand-side column: CHOLMOD through cvxopt, else
#: QDLDL (slower than CHOLMOD, faster than SuperLU).
SINGLE_COLUMN = (CvxoptCholmod, QDLDL, SuperLU, Cholespy)
#: Several columns per solve, one factor solved many times (ARAP, morph frames):
#: cholespy's one-pass solve, else as for one column.
MULTI_COLUMN = (Cholespy, CvxoptCholmod, QDLDL, SuperLU)
#: Complex Hermitian: cvxopt's complex CHOLMOD, else QDLDL on the real 2n embedding (the
#: largest cost of the permissive default).
COMPLEX = (CvxoptCholmod, QDLDL, SuperLU, Cholespy)

#: Systems of at most this many unknowns (the charts of small assets, coarse levels): QDLDL
#: first, whatever the count of columns. CHOLMOD's lead is on large systems; on these it is a
#: few milliseconds either way, and not importing cvxopt or cholespy saves 30 ms and 5-10 MB
#: of every small run (docs/benchmarks.md, "Whole-process time").
SMALL = 5000
SMALL_SYSTEM = (QDLDL, SuperLU)

ENV = "UVTOOL_SPD_BACKEND"


def named_in_environment():
    """Whether `ENV` names one backend (not unset, ``auto`` or ``permissive``): tests and
    benchmarks then get that backend for every system, the small ones too."""
    return os.environ.get(ENV, "").strip().lower() not in ("", "auto", "permissive")


def choose_backend(complex_=False, columns=1, backend=None, n=None):
    """The backend class for a system: `backend` if given (a `CholeskyBackend` subclass), else
    the `UVTOOL_SPD_BACKEND` environment variable (a name of `BACKENDS`, or ``permissive``:
    only the non-GPL ones), else the first installed backend in the order of preference for
    a system of at most `SMALL` unknowns `n`, a complex Hermitian matrix, for `columns` > 1
    right-hand sides per solve, or for one.
    """
    if backend is not None:
        if not (isinstance(backend, type) and issubclass(backend, CholeskyBackend)):
            raise TypeError(f"backend must be a CholeskyBackend subclass, not {backend!r}")
        if not backend.available():
            raise ValueError(f"backend {backend.name} is not installed")
        return backend
    order = COMPLEX if complex_ else MULTI_COLUMN if columns > 1 else SINGLE_COLUMN
    env = os.environ.get(ENV, "").strip().lower()
    if n is not None and n <= SMALL and not named_in_environment():
        order = SMALL_SYSTEM + tuple(cls for cls in order if cls not in SMALL_SYSTEM)
    if env and env != "auto":
        if env == "permissive":
            order = tuple(cls for cls in order if not cls.gpl)
        elif env in BACKENDS:
            order = (BACKENDS[env],)
        else:
            raise ValueError(f"{ENV}={env!r}: use one of auto, permissive, {', '.join(BACKENDS)}")
    for cls in order:
        if cls.available():
            return cls
    raise ValueError(f"no sparse Cholesky backend installed among {', '.join(c.name for c in order)}")


def make_backend(n, complex_=False, columns=1, backend=None):
    """An instance of the chosen backend for an n x n matrix; complex Hermitian on a
    real-only backend goes through `RealEmbedding`."""
    cls = choose_backend(complex_, columns, backend, n=n)
    if complex_ and not cls.complex_hermitian:
        return RealEmbedding(cls, n)
    return cls(n, np.complex128 if complex_ else np.float64)
