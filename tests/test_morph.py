"""Shape interpolation: analytic bars (bend, twist past 180 degrees), extrapolation, paths, CLI."""

import json
import os

import numpy as np
import pytest

from conftest import run, shared_mesh
from uvtool.energies import ShellTargets, shell_energy, shell_quantities, shell_residuals, shell_topology
from uvtool.errors import InputError
from uvtool.geometry.rotations import consistent_branches, nearest_branch, polar, rotation_exp, rotation_log
from uvtool.io import read_mesh, write_obj
from uvtool.morph.common import check_weights, path_weights, signed_volume
from uvtool.morph.registry import MORPH_METHODS
from uvtool.synthetic import bar, bend_bar, twist_bar

V, F, S = bar(40, 4)  # length 1, 658 vertices, 1312 faces


def rms(X, Y):
    return float(np.sqrt(np.mean(np.sum((X - Y) ** 2, axis=1))))


def shape_rms(X, Y):
    """RMS after removing the mean offset: the methods place a frame by blending centroids
    (a chord), while the exact half-bent bar's centroid lies on the arc."""
    return rms(X - X.mean(axis=0), Y - Y.mean(axis=0))


def _keys(fn, angle):
    return fn(V, S, 0.0), fn(V, S, angle)


@pytest.mark.parametrize("fn,deg", [(bend_bar, 120), (twist_bar, 135), (twist_bar, 270)])
def test_half_way_matches_the_exact_half_deformed_bar(fn, deg):
    A, B = _keys(fn, np.radians(deg))
    half = fn(V, S, np.radians(deg) / 2)
    for name in ("poisson", "shells"):
        X, _ = MORPH_METHODS[name]([A, B], F).frame([0.5, 0.5])
        assert shape_rms(X, half) < 0.01, name
        if fn is twist_bar:  # centroids on the axis: no placement question at all
            assert rms(X, half) < 0.01, name
    X, _ = MORPH_METHODS["linear"]([A, B], F).frame([0.5, 0.5])
    assert shape_rms(X, half) > 0.01


def test_twist_past_180_degrees_turns_the_way_it_moved():
    A, B = _keys(twist_bar, np.radians(270))
    X, _ = MORPH_METHODS["poisson"]([A, B], F).frame([0.5, 0.5])
    long_way = twist_bar(V, S, np.radians(135))
    short_way = twist_bar(V, S, np.radians(-45))  # what per-triangle shortest rotations give
    assert rms(X, long_way) < 0.005 and rms(X, short_way) > 0.02


def test_shells_extrapolates_the_bend_to_180_degrees():
    A, B = _keys(bend_bar, np.radians(120))
    X, info = MORPH_METHODS["shells"]([A, B], F).frame([-0.5, 1.5])
    assert shape_rms(X, bend_bar(V, S, np.pi)) < 0.02
    assert info["shell"]["energy"] <= info["shell"]["energy_start"]
    lin, _ = MORPH_METHODS["linear"]([A, B], F).frame([-0.5, 1.5])
    assert shape_rms(lin, bend_bar(V, S, np.pi)) > 0.02


@pytest.mark.parametrize("name", ["linear", "poisson", "shells"])
def test_keys_are_reproduced(name):
    A, B = _keys(bend_bar, np.radians(70))
    model = MORPH_METHODS[name]([A, B], F)
    for w, key in (([1.0, 0.0], A), ([0.0, 1.0], B)):
        X, _ = model.frame(w)
        assert rms(X, key) < 1e-6


def test_poisson_keeps_volume_where_linear_collapses():
    A, B = _keys(twist_bar, np.radians(270))
    v0 = signed_volume(A, F)
    lin, _ = MORPH_METHODS["linear"]([A, B], F).frame([0.5, 0.5])
    poi, _ = MORPH_METHODS["poisson"]([A, B], F).frame([0.5, 0.5])
    assert abs(signed_volume(poi, F) / v0 - 1) < 0.01
    assert signed_volume(lin, F) / v0 < 0.9


def test_three_keys_piecewise_smooth_and_fixed_weights():
    keys = [bend_bar(V, S, np.radians(a)) for a in (0, 60, 120)]
    model = MORPH_METHODS["poisson"](keys, F)
    X, _ = model.frame(path_weights(1.5, 3, "linear"))
    assert shape_rms(X, bend_bar(V, S, np.radians(90))) < 0.005
    Y, _ = model.frame(check_weights([0.0, 0.5, 0.5], 3))
    assert np.allclose(X, Y)
    for path in ("linear", "smooth"):
        for k in range(3):
            w = path_weights(k, 3, path)
            assert np.allclose(w, np.eye(3)[k])
        for t in np.linspace(-1, 3, 17):
            assert abs(path_weights(t, 3, path).sum() - 1) < 1e-12
    # the smooth path is C1 at the middle key, the linear one is not
    d = 1e-6
    slope = lambda p, t: (path_weights(t + d, 3, p) - path_weights(t - d, 3, p)) / (2 * d)  # noqa: E731
    assert np.allclose(slope("smooth", 1 - 1e-4), slope("smooth", 1 + 1e-4), atol=1e-3)
    assert not np.allclose(slope("linear", 1 - 1e-4), slope("linear", 1 + 1e-4), atol=1e-3)
    for bad in (-1.5, 3.5, np.nan):
        with pytest.raises(InputError):
            path_weights(bad, 3)
    for bad in ([0.5, 0.6, 0.0], [1.0, 0.0], [20.0, -19.0, 0.0]):
        with pytest.raises(InputError):
            check_weights(bad, 3)


def test_rotations_log_exp_polar_and_branches():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(500, 3))
    W *= (rng.uniform(0, np.pi, 500) / np.linalg.norm(W, axis=1))[:, None]
    assert np.allclose(rotation_log(rotation_exp(W)), W, atol=1e-12)
    R = rotation_exp(np.array([[np.pi, 0, 0], [0, 0, 0]]))
    assert np.allclose(np.abs(rotation_log(R)), [[np.pi, 0, 0], [0, 0, 0]])
    H = rng.normal(size=(50, 3, 3))
    Rp, Sp = polar(H)
    assert np.allclose(Rp @ Sp, H) and np.allclose(Sp, Sp.transpose(0, 2, 1))
    assert np.allclose(np.linalg.det(Rp), 1)
    w = nearest_branch(np.array([[0.0, 0.0, -np.pi / 2]]), np.array([[0.0, 0.0, 4.0]]))
    assert np.allclose(w, [[0, 0, 1.5 * np.pi]])
    # a chain of faces turning steadily to 300 degrees: principal logs jump, branches do not
    ang = np.radians(np.linspace(0, 300, 61))
    Wc = rotation_log(rotation_exp(np.c_[np.zeros(61), np.zeros(61), ang]))
    import scipy.sparse as sp

    chain = sp.diags([np.ones(60), np.ones(60)], [1, -1], shape=(61, 61)).tocsr()
    assert np.allclose(consistent_branches(Wc, chain)[:, 2], ang)


def test_shell_jacobian_matches_finite_differences():
    topo = shell_topology(F, len(V))
    Vb = bend_bar(V, S, 1.0)
    L, th, A = shell_quantities(Vb, topo)
    tg = ShellTargets(L * 1.05, th + 0.1, A * 0.9, lam=2.0)
    rng = np.random.default_rng(1)
    X = Vb + 1e-3 * rng.normal(size=Vb.shape)
    r, J = shell_residuals(X, topo, tg)
    assert abs(0.5 * r @ r - shell_energy(X, topo, tg)) < 1e-9 * (1 + shell_energy(X, topo, tg))
    d = 1e-7 * rng.normal(size=X.shape)
    rp, _ = shell_residuals(X + d, topo, tg, jacobian=False)
    rm, _ = shell_residuals(X - d, topo, tg, jacobian=False)
    assert np.abs((rp - rm) / 2 - J @ d.ravel()).max() < 1e-6 * np.abs(J @ d.ravel()).max()


@pytest.fixture
def bar_keys(tmp_path):
    A, B = _keys(bend_bar, np.radians(120))
    UV = np.c_[S, (V[:, 1] + V[:, 2]) * 5 + 0.5]
    pa, pb = tmp_path / "a.obj", tmp_path / "b.obj"
    write_obj(pa, A, F, UV=UV, FUV=F)
    write_obj(pb, B, F)
    return pa, pb, UV


def test_cli_writes_frames_with_the_first_keys_faces_and_uvs(capfd, tmp_path, bar_keys):
    pa, pb, UV = bar_keys
    out, rep = tmp_path / "frames", tmp_path / "r.json"
    code, _, err = run(capfd, "morph", pa, pb, "-o", out, "--t", "0,0.5,1.5", "--report", rep)
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert [f["t"] for f in r["frames"]] == [0.0, 0.5, 1.5]
    names = sorted(os.listdir(out))
    assert names == ["frame_0000.obj", "frame_0001.obj", "frame_0002.obj"]
    m = read_mesh(out / names[1], with_uv=True)
    assert np.array_equal(m.F, F) and np.allclose(m.UV, UV) and np.array_equal(m.FUV, F)
    assert shape_rms(m.V, bend_bar(V, S, np.radians(60))) < 0.01
    first = read_mesh(out / names[0])
    assert np.allclose(first.V, read_mesh(pa).V, atol=1e-9)
    # deterministic
    out2 = tmp_path / "again"
    assert run(capfd, "morph", pa, pb, "-o", out2, "--t", "0,0.5,1.5")[0] == 0
    assert all((out / n).read_bytes() == (out2 / n).read_bytes() for n in names)


def test_cli_frames_ply_and_methods(capfd, tmp_path, bar_keys):
    pa, pb, _ = bar_keys
    for method in ("linear", "shells"):
        out = tmp_path / method
        code, stdout, err = run(capfd, "morph", pa, pb, "-o", out, "--frames", "3", "-m", method, "--format",
                                "ply", "--json", "--prefix", "bar")
        assert code == 0, err
        assert sorted(os.listdir(out)) == ["bar_0000.ply", "bar_0001.ply", "bar_0002.ply"]
        assert json.loads(stdout)["method"] == method


@pytest.mark.parametrize("case,message", [
    ("vertices", "vertices"), ("faces", "face list differs"), ("t", "out of range"),
    ("weights", "sum to 1"), ("one", "at least two keys"), ("both", "only one of"),
])
def test_cli_bad_input_one_line_exit_2_nothing_written(capfd, tmp_path, bar_keys, case, message):
    pa, pb, _ = bar_keys
    other = tmp_path / "other.obj"
    if case == "vertices":
        Vc, Fc, _ = bar(20, 4)
        write_obj(other, Vc, Fc)
    elif case == "faces":
        write_obj(other, V, F[:, [1, 2, 0]][::-1].copy())
    else:
        other = pb
    args = {"t": ["--t", "0.5,2.5"], "weights": ["--weights", "0.3,0.3"], "both": ["--frames", "3", "--t", "0.5"]}
    keys = [pa] if case == "one" else [pa, other]
    out = tmp_path / "frames"
    code, _, err = run(capfd, "morph", *keys, "-o", out, *args.get(case, []))
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_shared_cat_poses_keep_volume():
    ref = read_mesh(shared_mesh("poses/cat/cat-reference.obj"))
    pose = read_mesh(shared_mesh("poses/cat/cat-05.obj"))
    v = signed_volume(ref.V, ref.F)
    lin, _ = MORPH_METHODS["linear"]([ref.V, pose.V], ref.F).frame([0.5, 0.5])
    poi, _ = MORPH_METHODS["poisson"]([ref.V, pose.V], ref.F).frame([0.5, 0.5])
    assert abs(signed_volume(poi, ref.F) / v - 1) < 0.05
    assert signed_volume(lin, ref.F) / v < 0.8
