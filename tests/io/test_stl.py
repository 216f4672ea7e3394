"""The STL reader (`uvtool.io.stl`) against trimesh's, and the files it refuses."""

import numpy as np
import pytest
from conftest import shared_mesh

from uvtool import synthetic
from uvtool.errors import InputError
from uvtool.io.stl import read_stl


def _trimesh_corners(path):
    import trimesh

    m = trimesh.load(path, force="mesh", process=False)
    return np.asarray(m.vertices), np.asarray(m.faces)


@pytest.mark.parametrize("kind", ["stl", "stl_ascii"])
def test_binary_and_ascii_equal_trimesh(tmp_path, kind):
    import trimesh

    V, F = synthetic.bumpy_disk(rings=4)
    p = tmp_path / "m.stl"
    trimesh.Trimesh(V, F, process=False).export(p, file_type=kind)
    got, want = read_stl(str(p)), _trimesh_corners(p)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert np.allclose(got[0][got[1]], V[F], atol=1e-6)  # corners as the facets hold them


@pytest.mark.parametrize("name", ["dirty/featuretype-cad.stl", "dirty/soup.stl"])
def test_shared_stl_files_equal_trimesh(name):
    path = shared_mesh(name)
    got, want = read_stl(path), _trimesh_corners(path)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_a_binary_header_that_starts_with_solid_is_still_binary(tmp_path):
    C = np.arange(18, dtype=np.float32).reshape(2, 3, 3)
    rec = np.zeros(2, dtype=[("n", "<f4", (3,)), ("c", "<f4", (3, 3)), ("a", "<u2")])
    rec["c"] = C
    p = tmp_path / "b.stl"
    p.write_bytes(b"solid exported by a CAD tool".ljust(80, b" ") + (2).to_bytes(4, "little") + rec.tobytes())
    V, F = read_stl(str(p))
    assert np.array_equal(V, C.reshape(-1, 3)) and F.tolist() == [[0, 1, 2], [3, 4, 5]]


@pytest.mark.parametrize("content, message", [
    (b"\x01\x02", "shorter than a binary STL's header"),
    (b"\x00" * 80 + (1000000).to_bytes(4, "little") + b"\x00" * 100, "truncated binary STL"),
    (b"\x00" * 80 + (0).to_bytes(4, "little"), "no faces"),
    (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
     "three per facet"),
    (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 a 0\nendloop\nendfacet\n",
     "without three numbers"),
    (b"solid x\nendsolid x\n", "no faces"),
    (b"solid \xff\xfe\n", "non-ASCII"),
])
def test_bad_stl_files_are_refused(tmp_path, content, message):
    p = tmp_path / "bad.stl"
    p.write_bytes(content)
    with pytest.raises(InputError, match=message):
        read_stl(str(p))
