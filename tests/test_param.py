"""Parameterization methods against analytic ground truth."""

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.metrics import distortion_metrics
from uvtool.param import METHODS
from uvtool.topology import boundary_loops


def similarity_residual(X, Y):
    """RMS residual of the best similarity (rotation, uniform scale, translation) taking X to Y."""
    Xc, Yc = X - X.mean(0), Y - Y.mean(0)
    # complex least squares: Y = a X + b with complex a
    x = Xc[:, 0] + 1j * Xc[:, 1]
    y = Yc[:, 0] + 1j * Yc[:, 1]
    a = np.vdot(x, y) / np.vdot(x, x)
    return np.sqrt(np.mean(np.abs(a * x - y) ** 2)) / np.sqrt(np.mean(np.abs(y) ** 2))


@pytest.mark.parametrize("name", ["harmonic", "mean-value"])
def test_planar_mesh_with_own_boundary_is_reproduced(name):
    V, F = synthetic.planar_disk(rings=12, jitter=0.6)
    loop = boundary_loops(F)[0]
    UV = METHODS[name].func(V, F, boundary_uv=V[loop, :2], loop=loop)
    assert np.abs(UV - V[:, :2]).max() < 1e-9


def test_tutte_does_not_reproduce_a_planar_mesh():
    V, F = synthetic.planar_disk(rings=12, jitter=0.6)
    loop = boundary_loops(F)[0]
    UV = METHODS["tutte"].func(V, F, boundary_uv=V[loop, :2], loop=loop)
    assert np.abs(UV - V[:, :2]).max() > 1e-3


@pytest.mark.parametrize("name", ["lscm", "dcp", "scp"])
def test_conformal_methods_reproduce_planar_mesh_up_to_similarity(name):
    V, F = synthetic.planar_disk(rings=10, jitter=0.6)
    UV = METHODS[name].func(V, F)
    assert similarity_residual(UV, V[:, :2]) < 1e-8


def test_conformal_energy_matrix_is_the_cauchy_riemann_residual():
    """``1/2 z^H H z`` equals the per-face sum of A_f |(u_x - v_y, u_y + v_x)|^2 / 2, by a loop."""
    from uvtool.param.conformal import conformal_energy_matrix, real_form

    V, F = synthetic.bumpy_disk(rings=5)
    F = np.concatenate([F, [[0, 0, 1]]])  # a degenerate face contributes nothing
    rng = np.random.default_rng(3)
    u, v = rng.standard_normal(len(V)), rng.standard_normal(len(V))
    ref = 0.0
    for f in F:
        P = V[f]
        e1, e2 = P[1] - P[0], P[2] - P[0]
        nrm = np.cross(e1, e2)
        area = np.linalg.norm(nrm) / 2
        if area == 0:
            continue
        x = e1 / np.linalg.norm(e1)
        y = np.cross(nrm / np.linalg.norm(nrm), x)
        # gradients in the face frame from the 2x2 system [e1; e2] g = [du1; du2]
        E = np.array([[e1 @ x, e1 @ y], [e2 @ x, e2 @ y]])
        gu = np.linalg.solve(E, [u[f[1]] - u[f[0]], u[f[2]] - u[f[0]]])
        gv = np.linalg.solve(E, [v[f[1]] - v[f[0]], v[f[2]] - v[f[0]]])
        ref += 0.5 * area * ((gu[0] - gv[1]) ** 2 + (gu[1] + gv[0]) ** 2)
    H = conformal_energy_matrix(V, F)
    z = u + 1j * v
    assert abs(0.5 * np.vdot(z, H @ z).real - ref) < 1e-10 * ref
    assert abs(np.vdot(z, H @ z).imag) < 1e-10 * ref
    x = np.concatenate([u, v])
    assert abs(0.5 * x @ (real_form(H) @ x) - ref) < 1e-10 * ref


def test_lscm_and_dcp_agree():
    V, F = synthetic.bumpy_disk(rings=15)
    a = METHODS["lscm"].func(V, F)
    b = METHODS["dcp"].func(V, F)
    assert np.abs(a - b).max() < 1e-8 * np.abs(a).max()


@pytest.mark.parametrize("patch", ["cylinder", "cone"])
@pytest.mark.parametrize("name", ["lscm", "arap", "slim", "scp", "dcp"])
def test_developable_patch_unrolls_isometrically(patch, name):
    V, F = synthetic.cylinder_patch(30, 15) if patch == "cylinder" else synthetic.cone_patch(30, 15)
    UV = METHODS[name].func(V, F)
    m = distortion_metrics(V, F, UV)
    assert m["flipped"] == 0
    assert abs(m["stretch_l2"] - 1) < 1e-3
    if name in ("arap", "slim"):  # these are isometric, not just up to scale
        assert abs(m["uv_area_ratio"] - 1) < 1e-3


@pytest.mark.parametrize("name", sorted(METHODS))
@pytest.mark.parametrize("boundary", ["circle", "square"])
def test_every_method_gives_a_flip_free_map_of_a_bumpy_disk(name, boundary):
    V, F = synthetic.bumpy_disk(rings=12, height=0.3)
    opts = {"boundary": boundary} if "boundary" in METHODS[name].options else {}
    UV = METHODS[name].func(V, F, **opts)
    m = distortion_metrics(V, F, UV)
    assert m["flipped"] == 0 and m["boundary_self_intersections"] == 0


def test_slim_decreases_energy_and_never_flips():
    from uvtool.param.slim import slim

    V, F = synthetic.bumpy_disk(rings=15, height=0.5)
    info = {}
    UV = slim(V, F, iterations=15, info=info)
    E = info["energy"]
    assert all(b <= a for a, b in zip(E, E[1:])) and E[-1] < E[0]
    assert distortion_metrics(V, F, UV)["flipped"] == 0


def test_slim_exact_and_block_solves_reach_the_same_energy():
    from uvtool.param.slim import slim

    V, F = synthetic.bumpy_disk(rings=10, height=0.4)
    ia, ib = {}, {}
    slim(V, F, iterations=200, tol=1e-10, info=ia, solve="exact")
    slim(V, F, iterations=200, tol=1e-10, info=ib, solve="block")
    assert abs(ia["energy"][-1] - ib["energy"][-1]) < 1e-4 * ia["energy"][-1]


def test_square_boundary_is_a_strictly_convex_bowed_square():
    from uvtool.param.boundary import SQUARE_BOW, boundary_to_square

    V, F = synthetic.planar_disk(rings=6)
    loop = boundary_loops(F)[0]
    P = boundary_to_square(V, loop)
    assert P.min() >= -SQUARE_BOW - 1e-12 and P.max() <= 1 + SQUARE_BOW + 1e-12
    # strictly convex and counter-clockwise: every turn is a strict left turn
    d1 = np.roll(P, -1, axis=0) - P
    d2 = np.roll(P, -2, axis=0) - np.roll(P, -1, axis=0)
    assert np.all(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] > 0)
