"""Discrete operators (`uvtool.operators`): hand-computed cases, invariants, second computations."""

import numpy as np

from uvtool import synthetic
from uvtool.geometry.measures import face_areas
from uvtool.operators import (
    cotangent_stiffness,
    divergence,
    gradient,
    mass_matrix,
    uniform_laplacian,
)
from uvtool.operators.mass import face_mass_matrix


def right_triangle():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    return V, np.array([[0, 1, 2]])


def test_cotangent_stiffness_right_triangle_by_hand():
    V, F = right_triangle()
    S = cotangent_stiffness(V, F).toarray()
    # angles: 90 at v0, 45 at v1 and v2; S_ij = -cot(opposite)/2
    expected = np.array([[1.0, -0.5, -0.5], [-0.5, 0.5, 0.0], [-0.5, 0.0, 0.5]])
    assert np.allclose(S, expected)


def test_stiffness_is_psd_with_constant_kernel_and_equals_gradient_form():
    V, F = synthetic.bumpy_disk(rings=8)
    S = cotangent_stiffness(V, F)
    assert abs(S - S.T).max() < 1e-12
    assert np.abs(S @ np.ones(len(V))).max() < 1e-10
    G = gradient(V, F)
    MF = face_mass_matrix(V, F, 3)
    assert abs(G.T @ MF @ G - S).max() < 1e-9
    ev = np.linalg.eigvalsh(S.toarray())
    assert ev.min() > -1e-9


def test_dirichlet_energy_of_linear_function_is_area_times_gradient_squared():
    V, F = synthetic.planar_disk(rings=6)
    u = 2.0 * V[:, 0] - 3.0 * V[:, 1]
    area = face_areas(V, F).sum()
    assert np.isclose(u @ cotangent_stiffness(V, F) @ u, area * 13.0)


def test_gradient_of_linear_function_is_exact():
    V, F = synthetic.bumpy_disk(rings=5)
    V2 = V.copy()
    V2[:, 2] = 0.0  # planar
    u = 0.5 * V2[:, 0] + 2.0 * V2[:, 1]
    g = (gradient(V2, F) @ u).reshape(3, -1).T
    assert np.allclose(g, [0.5, 2.0, 0.0])


def test_divergence_of_gradient_is_minus_stiffness():
    V, F = synthetic.bumpy_disk(rings=6)
    assert abs(divergence(V, F) @ gradient(V, F) + cotangent_stiffness(V, F)).max() < 1e-9


def test_mass_matrices_integrate_area():
    V, F = synthetic.bumpy_disk(rings=6)
    A = face_areas(V, F).sum()
    one = np.ones(len(V))
    for kind in ("lumped", "full"):
        M = mass_matrix(V, F, kind)
        assert np.isclose(one @ M @ one, A)
    # the full mass matrix integrates products of linear functions exactly: int x dA on the plane
    P, Fp = synthetic.planar_disk(rings=6)
    x = P[:, 0] + 1.0
    assert np.isclose(one @ mass_matrix(P, Fp, "full") @ x, face_areas(P, Fp).sum())


def test_uniform_laplacian_counts_neighbours():
    F = np.array([[0, 1, 2], [0, 2, 3]])
    L = uniform_laplacian(F, 4).toarray()
    assert np.allclose(np.diag(L), [3, 2, 3, 2])
    assert np.allclose(L.sum(axis=1), 0)


def test_corner_angles_match_arccos_and_sum_to_pi():
    from uvtool.operators.cotangent import corner_angles

    rng = np.random.default_rng(4)
    V = rng.normal(size=(60, 3))
    F = rng.integers(0, 60, size=(80, 3))
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    th = corner_angles(V, F)
    for k in range(3):
        a = V[F[:, (k + 1) % 3]] - V[F[:, k]]
        b = V[F[:, (k + 2) % 3]] - V[F[:, k]]
        cos = np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        assert np.allclose(th[:, k], np.arccos(np.clip(cos, -1, 1)), atol=1e-9)
    assert np.allclose(th.sum(1), np.pi)
