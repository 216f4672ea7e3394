"""Deformation methods (`uvtool.deform.methods`): constraints, rest shape, libigl's ARAP, SR-ARAP."""


import numpy as np
import pytest
from conftest import handles_spec, shared_mesh

from uvtool.deform.methods import Arap
from uvtool.deform.registry import DEFORM_METHODS
from uvtool.io import read_mesh
from uvtool.jobs.deform import read_handles
from uvtool.metrics.deformation import deformation_metrics
from uvtool.synthetic import bar

V, F, S = bar(30, 4)  # along x, length 1


@pytest.mark.parametrize("name", list(DEFORM_METHODS))
def test_every_method_meets_hard_constraints_and_keeps_rest_shape(tmp_path, name):
    h = read_handles(handles_spec(tmp_path, angle=60), V)
    ids = h.constrained()
    model = DEFORM_METHODS[name](V, F, ids, handles=h)
    X, _ = model.solve(h.targets(V, 1.0), fraction=1.0)
    bb = np.linalg.norm(np.ptp(V, axis=0))
    assert np.abs(X[ids] - h.targets(V)).max() < 1e-8 * bb
    # handles at rest: the rest shape is the solution
    R, _ = model.solve(V[ids], fraction=0.0)
    assert np.abs(R - V).max() < 1e-6 * bb


def test_soft_constraints_approach_hard_ones_with_the_weight(tmp_path):
    h = read_handles(handles_spec(tmp_path, angle=30), V)
    ids, T = h.constrained(), h.targets(V)
    errs = []
    for w in (1e0, 1e3, 1e6):
        X, _ = DEFORM_METHODS["bilaplacian"](V, F, ids, weight=w).solve(T)
        errs.append(np.abs(X[ids] - T).max())
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-4


def test_arap_agrees_with_libigl(tmp_path):
    igl = pytest.importorskip("igl")
    h = read_handles(handles_spec(tmp_path, angle=45), V)
    ids = h.constrained()
    T = h.targets(V)
    X, _ = Arap(V, F, ids, iterations=10, tol=0.0, smoothness=0.0).solve(T)
    data = igl.ARAPData()
    data.energy = igl.ARAP_ENERGY_TYPE_SPOKES
    data.max_iter = 10
    igl.arap_precomputation(V, F, 3, ids.astype(np.int32), data)
    U0 = V.copy()
    U0[ids] = T
    Y = igl.arap_solve(T, data, U0)
    bb = np.linalg.norm(np.ptp(V, axis=0))
    assert np.abs(X - Y).max() < 1e-5 * bb
    # and ARAP is not the linear answer (the comparison can fail)
    L, _ = DEFORM_METHODS["bilaplacian"](V, F, ids).solve(T)
    assert np.abs(L - Y).max() > 1e-3 * bb


def test_nonlinear_methods_keep_lengths_under_large_rotation(tmp_path):
    h = read_handles(handles_spec(tmp_path, angle=150), V)
    ids = h.constrained()
    out = {}
    for name in ("bilaplacian", "arap"):
        model = DEFORM_METHODS[name](V, F, ids, handles=h)
        X = None
        for s in np.linspace(0.125, 1, 8):
            X, _ = model.solve(h.targets(V, s), init=X, fraction=s)
        out[name] = deformation_metrics(V, X, F)
    assert out["arap"]["edge_length_change_mean"] < 0.7 * out["bilaplacian"]["edge_length_change_mean"]


def _rotation(rng):
    q = rng.normal(size=4)
    a, b, c, d = q / np.linalg.norm(q)
    return np.array([[a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
                     [2 * (b * c + a * d), a * a - b * b + c * c - d * d, 2 * (c * d - a * b)],
                     [2 * (b * d - a * c), 2 * (c * d + a * b), a * a - b * b - c * c + d * d]])


def test_smooth_arap_local_step_is_optimal_per_vertex():
    """Each R_i maximizes tr(R_i M_i), M_i = sum_j w_ij e_ij e~_ij^T + 2 b_ij R_j^T built by a loop."""
    rng = np.random.default_rng(3)
    model = Arap(V, F, [0], smoothness=0.05)
    X = V + 0.02 * rng.normal(size=V.shape)
    Rn = np.stack([_rotation(rng) for _ in range(len(V))])
    R, _ = model.rotations(X, Rn)
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    M = np.zeros((len(V), 3, 3))
    for i, j, w in zip(model.i, model.j, model.w):
        M[i] += w * np.outer(V[i] - V[j], X[i] - X[j]) + 2 * 0.05 * area * max(w, 0) * Rn[j].T
    for i in rng.choice(len(V), 20, replace=False):
        best = np.trace(R[i] @ M[i])
        assert np.isclose(np.linalg.det(R[i]), 1) and np.allclose(R[i] @ R[i].T, np.eye(3))
        for _ in range(30):  # no other rotation does better
            assert np.trace(_rotation(rng) @ M[i]) <= best + 1e-12 * abs(best)
    # without the neighbours' rotations (first iteration) it is plain ARAP's local step
    assert np.allclose(model.rotations(X)[0], Arap(V, F, [0], smoothness=0).rotations(X, Rn)[0])


def test_smooth_arap_is_scale_free(tmp_path):
    h = read_handles(handles_spec(tmp_path, angle=120), V)
    ids, T = h.constrained(), h.targets(V)
    X, _ = Arap(V, F, ids, handles=h, iterations=30, tol=0).solve(T)
    # the same handles (a rotation about the origin commutes with the scaling)
    Y, _ = Arap(1000 * V, F, ids, handles=h, iterations=30, tol=0).solve(1000 * T)
    assert np.abs(Y / 1000 - X).max() < 1e-8
    Z, _ = Arap(V, F, ids, handles=h, iterations=30, tol=0, smoothness=0).solve(T)
    assert np.abs(Z - X).max() > 1e-4  # and the term does something


def test_smooth_arap_bends_the_survey_cylinder_without_a_crease():
    """Plain ARAP kinks the survey's cylinder under its 120-degree bend; SR-ARAP does not, and
    beats the bi-Laplacian on both edge lengths and dihedral angles."""
    mesh = shared_mesh("deform/cylinder.off")
    m = read_mesh(mesh)
    Vc, Fc = np.asarray(m.V, dtype=np.float64), np.asarray(m.F, dtype=np.int64)
    h = read_handles(mesh.with_suffix(".sel"), Vc)
    ids, T = h.constrained(), h.targets(Vc)
    out = {}
    for label, name, opts in (("plain", "arap", {"smoothness": 0}), ("smooth", "arap", {}),
                              ("bilaplacian", "bilaplacian", {})):
        X, _ = DEFORM_METHODS[name](Vc, Fc, ids, handles=h, **opts).solve(T)
        out[label] = deformation_metrics(Vc, X, Fc)
    dih = {k: v["dihedral_change_p99_deg"] for k, v in out.items()}
    edge = {k: v["edge_length_change_p99"] for k, v in out.items()}
    assert dih["plain"] > 3 * dih["smooth"] and dih["bilaplacian"] > 3 * dih["smooth"], dih
    assert edge["smooth"] < edge["bilaplacian"], edge
