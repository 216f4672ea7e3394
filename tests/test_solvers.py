import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from uvtool import synthetic
from uvtool.errors import ProcessingError
from uvtool.operators import cotangent_stiffness, mass_matrix
from uvtool.solvers import FixedSolver, KKTSolver, SPDSolver, TripletPattern, soft_constraint_system


def spd_matrix():
    V, F = synthetic.bumpy_disk(rings=10)
    return (cotangent_stiffness(V, F) + mass_matrix(V, F)).tocsr()


@pytest.mark.parametrize("backend", ["cholmod", "cholespy", "ldl"])
def test_spd_solver_matches_splu(backend):
    A = spd_matrix()
    B = np.random.default_rng(0).standard_normal((A.shape[0], 3))
    X = SPDSolver(A, backend=backend).solve(B)
    ref = spla.splu(A.tocsc()).solve(B)
    assert np.abs(X - ref).max() < 1e-9 * np.abs(ref).max()
    x1 = SPDSolver(A, backend=backend).solve(B[:, 0])
    assert x1.shape == (A.shape[0],) and np.allclose(x1, ref[:, 0])


@pytest.mark.parametrize("backend", ["cholmod", "cholespy", "ldl"])
def test_spd_solver_refuses_indefinite(backend):
    A = sp.diags([1.0, 2.0, -1.0]).tocsr()
    with pytest.raises(ProcessingError):
        SPDSolver(A, backend=backend)


@pytest.mark.parametrize("backend", ["cholmod", "cholespy", "ldl"])
def test_refactor_and_from_upper(backend):
    A = spd_matrix()
    s = SPDSolver.from_upper(sp.triu(A, format="csc"), backend=backend)
    b = np.ones(A.shape[0])
    assert np.allclose(A @ s.solve(b), b)
    s.refactor(sp.triu(2 * A, format="csc"))
    assert np.allclose(2 * A @ s.solve(b), b)


def hermitian_matrix():
    """SPD real part plus an antisymmetric imaginary part: Hermitian positive definite."""
    A = spd_matrix()
    K = sp.triu(A, k=1) * 0.1
    return (A + 0.1 * A.diagonal().mean() * sp.identity(A.shape[0]) + 1j * (K - K.T)).tocsc()


def test_hermitian_solver_matches_splu_and_refactors():
    H = hermitian_matrix()
    assert abs(H - H.conj().T).max() == 0
    rng = np.random.default_rng(1)
    B = rng.standard_normal((H.shape[0], 2)) + 1j * rng.standard_normal((H.shape[0], 2))
    s = SPDSolver(H)
    ref = spla.splu(H).solve(B)
    assert np.abs(s.solve(B) - ref).max() < 1e-9 * np.abs(ref).max()
    assert np.allclose(s.solve(B[:, 1]), ref[:, 1])
    s.refactor(sp.triu(3 * H, format="csc"))
    assert np.abs(s.solve(B) - ref / 3).max() < 1e-9 * np.abs(ref).max()
    with pytest.raises(ValueError):
        SPDSolver(H, backend="ldl")


def test_hermitian_solver_refuses_indefinite():
    H = sp.csc_matrix(np.array([[1.0, 2j], [-2j, 1.0]]))  # eigenvalues -1 and 3
    with pytest.raises(ProcessingError):
        SPDSolver(H)


def test_real_matrix_complex_rhs_and_complex_fixed_solver():
    """A complex right-hand side on a real factor; complex pinned values through FixedSolver."""
    A = spd_matrix()
    b = np.arange(A.shape[0]) * (1 + 2j)
    x = SPDSolver(A).solve(b)
    assert np.allclose(A @ x, b)
    H = hermitian_matrix()
    n = H.shape[0]
    known = np.array([0, n // 2])
    vals = np.array([1 + 1j, -2.0 + 0.5j])
    z = FixedSolver(H, known).solve(vals)
    free = np.setdiff1d(np.arange(n), known)
    assert np.allclose(z[known], vals)
    assert np.abs((H @ z)[free]).max() < 1e-9 * np.abs(H @ z).max()  # stationary in the free unknowns


def test_triplet_pattern_sums_duplicates_in_csc_order():
    rows = np.array([0, 1, 1, 0, 2])
    cols = np.array([0, 1, 1, 2, 2])
    vals = np.array([1.0, 2, 3, 4, 5])
    M = TripletPattern(rows, cols, 3).csc(vals)
    assert np.allclose(M.toarray(), sp.coo_matrix((vals, (rows, cols)), shape=(3, 3)).toarray())


def test_three_constraint_forms_agree():
    """Elimination, KKT and a stiff penalty give the same constrained minimizer."""
    V, F = synthetic.bumpy_disk(rings=8)
    n = len(V)
    Q = cotangent_stiffness(V, F)
    c = np.sin(V[:, 0] * 3)
    known = np.array([0, 5, 17, n - 1])
    vals = np.array([1.0, -2.0, 0.5, 3.0])
    x_elim = FixedSolver(Q, known).solve(vals, c)
    assert np.allclose(x_elim[known], vals)
    A = sp.coo_matrix((np.ones(4), (np.arange(4), known)), shape=(4, n))
    x_kkt, mu = KKTSolver(Q, A).solve(vals, c)
    assert np.abs(x_kkt - x_elim).max() < 1e-8
    H, rhs = soft_constraint_system(Q, A, vals, 1e8, c)
    x_soft = SPDSolver(H).solve(rhs)
    assert np.abs(x_soft - x_elim).max() < 1e-4
    # the gradient at the optimum is balanced by the multipliers: Q x + c + A^T mu = 0
    assert np.abs(Q @ x_kkt + c + A.T @ mu).max() < 1e-8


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


def test_fixed_solver_from_hermitian_half_triplets():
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
    a = FixedSolver(H, known).solve(vals)
    h = FixedSolver.from_triplets(n, r, c, w, known, half=True)
    assert np.abs(a - h.solve(vals)).max() < 1e-10 * np.abs(a).max()
    assert np.abs(h.Q_uk.toarray() - H[h.unknown][:, known].toarray()).max() < 1e-12


def test_cholmod_refactor_with_a_new_pattern_redoes_the_analysis():
    """Same pattern: values swapped in place; another pattern (or an indefinite matrix) is not mistaken for it."""
    A = spd_matrix()
    s = SPDSolver.from_upper(sp.triu(A, format="csc"))
    b = np.ones(A.shape[0])
    B = (A + sp.diags(np.ones(A.shape[0] - 5), 5) + sp.diags(np.ones(A.shape[0] - 5), -5)
         + 20 * sp.identity(A.shape[0])).tocsr()  # new off-diagonals: another pattern
    s.refactor(sp.triu(B, format="csc"))
    assert np.allclose(B @ s.solve(b), b)
    s.refactor(sp.triu(3 * B, format="csc"))
    assert np.allclose(3 * B @ s.solve(b), b)
    with pytest.raises(ProcessingError):
        s.refactor(sp.triu(-B, format="csc"))
