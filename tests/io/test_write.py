"""Writing meshes and files atomically (`uvtool.io.write`, `uvtool.io.atomic`)."""

import os

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.io import read_mesh, write_json, write_obj, write_ply
from uvtool.io.atomic import atomic_write


def test_obj_roundtrip_is_exact_with_seams(tmp_path):
    V = np.random.default_rng(0).random((4, 3)) * 1e3 + 1 / 3
    F = np.array([[0, 1, 2], [0, 2, 3]])
    UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], dtype=float)
    FUV = np.array([[0, 1, 2], [4, 2, 3]])  # vertex 0 has two UVs: a seam
    p = tmp_path / "m.obj"
    write_obj(p, V, F, UV, FUV)
    m = read_mesh(p, with_uv=True)
    assert np.array_equal(m.V, V) and np.array_equal(m.F, F)
    assert np.allclose(m.UV[m.FUV], UV[FUV])


def test_ply_roundtrip_per_vertex_and_per_corner(tmp_path):
    import trimesh

    V, F = synthetic.planar_disk(rings=3)
    UV = V[:, :2] * 0.5 + 0.5
    p = tmp_path / "a.ply"
    write_ply(p, V, F, UV)
    m = read_mesh(p, with_uv=True)
    assert np.array_equal(m.V, V) and np.array_equal(m.F, F) and np.allclose(m.UV, UV)
    # a seam on every edge: each corner its own UV, so every vertex is split per corner; the
    # file's vertices come first, in order, and every reader sees per-vertex s, t
    FUV = np.arange(3 * len(F)).reshape(-1, 3)
    corner = UV[F].reshape(-1, 2) + np.arange(3 * len(F))[:, None] * 1e-3
    notes = write_ply(tmp_path / "b.ply", V, F, corner, FUV)
    tm = trimesh.load(tmp_path / "b.ply", process=False)
    Vb, Fb, UVb = np.asarray(tm.vertices), np.asarray(tm.faces), np.asarray(tm.visual.uv)
    assert len(Vb) == 3 * len(F) and np.array_equal(Vb[:len(V)], V) and notes
    assert np.array_equal(Vb[Fb], V[F]) and np.allclose(UVb[Fb], corner[FUV])


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    p = tmp_path / "out.json"
    with pytest.raises(RuntimeError):
        with atomic_write(p) as fh:
            fh.write("partial")
            raise RuntimeError("boom")
    assert os.listdir(tmp_path) == []
    with pytest.raises(ValueError):
        write_json(p, {"x": float("nan")})
    assert os.listdir(tmp_path) == []


def test_obj_text_equals_a_line_by_line_reference(tmp_path):
    """The block writer gives the text of a plain per-line loop (Python's shortest repr of each
    float, 1-based indices), across block boundaries and a partial last block."""
    from uvtool.io.write import _BLOCK

    rng = np.random.default_rng(5)
    n = 2 * _BLOCK + 17
    V = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-8, 8, size=(n, 3))
    V[:3] = [[0.0, -0.0, 1e16], [1e-5, 0.1, 1 / 3], [-2.5, 123456789.0, 5e-324]]
    UV = rng.random((n, 2))
    F = rng.integers(0, n, size=(3 * _BLOCK + 1, 3))
    FUV = rng.integers(0, n, size=F.shape)
    write_obj(tmp_path / "a.obj", V, F, UV, FUV)
    ref = [f"v {' '.join(map(repr, r))}\n" for r in V.tolist()]
    ref += [f"vt {' '.join(map(repr, r))}\n" for r in UV.tolist()]
    ref += ["f " + " ".join(f"{a + 1}/{b + 1}" for a, b in zip(f, t)) + "\n" for f, t in zip(F.tolist(), FUV.tolist())]
    assert (tmp_path / "a.obj").read_text() == "".join(ref)
    write_obj(tmp_path / "b.obj", V, F)
    tail = ["f " + " ".join(str(a + 1) for a in f) + "\n" for f in F.tolist()]
    assert (tmp_path / "b.obj").read_text() == "".join(ref[:n] + tail)
