"""Parameterization methods (`uvtool.param`): reproduction, conformality, flip-free maps."""

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.metrics.distortion import distortion_metrics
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
    UV = METHODS[name](V, F, boundary_uv=V[loop, :2], loop=loop)
    assert np.abs(UV - V[:, :2]).max() < 1e-9


def test_tutte_does_not_reproduce_a_planar_mesh():
    V, F = synthetic.planar_disk(rings=12, jitter=0.6)
    loop = boundary_loops(F)[0]
    UV = METHODS["tutte"](V, F, boundary_uv=V[loop, :2], loop=loop)
    assert np.abs(UV - V[:, :2]).max() > 1e-3


@pytest.mark.parametrize("name", ["lscm", "dcp", "scp", "bff", "projection", "abf", "mips", "cetm"])
def test_conformal_methods_reproduce_planar_mesh_up_to_similarity(name):
    V, F = synthetic.planar_disk(rings=10, jitter=0.6)
    UV = METHODS[name](V, F)
    assert similarity_residual(UV, V[:, :2]) < 1e-8


def test_lscm_and_dcp_agree():
    V, F = synthetic.bumpy_disk(rings=15)
    a = METHODS["lscm"](V, F)
    b = METHODS["dcp"](V, F)
    assert np.abs(a - b).max() < 1e-8 * np.abs(a).max()


@pytest.mark.parametrize("patch", ["cylinder", "cone"])
@pytest.mark.parametrize("name", ["lscm", "arap", "slim", "scp", "dcp", "bff", "abf", "cetm"])
def test_developable_patch_unrolls_isometrically(patch, name):
    V, F = synthetic.cylinder_patch(30, 15) if patch == "cylinder" else synthetic.cone_patch(30, 15)
    UV = METHODS[name](V, F)
    m = distortion_metrics(V, F, UV)
    assert m["flipped"] == 0
    assert abs(m["stretch_l2"] - 1) < 1e-3
    if name in ("arap", "slim", "bff", "abf", "cetm"):  # isometric, not up to scale (abf, cetm: by the area)
        assert abs(m["uv_area_ratio"] - 1) < 1e-3


@pytest.mark.parametrize("name", sorted(m for m in METHODS if METHODS[m].kind != "closed"))
@pytest.mark.parametrize("boundary", ["circle", "square"])
def test_every_method_gives_a_flip_free_map_of_a_bumpy_disk(name, boundary):
    V, F = synthetic.bumpy_disk(rings=12, height=0.3)
    opts = {"boundary": boundary} if "boundary" in METHODS[name].options else {}
    UV = METHODS[name](V, F, **opts)
    m = distortion_metrics(V, F, UV)
    assert m["flipped"] == 0 and m["boundary_self_intersections"] == 0


def test_bff_on_a_curved_disk_keeps_boundary_lengths_is_conformal_and_least_area_distorting():
    """BFF with zero boundary scale factors: every boundary edge keeps its 3D length (up to the
    closing step, reported), the map is as conformal as LSCM's, and its area distortion (the
    spread of log(s1 s2)) is below LSCM's, which the conformal map with u = 0 on the boundary
    minimizes (Springborn et al. 2008)."""
    from uvtool.geometry import local_gradients, jacobians, svd_2x2

    V, F = synthetic.bumpy_disk(rings=18, height=0.35)
    info = {}
    UV = METHODS["bff"](V, F, info=info)
    loop = boundary_loops(F)[0]
    nxt = np.roll(loop, -1)
    ratio = np.linalg.norm(UV[nxt] - UV[loop], axis=1) / np.linalg.norm(V[nxt] - V[loop], axis=1)
    assert np.abs(ratio - 1).max() <= info["closing_change"] + 1e-9 and info["closing_change"] < 0.05
    G, A = local_gradients(V, F)
    spread = {}
    for name, X in (("bff", UV), ("lscm", METHODS["lscm"](V, F))):
        m = distortion_metrics(V, F, X)
        assert m["flipped"] == 0
        _, s, _ = svd_2x2(jacobians(G, X, F))
        s = s * np.sqrt(A.sum() / np.sum(A * s[:, 0] * s[:, 1]))  # the same total area
        logarea = np.log(s[:, 0] * s[:, 1])
        spread[name] = np.sqrt(np.sum(A * (logarea - np.sum(A * logarea) / A.sum()) ** 2) / A.sum())
        spread[name + " conformal"] = float(np.sum(A * s[:, 0] / s[:, 1]) / A.sum())
    assert spread["bff conformal"] <= spread["lscm conformal"]
    assert spread["bff"] < spread["lscm"]



def test_projection_of_a_tilted_planar_disk_is_a_rigid_motion_counter_clockwise():
    V, F = synthetic.planar_disk(rings=8, jitter=0.5)
    R, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    UV = METHODS["projection"](V @ R.T + [3.0, -2.0, 5.0], F)
    E = np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]
    assert np.allclose(np.linalg.norm(UV[E[:, 0]] - UV[E[:, 1]], axis=1),
                       np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1), atol=1e-12)
    from uvtool.geometry.measures import signed_doublearea_2d
    assert (signed_doublearea_2d(UV, F) > 0).all()


def test_arap_of_a_small_chart_dense_equals_sparse(monkeypatch):
    """A chart of at most `DENSE_MAX` + 1 vertices runs ARAP on dense matrices: the same map
    as the sparse path (to rounding), the same iterations."""
    import uvtool.param.arap as A

    V, F = synthetic.bumpy_disk(rings=3)
    assert len(V) <= A.DENSE_MAX + 1
    out = []
    for dense_max in (A.DENSE_MAX, -10):
        monkeypatch.setattr(A, "DENSE_MAX", dense_max)
        info = {}
        out.append((A.arap(V, F, info=info), info["iterations"]))
    (a, ia), (b, ib) = out
    assert ia == ib and ia > 1
    assert np.abs(a - b).max() < 1e-9 * np.abs(b).max()
