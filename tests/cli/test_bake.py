"""`uvtool bake` from the command line: files, encodings, determinism, errors."""

import hashlib
import json

import numpy as np
import pytest

from uvtool.bake.texels import texel_samples
from uvtool.io import read_mesh, write_mesh
from uvtool.io.image import read_image
from conftest import assert_nothing_written, assert_uvtool_error, icosphere, run


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    from uvtool.atlas.pipeline import build_atlas

    d = tmp_path_factory.mktemp("bake")
    V, F = icosphere(2)
    atlas = build_atlas(V, F, resolution=128, padding=2)
    write_mesh(d / "low.obj", V, atlas.F, atlas.UV, atlas.FUV)
    write_mesh(d / "bare.obj", V, F)
    write_mesh(d / "off.obj", V, atlas.F, atlas.UV + 2.0, atlas.FUV)
    Vh, Fh = icosphere(4)
    write_mesh(d / "high.obj", Vh, Fh)
    return d


def digest(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def test_all_maps_written_deterministically(capfd, meshes, tmp_path):
    args = ["bake", meshes / "high.obj", meshes / "low.obj", "--maps",
            "normal,object-normal,position,displacement,ao,id", "--resolution", "128", "--ao-rays", "8"]
    code, out, err = run(capfd, *args, "-o", tmp_path / "a", "--json")
    assert code == 0, err
    rep = json.loads(out)
    assert rep["misses"] == 0 and rep["texels"] > 3000 and rep["dilation"] == 4
    code, _, err = run(capfd, *args, "-o", tmp_path / "b")
    assert code == 0, err
    a, b = digest(tmp_path / "a"), digest(tmp_path / "b")
    assert sorted(a) == ["ao.png", "displacement.png", "id.png", "normal.png", "object-normal.png", "position.png"]
    assert a == b


def test_self_bake_is_the_flat_normal_at_every_covered_texel(capfd, meshes, tmp_path):
    code, _, err = run(capfd, "bake", meshes / "low.obj", meshes / "low.obj", "-o", tmp_path / "m",
                       "--resolution", "128", "--bits", "16")
    assert code == 0, err
    img = read_image(tmp_path / "m" / "normal.png")
    assert img.dtype == np.uint16
    low = read_mesh(meshes / "low.obj", with_uv=True)
    pix, _, _ = texel_samples(low.UV, low.FUV, 128)
    rgb = img.reshape(-1, 3)[pix].astype(np.float64) / 65535 * 255
    assert np.abs(rgb - [128, 128, 255]).max() <= 1


def test_exr_keeps_positions_and_distances(capfd, meshes, tmp_path):
    code, out, err = run(capfd, "bake", meshes / "high.obj", meshes / "low.obj", "-o", tmp_path / "x",
                         "--maps", "position,displacement", "--format", "exr", "--resolution", "128", "--dilate", "0",
                         "--json")
    assert code == 0, err
    low = read_mesh(meshes / "low.obj", with_uv=True)
    pix, _, _ = texel_samples(low.UV, low.FUV, 128)
    P = read_image(tmp_path / "x" / "position.exr").reshape(-1, 3)[pix]
    d = read_image(tmp_path / "x" / "displacement.exr").reshape(-1)[pix]
    assert np.abs(np.linalg.norm(P, axis=1) - 1).max() < 2e-3  # on the radius-1 icosphere (float32)
    assert d.min() > 0 and d.max() < 0.1
    # no dilation: texels outside the atlas keep the background
    mask = np.ones(128 * 128, dtype=bool)
    mask[pix] = False
    assert np.all(read_image(tmp_path / "x" / "displacement.exr").reshape(-1)[mask] == 0)


@pytest.mark.parametrize("low, extra, fragment", [
    ("bare.obj", [], "texture coordinates"),  # LOW without UVs
    ("low.obj", ["--cage", "high.obj"], "cage"),  # a cage with other vertices than LOW
    ("low.obj", ["--report", "low.obj"], "input"),  # a report over an input
    ("off.obj", [], "no texel"),  # UVs outside the unit square
])
def test_bad_inputs_are_refused_and_nothing_is_written(capfd, meshes, tmp_path, low, extra, fragment):
    extra = [meshes / a if a.endswith(".obj") else a for a in extra]
    code, _, err = run(capfd, "bake", meshes / "high.obj", meshes / low, "-o", tmp_path / "o", *extra)
    assert code == 2
    assert_uvtool_error(err, fragment)
    assert_nothing_written(tmp_path)


def test_unknown_map_is_a_usage_error(capfd, meshes, tmp_path):
    code, _, err = run(capfd, "bake", meshes / "high.obj", meshes / "low.obj", "-o", tmp_path / "o",
                       "--maps", "normal,curvature")
    assert code == 2 and "curvature" in err
    assert_nothing_written(tmp_path)


def test_render_with_a_flat_normal_map_is_the_smooth_render(capfd, meshes, tmp_path):
    from uvtool.io.image import write_image

    flat = np.zeros((64, 64, 3), dtype=np.uint8)
    flat[:] = [128, 128, 255]
    write_image(tmp_path / "flat.png", flat)
    tilted = flat.copy()
    tilted[:] = [200, 128, 230]
    write_image(tmp_path / "tilted.png", tilted)
    base = ["checker-render", meshes / "low.obj", "--size", "96", "--checker", "0.0001"]
    assert run(capfd, *base, "-o", tmp_path / "plain.png")[0] == 0
    assert run(capfd, *base, "-o", tmp_path / "flat-r.png", "--normal-map", tmp_path / "flat.png")[0] == 0
    assert run(capfd, *base, "-o", tmp_path / "tilt-r.png", "--normal-map", tmp_path / "tilted.png")[0] == 0
    plain, flat_r, tilt_r = (read_image(tmp_path / n).astype(float) for n in ("plain.png", "flat-r.png", "tilt-r.png"))
    assert np.abs(plain - flat_r).max() <= 3  # (128, 128, 255) is the normal itself, up to 8-bit rounding
    assert np.abs(plain - tilt_r).max() > 20


def test_render_texture_rows_run_from_v_one_at_the_top(capfd, meshes, tmp_path):
    from uvtool.render.scene import sample_image

    img = np.zeros((4, 4, 3), dtype=np.float32)
    img[:2] = [1.0, 0.0, 0.0]  # top half red
    s = sample_image(img, np.array([[0.5, 0.9], [0.5, 0.1]]))
    assert np.allclose(s[0], [1, 0, 0]) and np.allclose(s[1], [0, 0, 0])
