"""Binary glTF output (`uvtool.io.glb`)."""

import numpy as np
import pytest
from conftest import split_square

from uvtool.io.glb import write_glb
from uvtool.render.layout import checker_image


def test_write_glb_round_trip(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    V, F, UV, FUV = split_square()
    path = tmp_path / "a.glb"
    write_glb(path, V, F, UV, FUV, texture=checker_image(1024, 8))
    L = trimesh.load(path, force="mesh", process=False)
    assert len(L.faces) == len(F)
    assert len(L.vertices) == 8  # one per distinct (vertex, UV) corner pair
    assert np.array_equal(L.vertices[L.faces], V[F].astype(np.float32))
    # we store (u, 1 - v); trimesh flips v back on load
    assert np.allclose(L.visual.uv[L.faces], UV[FUV], atol=1e-7)
    img = L.visual.material.baseColorTexture
    assert img.size == (1024, 1024)
    # the same bytes on a rerun
    write_glb(tmp_path / "b.glb", V, F, UV, FUV, texture=checker_image(1024, 8))
    assert path.read_bytes() == (tmp_path / "b.glb").read_bytes()


def test_write_glb_custom_texture(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    V, F, UV, FUV = split_square()
    tex = np.zeros((32, 48, 3), dtype=np.uint8)
    tex[:16] = 255  # top half white: row 0 is the top of the image
    write_glb(tmp_path / "t.glb", V, F, UV, FUV, texture=tex)
    img = np.asarray(trimesh.load(tmp_path / "t.glb", force="mesh", process=False).visual.material.baseColorTexture)
    assert img.shape[:2] == (32, 48) and img[0, 0, 0] == 255 and img[-1, 0, 0] == 0
    with pytest.raises(Exception):
        write_glb(tmp_path / "bad.glb", V, F, UV, FUV, texture=tex.astype(float))
    assert not (tmp_path / "bad.glb").exists()
