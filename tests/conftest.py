"""Shared fixtures and helpers: paths to the shared real-world meshes (skipped cleanly when
absent), running the CLI in-process, small meshes and handle files, error-line checks."""

import json
import os
import pathlib

import numpy as np
import pytest

from uvtool.io import MESH_READERS, write_obj
from uvtool.synthetic import grid as grid_faces
from uvtool.synthetic import torus

ROOT = pathlib.Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_meshes"
SHARED_MESHES = pathlib.Path(os.environ.get("UVTOOL_SHARED_MESHES", ROOT.parent / "shared" / "meshes"))


def shared_mesh(rel):
    """Path of a mesh in ../shared/meshes, or skip the test when the folder is absent."""
    p = SHARED_MESHES / rel
    if not p.exists():
        pytest.skip(f"shared mesh {rel} not available")
    return p


def shared_meshes(folder):
    """Sorted mesh files in a ../shared/meshes subfolder ([] when absent)."""
    d = SHARED_MESHES / folder
    if not d.is_dir():
        return []
    return sorted(p for p in d.iterdir() if p.suffix.lower() in MESH_READERS)


def run(capfd, *args):
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    from uvtool.cli.main import main

    code = main([os.fspath(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err


PLANAR = SAMPLES / "planar-disk.obj"




def folded_mesh():
    """A chart of two triangles, the small one folded over the shared edge (flipped)."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0], [1, -1, 0]])
    F = np.array([[0, 1, 2], [0, 3, 1]])
    UV = V[:, :2].copy()
    UV[3] = [0.6, 0.4]  # reflected to the other side of edge (0, 1): flipped
    return V, F, UV


def flat_grid(n, z=0.0):
    """An n x n grid of squares on [0, 1]^2 at height z, two triangles each."""
    x = np.linspace(0, 1, n + 1)
    X, Y = np.meshgrid(x, x)
    V = np.c_[X.ravel(), Y.ravel(), np.full(X.size, z)]
    k = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()
    F = np.r_[np.c_[k, k + 1, k + n + 2], np.c_[k, k + n + 2, k + n + 1]]
    return V, F


def json_file(tmp_path, doc, name="x.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def bar_poses(fn, angle):
    """Two poses of the 40 x 4 bar of the morph tests: `fn` at angle 0 and at `angle`."""
    from uvtool.synthetic import bar

    V, _, S = bar(40, 4)
    return fn(V, S, 0.0), fn(V, S, angle)


def handles_spec(tmp_path, angle=90.0, **extra):
    doc = {"fixed": [{"halfspace": {"point": [0.1, 0, 0], "normal": [-1, 0, 0]}}],
           "handles": [{"select": {"halfspace": {"point": [0.9, 0, 0], "normal": [1, 0, 0]}},
                        "transform": {"rotate": {"axis": [1, 0, 0], "angle": angle, "center": [0, 0, 0]}}}]}
    doc.update(extra)
    p = tmp_path / "h.json"
    p.write_text(json.dumps(doc))
    return p


def icosphere(sub=3):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=sub)
    return np.asarray(s.vertices, dtype=np.float64), np.asarray(s.faces, dtype=np.int64)


def assert_nothing_written(folder, before=()):
    """No output, no report, no temporary file: the folder holds only what it held before."""
    left = sorted(p.name for p in folder.iterdir())
    assert left == sorted(before), f"files left behind: {left}"


def assert_usage_error(err, *fragments):
    """stderr is one line ``uvtool: error: <click's message> (see '... --help')``."""
    line = assert_uvtool_error(err, *fragments)
    assert "--help" in line, line
    return line


def assert_uvtool_error(err, *fragments):
    """stderr is exactly one line ``uvtool: error: ...`` that mentions every fragment."""
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one stderr line, got {lines!r}"
    assert lines[0].startswith("uvtool: error:"), lines[0]
    for frag in fragments:
        assert frag in lines[0], f"{frag!r} not in {lines[0]!r}"
    return lines[0]


def grid(nu, nv):
    """A flat nu x nv vertex grid in the z = 0 plane: (V, F)."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    V = np.stack([i.ravel(), j.ravel(), np.zeros(nu * nv)], 1).astype(np.float64)
    return V, grid_faces(nu, nv)


@pytest.fixture
def outdir(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    return d


def rms(X, Y):
    return float(np.sqrt(np.mean(np.sum((X - Y) ** 2, axis=1))))


def shape_rms(X, Y):
    """RMS after removing the mean offset: the methods place a frame by blending centroids
    (a chord), while the exact half-bent bar's centroid lies on the arc."""
    return rms(X - X.mean(axis=0), Y - Y.mean(axis=0))


def split_square():
    """Rectangle [0,2]x[0,1] as two unit squares, each its own chart; seam = the edge x = 1.

    Vertices 0 1 2 (bottom), 3 4 5 (top). Chart 0 (faces 0, 1) uses UV 0-3,
    chart 1 (faces 2, 3) UV 4-7, both counter-clockwise as in 3D.
    """
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], dtype=float)
    F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    UV = np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.4], [0.0, 0.4],     # 0 1 4 3
                   [0.5, 0.0], [0.9, 0.0], [0.9, 0.4], [0.5, 0.4]])    # 1 2 5 4
    FUV = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    return V, F, UV, FUV


@pytest.fixture
def torus_obj(tmp_path):
    V, F = torus(36, 14, noise=0.01)
    p = tmp_path / "torus.obj"
    write_obj(p, V, F)
    return p


def write(path, text):
    path.write_text(text)
    return path
