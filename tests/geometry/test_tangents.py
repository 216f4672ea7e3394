"""MikkTSpace tangents: analytic frames, and the reference implementation (mikktspace-wasm,
installed by .ci/run beside the glTF validator) on real atlases with mirrored halves."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from uvtool.geometry.tangents import mikktspace
from uvtool.render.scene import vertex_normals
from conftest import icosphere

MODULE = Path(__file__).resolve().parents[2] / ".ci" / "node" / "node_modules" / "mikktspace"
SCRIPT = """
const { generateTangents } = require(process.argv[1]);
let d = '';
process.stdin.on('data', c => d += c);
process.stdin.on('end', () => {
  const a = JSON.parse(d);
  const t = generateTangents(new Float32Array(a.P), new Float32Array(a.N), new Float32Array(a.T));
  process.stdout.write(JSON.stringify(Array.from(t)));
});
"""


def reference(P, N, T):
    """mikktspace-wasm's tangents of unindexed triangles (float32 in and out)."""
    if shutil.which("node") is None or not MODULE.is_dir():
        pytest.skip("node or the mikktspace package is not installed (.ci/run installs them)")
    data = json.dumps({"P": P.ravel().tolist(), "N": N.ravel().tolist(), "T": T.ravel().tolist()})
    out = subprocess.run(["node", "-e", SCRIPT, os.fspath(MODULE)], input=data, capture_output=True, text=True,
                         timeout=120, check=True)
    return np.array(json.loads(out.stdout), dtype=np.float64).reshape(-1, 3, 4)


def f32(a):
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def test_plane_frames_and_mirrored_half():
    # a plane z = 0 with u = x: tangent +x, w = +1; with u = -x (mirrored): tangent -x, w = -1
    P = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0], [0, 1, 0]]], dtype=np.float64)
    N = np.tile([0.0, 0.0, 1.0], (2, 3, 1))
    T = P[..., :2].copy()
    t = mikktspace(P, N, T)
    assert np.allclose(t[..., :3], [1, 0, 0]) and np.all(t[..., 3] == 1)
    T[..., 0] *= -1
    t = mikktspace(P, N, T)
    assert np.allclose(t[..., :3], [-1, 0, 0]) and np.all(t[..., 3] == -1)
    # flipping v (glTF's stored coordinates are uvtool's with v flipped) negates w only
    Tv = P[..., :2].copy()
    Tv[..., 1] = 1 - Tv[..., 1]
    t = mikktspace(P, N, Tv)
    assert np.allclose(t[..., :3], [1, 0, 0]) and np.all(t[..., 3] == -1)


def test_tangents_are_unit_orthogonal_to_the_normals_and_along_u():
    V, F, UV, FUV = _atlas_sphere()
    N = vertex_normals(V, F)[F]
    t = mikktspace(V[F], N, UV[FUV])
    assert np.allclose(np.linalg.norm(t[..., :3], axis=2), 1.0)
    assert np.abs(np.einsum("fcd,fcd->fc", t[..., :3], N)).max() < 1e-9
    # each triangle's own dP/du leans the same way as the frame at its corners
    e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    t1, t2 = UV[FUV[:, 1]] - UV[FUV[:, 0]], UV[FUV[:, 2]] - UV[FUV[:, 0]]
    det = t1[:, 0] * t2[:, 1] - t1[:, 1] * t2[:, 0]
    dPdu = (e1 * t2[:, 1, None] - e2 * t1[:, 1, None]) / det[:, None]
    assert (np.einsum("fd,fcd->fc", dPdu, t[..., :3]) > 0).mean() > 0.99


def _atlas_sphere():
    from uvtool.atlas.pipeline import build_atlas

    V, F = icosphere(3)
    atlas = build_atlas(V, F, resolution=512, padding=2)
    return V, atlas.F, atlas.UV, atlas.FUV


@pytest.mark.parametrize("mirror", [False, True])
def test_against_the_reference_on_an_atlas(mirror):
    V, F, UV, FUV = _atlas_sphere()
    P, N, T = f32(V[F]), f32(vertex_normals(V, F)[F]), f32(UV[FUV])
    if mirror:  # mirrored UVs on one half: those triangles get w = -1 and their own groups
        half = V[F][..., 0].mean(axis=1) > 0
        T[half, :, 0] = 1 - T[half, :, 0]
    mine = mikktspace(P, N, T)
    # the glTF convention: the reference on glTF's stored coordinates (v flipped), w negated
    Tg = T.copy()
    Tg[..., 1] = 1 - Tg[..., 1]
    ref = reference(P, N, Tg)
    ref[..., 3] *= -1
    assert np.abs(mine[..., :3] - ref[..., :3]).max() < 1e-5
    assert np.array_equal(mine[..., 3], ref[..., 3])
    assert (mine[..., 3] < 0).any() == mirror


def test_degenerate_and_uv_collapsed_triangles_match_the_reference():
    V, F, UV, FUV = _atlas_sphere()
    P, N, T = f32(V[F]), f32(vertex_normals(V, F)[F]), f32(UV[FUV])
    T[:5] = T[:5, :1]  # five triangles with all corners at one texture coordinate: "group with any"
    P[5:8, 1] = P[5:8, 0]  # three position-degenerate triangles
    N[5:8, 1] = N[5:8, 0]
    T[5:8, 1] = T[5:8, 0]
    mine = mikktspace(P, N, T)
    ref = reference(P, N, T)
    assert np.abs(mine[..., :3] - ref[..., :3]).max() < 1e-5
    assert np.array_equal(mine[..., 3], ref[..., 3])


def test_fast_groups_equal_the_reference_walk():
    V, F, UV, FUV = _atlas_sphere()
    args = (V[F], vertex_normals(V, F)[F], UV[FUV])
    assert np.array_equal(mikktspace(*args), mikktspace(*args, reference_groups=True))
