"""FixedSolver (hard constraints by elimination) and soft_constraint_system (penalty)."""

import numpy as np
import pytest
import scipy.sparse as sp

from uvtool import synthetic
from uvtool.operators import cotangent_stiffness
from uvtool.solvers import FixedSolver, SPDSolver, soft_constraint_system
from uvtool.solvers.backends import QDLDL, Cholespy, CvxoptCholmod, SuperLU

BACKENDS = [pytest.param(cls, id=cls.name, marks=pytest.mark.skipif(not cls.available(), reason=f"{cls.module} not installed"))
            for cls in (CvxoptCholmod, Cholespy, QDLDL, SuperLU)]


def hermitian_matrix():
    V, F = synthetic.bumpy_disk(rings=10)
    A = cotangent_stiffness(V, F) + sp.identity(len(V))
    K = sp.triu(A, k=1) * 0.1
    return (A + 1j * (K - K.T)).tocsc()


@pytest.mark.parametrize("backend", BACKENDS)
def test_complex_fixed_solver(backend):
    """Complex pinned values on a Hermitian Q: pinned, and stationary in the free unknowns."""
    H = hermitian_matrix()
    n = H.shape[0]
    known = np.array([0, n // 2])
    vals = np.array([1 + 1j, -2.0 + 0.5j])
    z = FixedSolver(H, known, backend=backend).solve(vals)
    free = np.setdiff1d(np.arange(n), known)
    assert np.allclose(z[known], vals)
    assert np.abs((H @ z)[free]).max() < 1e-9 * np.abs(H @ z).max()


@pytest.mark.parametrize("backend", BACKENDS)
def test_elimination_is_the_constrained_minimizer_and_the_penalty_approaches_it(backend):
    V, F = synthetic.bumpy_disk(rings=8)
    n = len(V)
    Q = cotangent_stiffness(V, F)
    c = np.sin(V[:, 0] * 3)
    known = np.array([0, 5, 17, n - 1])
    vals = np.array([1.0, -2.0, 0.5, 3.0])
    x = FixedSolver(Q, known, columns=3, backend=backend).solve(vals, c)
    assert np.allclose(x[known], vals)
    free = np.setdiff1d(np.arange(n), known)
    g = Q @ x + c  # the gradient vanishes in the free unknowns
    assert np.abs(g[free]).max() < 1e-9 * np.abs(c).max()
    A = sp.coo_matrix((np.ones(4), (np.arange(4), known)), shape=(4, n))
    H, rhs = soft_constraint_system(Q, A, vals, 1e8, c)
    assert np.abs(SPDSolver(H, backend=backend).solve(rhs) - x).max() < 1e-4
    # several columns at once, as ARAP and morph frames solve them
    X = FixedSolver(Q, known, columns=3, backend=backend).solve(np.stack([vals, 2 * vals, -vals], axis=1))
    assert np.abs(X[:, 1] - FixedSolver(Q, known).solve(2 * vals)).max() < 1e-10


def test_fixed_solver_nonsymmetric_lu():
    V, F = synthetic.planar_disk(rings=5)
    from uvtool.param.mean_value import mean_value_laplacian

    L = mean_value_laplacian(V, F)
    loop = np.flatnonzero(np.isclose(np.linalg.norm(V[:, :2], axis=1), 1))
    x = FixedSolver(L, loop, spd=False).solve(V[loop, :2])
    assert np.abs(x - V[:, :2]).max() < 1e-10


def test_fixed_solver_from_triplets_matches_sliced():
    from uvtool.operators.cotangent import cotangent_triplets

    V, F = synthetic.bumpy_disk(rings=8)
    n = len(V)
    known = np.array([0, 3, 9, n - 2])
    vals = np.random.default_rng(2).standard_normal((4, 2))
    a = FixedSolver(cotangent_stiffness(V, F), known).solve(vals)
    b = FixedSolver.from_triplets(n, *cotangent_triplets(V, F), known).solve(vals)
    assert np.abs(a - b).max() < 1e-10
    # half triplets, both orientations of the off-diagonal pairs mixed
    r, c, w = cotangent_triplets(V, F, half=True)
    flip = np.arange(len(r)) % 3 == 0
    r, c = np.where(flip, c, r), np.where(flip, r, c)
    h = FixedSolver.from_triplets(n, r, c, w, known, half=True)
    assert np.abs(a - h.solve(vals)).max() < 1e-10
    assert np.abs(h.Q_uk.toarray() - cotangent_stiffness(V, F).tocsr()[h.unknown][:, known].toarray()).max() < 1e-12


@pytest.mark.parametrize("backend", BACKENDS)
def test_fixed_solver_from_hermitian_half_triplets(backend):
    """Half triplets of a Hermitian matrix, stored in either orientation (conjugated), give its solve."""
    from uvtool.param.conformal import conformal_energy_matrix, conformal_triplets

    V, F = synthetic.bumpy_disk(rings=8)
    n = len(V)
    r, c, w = conformal_triplets(V, F)
    H = conformal_energy_matrix(V, F)
    assert abs(H - H.conj().T).max() == 0 and np.abs(H.imag).max() == 0.5
    flip = np.arange(len(r)) % 2 == 0
    r, c, w = np.where(flip, c, r), np.where(flip, r, c), np.where(flip, np.conj(w), w)
    known = np.array([1, 7, n - 3])
    vals = np.array([0.5 + 1j, -1.0, 2j])
    a = FixedSolver(H, known, backend=backend).solve(vals)
    h = FixedSolver.from_triplets(n, r, c, w, known, half=True, backend=backend)
    assert np.abs(a - h.solve(vals)).max() < 1e-10 * np.abs(a).max()
    assert np.abs(h.Q_uk.toarray() - H[h.unknown][:, known].toarray()).max() < 1e-12


@pytest.mark.parametrize("half", [False, True])
@pytest.mark.parametrize("complex_", [False, True])
def test_tiny_systems_factored_dense_equal_the_sparse_solve(monkeypatch, half, complex_):
    """At most `DENSE_MAX` unknowns: the dense Cholesky path (from the matrix or from full or
    half triplets, real or Hermitian) gives the sparse backend's solution; a backend asked
    for keeps the sparse path; a matrix that is not positive definite is refused."""
    import uvtool.solvers.cholesky as C
    from uvtool.errors import ProcessingError
    from uvtool.operators.cotangent import cotangent_triplets
    from uvtool.param.conformal import conformal_energy_matrix, conformal_triplets

    V, F = synthetic.bumpy_disk(rings=3)
    n = len(V)
    assert n - 3 <= C.DENSE_MAX
    known = np.array([0, 4, n - 1])
    if complex_:
        Q = conformal_energy_matrix(V, F)
        r, c, w = conformal_triplets(V, F)  # (half triplets)
        vals = np.array([0.5 + 1j, -1.0, 2j])
        if not half:  # the full set: each off-diagonal pair both ways
            off = r != c
            r, c, w = np.r_[r, c[off]], np.r_[c, r[off]], np.r_[w, np.conj(w[off])]
    else:
        Q = cotangent_stiffness(V, F)
        r, c, w = cotangent_triplets(V, F, half=half)
        vals = np.random.default_rng(1).standard_normal((3, 2))
    want = FixedSolver(Q, known, backend=QDLDL).solve(vals)
    assert FixedSolver(Q, known, backend=QDLDL).factor.backend.startswith("qdldl")
    for s in (FixedSolver(Q, known), FixedSolver.from_triplets(n, r, c, w, known, half=half)):
        assert s.factor.backend == "dense"
        assert np.abs(s.solve(vals) - want).max() < 1e-10 * np.abs(want).max()
    monkeypatch.setenv("UVTOOL_SPD_BACKEND", "qdldl")
    assert FixedSolver(Q, known).factor.backend.startswith("qdldl")
    monkeypatch.delenv("UVTOOL_SPD_BACKEND")
    with pytest.raises(ProcessingError):
        FixedSolver(-Q, known)
    with pytest.raises(ProcessingError):
        C.DenseSPD(np.array([[1.0, np.nan], [np.nan, 1.0]]))
