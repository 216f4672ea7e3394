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


@pytest.mark.parametrize("backend", ["cholmod", "ldl"])
def test_spd_solver_matches_splu(backend):
    A = spd_matrix()
    B = np.random.default_rng(0).standard_normal((A.shape[0], 3))
    X = SPDSolver(A, backend=backend).solve(B)
    ref = spla.splu(A.tocsc()).solve(B)
    assert np.abs(X - ref).max() < 1e-9 * np.abs(ref).max()
    x1 = SPDSolver(A, backend=backend).solve(B[:, 0])
    assert x1.shape == (A.shape[0],) and np.allclose(x1, ref[:, 0])


@pytest.mark.parametrize("backend", ["cholmod", "ldl"])
def test_spd_solver_refuses_indefinite(backend):
    A = sp.diags([1.0, 2.0, -1.0]).tocsr()
    with pytest.raises(ProcessingError):
        SPDSolver(A, backend=backend)


@pytest.mark.parametrize("backend", ["cholmod", "ldl"])
def test_refactor_and_from_upper(backend):
    A = spd_matrix()
    s = SPDSolver.from_upper(sp.triu(A, format="csc"), backend=backend)
    b = np.ones(A.shape[0])
    assert np.allclose(A @ s.solve(b), b)
    s.refactor(sp.triu(2 * A, format="csc"))
    assert np.allclose(2 * A @ s.solve(b), b)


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
