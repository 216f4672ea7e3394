"""SPDSolver and its backends: every installed backend against scipy's spsolve."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from uvtool import synthetic
from uvtool.errors import ProcessingError
from uvtool.operators import cotangent_stiffness, mass_matrix
from uvtool.solvers import SPDSolver, TripletPattern, backends
from uvtool.solvers.backends import (
    QDLDL,
    Cholespy,
    CvxoptCholmod,
    SuperLU,
    choose_backend,
)

ALL = [CvxoptCholmod, Cholespy, QDLDL, SuperLU]
BACKENDS = [pytest.param(cls, id=cls.name, marks=pytest.mark.skipif(not cls.available(), reason=f"{cls.module} not installed"))
            for cls in ALL]


@pytest.fixture(autouse=True)
def _no_env_override(monkeypatch):
    monkeypatch.delenv(backends.ENV, raising=False)


def spd_matrix():
    V, F = synthetic.bumpy_disk(rings=10)
    return (cotangent_stiffness(V, F) + mass_matrix(V, F)).tocsr()


def hermitian_matrix():
    """SPD real part plus an antisymmetric imaginary part: Hermitian positive definite."""
    A = spd_matrix()
    K = sp.triu(A, k=1) * 0.1
    return (A + 0.1 * A.diagonal().mean() * sp.identity(A.shape[0]) + 1j * (K - K.T)).tocsc()


def close(X, ref, tol=1e-9):
    return np.abs(X - ref).max() < tol * np.abs(ref).max()


@pytest.mark.parametrize("backend", BACKENDS)
def test_spd_solver_matches_spsolve(backend):
    A = spd_matrix()
    B = np.random.default_rng(0).standard_normal((A.shape[0], 3))
    s = SPDSolver(A, backend=backend)
    assert s.backend == backend.name
    ref = spla.spsolve(A.tocsc(), B)
    assert close(s.solve(B), ref)
    x1 = s.solve(B[:, 0])
    assert x1.shape == (A.shape[0],) and close(x1, ref[:, 0])


@pytest.mark.parametrize("backend", BACKENDS)
def test_spd_solver_refuses_indefinite(backend):
    with pytest.raises(ProcessingError):
        SPDSolver(sp.diags([1.0, 2.0, -1.0]).tocsr(), backend=backend)
    # negative only after elimination: [[1, 2], [2, 1]] has eigenvalues -1 and 3
    with pytest.raises(ProcessingError):
        SPDSolver(sp.csr_matrix(np.array([[1.0, 2.0], [2.0, 1.0]])), backend=backend)
    A = spd_matrix().tolil()
    i = A.shape[0] // 2
    A[i, i] = -A[i, i]  # e_i^T A e_i < 0
    with pytest.raises(ProcessingError):
        SPDSolver(A.tocsr(), backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_finite_entries_raise(backend):
    A = spd_matrix().tocsr()
    A.data[3] = np.nan
    with pytest.raises(ProcessingError):
        SPDSolver(A, backend=backend)
    s = SPDSolver(spd_matrix(), backend=backend)
    U = sp.triu(spd_matrix(), format="csc")
    U.data[0] = np.inf
    with pytest.raises(ProcessingError):
        s.refactor(U)


@pytest.mark.parametrize("backend", BACKENDS)
def test_refactor_and_from_upper(backend):
    A = spd_matrix()
    s = SPDSolver.from_upper(sp.triu(A, format="csc"), backend=backend)
    b = np.ones(A.shape[0])
    assert np.allclose(A @ s.solve(b), b)
    s.refactor(sp.triu(2 * A, format="csc"))
    assert np.allclose(2 * A @ s.solve(b), b)
    s.refactor(sp.triu(2 * A, format="csc"), check=False)
    assert np.allclose(2 * A @ s.solve(b), b)


@pytest.mark.parametrize("backend", BACKENDS)
def test_refactor_with_a_new_pattern_redoes_the_analysis(backend):
    """Same pattern: values swapped in place; another pattern (or an indefinite matrix) is not mistaken for it."""
    A = spd_matrix()
    s = SPDSolver.from_upper(sp.triu(A, format="csc"), backend=backend)
    b = np.ones(A.shape[0])
    B = (A + sp.diags(np.ones(A.shape[0] - 5), 5) + sp.diags(np.ones(A.shape[0] - 5), -5)
         + 20 * sp.identity(A.shape[0])).tocsr()  # new off-diagonals: another pattern
    s.refactor(sp.triu(B, format="csc"))
    assert np.allclose(B @ s.solve(b), b)
    s.refactor(sp.triu(3 * B, format="csc"))
    assert np.allclose(3 * B @ s.solve(b), b)
    with pytest.raises(ProcessingError):
        s.refactor(sp.triu(-B, format="csc"))


@pytest.mark.parametrize("backend", BACKENDS)
def test_from_triplets_sums_duplicates(backend):
    A = spd_matrix()
    U = sp.triu(A).tocoo()
    half = U.data / 2  # every entry as two halves
    s = SPDSolver.from_triplets(A.shape[0], np.r_[U.row, U.row], np.r_[U.col, U.col], np.r_[half, half],
                                backend=backend)
    b = np.arange(A.shape[0], dtype=float)
    assert close(s.solve(b), spla.spsolve(A.tocsc(), b))


@pytest.mark.parametrize("backend", BACKENDS)
def test_hermitian_solver_matches_spsolve_and_refactors(backend):
    """Complex Hermitian: natively, or through the real 2n x 2n embedding on a real-only backend."""
    H = hermitian_matrix()
    assert abs(H - H.conj().T).max() == 0
    rng = np.random.default_rng(1)
    B = rng.standard_normal((H.shape[0], 2)) + 1j * rng.standard_normal((H.shape[0], 2))
    s = SPDSolver(H, backend=backend)
    assert ("embedding" in s.backend) == (not backend.complex_hermitian)
    ref = spla.spsolve(H, B)
    assert close(s.solve(B), ref)
    assert close(s.solve(B[:, 1]), ref[:, 1])
    s.refactor(sp.triu(3 * H, format="csc"))
    assert close(s.solve(B), ref / 3)
    z = SPDSolver.from_triplets(H.shape[0], *_upper_triplets(H), backend=backend).solve(B[:, 0])
    assert close(z, ref[:, 0])


def _upper_triplets(M):
    U = sp.triu(M).tocoo()
    return U.row, U.col, U.data


@pytest.mark.parametrize("backend", BACKENDS)
def test_hermitian_solver_refuses_indefinite(backend):
    H = sp.csc_matrix(np.array([[1.0, 2j], [-2j, 1.0]]))  # eigenvalues -1 and 3
    with pytest.raises(ProcessingError):
        SPDSolver(H, backend=backend)
    s = SPDSolver(hermitian_matrix(), backend=backend)
    with pytest.raises(ProcessingError):
        s.refactor(sp.triu(-hermitian_matrix(), format="csc"))


def test_real_matrix_complex_rhs():
    A = spd_matrix()
    b = np.arange(A.shape[0]) * (1 + 2j)
    assert np.allclose(A @ SPDSolver(A).solve(b), b)


def test_default_is_permissive_without_the_gpl_extra(monkeypatch):
    """Without cvxopt and cholespy (the uvtool[cholmod] extra) every need gets QDLDL, else SuperLU."""
    monkeypatch.setattr(CvxoptCholmod, "available", classmethod(lambda cls: False))
    monkeypatch.setattr(Cholespy, "available", classmethod(lambda cls: False))
    if QDLDL.available():
        assert choose_backend() is QDLDL
        assert choose_backend(columns=3) is QDLDL
        assert choose_backend(complex_=True) is QDLDL
        assert SPDSolver(spd_matrix()).backend == "qdldl"
        assert SPDSolver(hermitian_matrix()).backend == "qdldl (real 2n embedding)"
    monkeypatch.setattr(QDLDL, "available", classmethod(lambda cls: False))
    assert choose_backend() is SuperLU
    assert choose_backend(columns=3) is SuperLU
    assert choose_backend(complex_=True) is SuperLU
    H = hermitian_matrix()
    b = np.ones(H.shape[0], dtype=complex)
    assert close(SPDSolver(H).solve(b), spla.spsolve(H, b))


@pytest.mark.skipif(not CvxoptCholmod.available(), reason="cvxopt not installed")
def test_default_with_the_gpl_extra():
    assert choose_backend() is CvxoptCholmod
    assert choose_backend(complex_=True) is CvxoptCholmod
    assert choose_backend(columns=3) is (Cholespy if Cholespy.available() else CvxoptCholmod)


def test_small_systems_go_to_qdldl_and_large_ones_keep_the_order():
    """Up to `SMALL` unknowns QDLDL comes first (no cvxopt import for a small asset); above it
    the order of preference is the one without a size."""
    assert choose_backend(n=backends.SMALL) is QDLDL
    assert choose_backend(columns=3, n=10) is QDLDL and choose_backend(complex_=True, n=10) is QDLDL
    assert choose_backend(n=backends.SMALL + 1) is choose_backend()
    assert choose_backend(columns=3, n=10 ** 6) is choose_backend(columns=3)
    assert SPDSolver(spd_matrix()).backend == "qdldl"  # (a small matrix)


def test_overrides(monkeypatch):
    monkeypatch.setenv(backends.ENV, "permissive")
    assert not choose_backend().gpl and not choose_backend(columns=3).gpl and not choose_backend(True).gpl
    monkeypatch.setenv(backends.ENV, "superlu")
    assert choose_backend(columns=3) is SuperLU
    assert SPDSolver(spd_matrix()).backend == "superlu"
    monkeypatch.setenv(backends.ENV, "no-such-backend")
    with pytest.raises(ValueError):
        choose_backend()
    monkeypatch.delenv(backends.ENV)
    assert choose_backend(backend=SuperLU) is SuperLU
    with pytest.raises(TypeError):
        SPDSolver(spd_matrix(), backend="qdldl")  # a class, not a name
    monkeypatch.setattr(QDLDL, "available", classmethod(lambda cls: False))
    with pytest.raises(ValueError):
        choose_backend(backend=QDLDL)


def test_triplet_pattern_sums_duplicates_in_csc_order():
    rows = np.array([0, 1, 1, 0, 2])
    cols = np.array([0, 1, 1, 2, 2])
    vals = np.array([1.0, 2, 3, 4, 5])
    M = TripletPattern(rows, cols, 3).csc(vals)
    assert np.allclose(M.toarray(), sp.coo_matrix((vals, (rows, cols)), shape=(3, 3)).toarray())
