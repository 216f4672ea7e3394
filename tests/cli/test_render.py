"""`uvtool checker-render`, `checker-texture` and `layout`."""

import json
import os

import numpy as np
import pytest
from conftest import run, shared_mesh

from uvtool.io import write_obj
from uvtool.io.image import read_image, to_uint8
from uvtool.render.layout import checker_texture
from uvtool.synthetic import torus


@pytest.fixture
def square_obj(tmp_path):
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2], [0, 2, 3]])
    p = tmp_path / "square.obj"
    write_obj(p, V, F, UV=V[:, :2], FUV=F)
    return p


@pytest.fixture
def torus_uv(capfd, tmp_path):
    V, F = torus(40, 16)
    raw, out = tmp_path / "torus.obj", tmp_path / "torus_uv.obj"
    write_obj(raw, V, F)
    code, _, err = run(capfd, "unwrap", raw, "-o", out)
    assert code == 0, err
    return out


def test_checker_render_writes_the_image(capfd, tmp_path, torus_uv):
    out = tmp_path / "r.png"
    code, stdout, err = run(capfd, "checker-render", torus_uv, "-o", out, "--size", "160x120", "--json")
    assert code == 0, err
    rep = json.loads(stdout)
    img = read_image(out)
    assert img.shape == (120, 160, 3) and rep["covered_pixels"] > 0.2 * 160 * 120
    # the mesh shows both checker colours, the background stays white
    assert (img[0, 0] == 255).all()
    flat = img.reshape(-1, 3).astype(int)
    assert (np.abs(flat - [214, 96, 40]).sum(axis=1) < 60).sum() > 200  # dark squares, shaded


def test_checker_render_of_square_front_ortho_is_the_texture(capfd, tmp_path, square_obj):
    # with a margin the square is smaller than the image, so compare the covered part
    out = tmp_path / "sq.png"
    code, _, err = run(capfd, "checker-render", square_obj, "-o", out, "--size", "200", "--view", "front",
                       "--ortho", "--aa", "1", "--checker", "4")
    assert code == 0, err
    img = read_image(out)
    side = int(round(200 * 0.95))
    lo = (200 - side) // 2
    inner = img[lo + 2:lo + side - 2, lo + 2:lo + side - 2]
    tex = to_uint8(checker_texture(side, 4))[2:-2, 2:-2]
    assert np.mean(np.all(inner == tex, axis=2)) > 0.97  # equal but for the squares' borders


def test_views_grid_colour_by_and_formats(capfd, tmp_path, torus_uv):
    for args, name in ((["--view", "grid"], "g.png"), (["--view", "front", "--view", "30,40"], "two.tif"),
                       (["--color-by", "stretch"], "s.jpg"), (["--color-by", "chart"], "c.exr"),
                       (["--color-by", "area", "--range", "-1", "1", "--background", "#202020"], "a.png")):
        out = tmp_path / name
        code, _, err = run(capfd, "checker-render", torus_uv, "-o", out, "--size", "128", *args)
        assert code == 0, (args, err)
        assert read_image(out).shape[:2] == (128, 128)


def test_outputs_are_deterministic(capfd, tmp_path, torus_uv):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    for out in (a, b):
        assert run(capfd, "checker-render", torus_uv, "-o", out, "--size", "96", "--view", "grid")[0] == 0
    assert a.read_bytes() == b.read_bytes()
    la, lb = tmp_path / "la.png", tmp_path / "lb.png"
    for out in (la, lb):
        assert run(capfd, "layout", torus_uv, "-o", out, "--size", "96")[0] == 0
    assert la.read_bytes() == lb.read_bytes()


def test_checker_texture_command(capfd, tmp_path):
    out = tmp_path / "t.png"
    code, _, err = run(capfd, "checker-texture", "-o", out, "--size", "64x32", "--checker", "8")
    assert code == 0, err
    assert np.array_equal(read_image(out), to_uint8(checker_texture((64, 32), 8)))


def test_layout_and_heatmap_from_unwrap(capfd, tmp_path):
    V, F = torus(30, 12)
    raw = tmp_path / "t.obj"
    write_obj(raw, V, F)
    out, lay, heat, rep = (tmp_path / n for n in ("o.obj", "lay.png", "heat.png", "r.json"))
    code, _, err = run(capfd, "unwrap", raw, "-o", out, "--layout", lay, "--heatmap", heat, "--image-size", "128",
                       "--report", rep)
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert r["images"]["layout"]["overlap_pixels"] == 0 and r["images"]["layout"]["flipped"] == 0
    assert read_image(lay).shape == (128, 128, 3)
    h = read_image(heat)
    assert h.shape[0] == 128 and h.shape[1] > 128  # with the colour bar
    lo, hi = r["images"]["heatmap"]["lo"], r["images"]["heatmap"]["hi"]
    assert lo <= 1.0 < hi
    # the layout's covered pixels agree with the unwrap's utilization (same pixel-centre rule)
    cov = r["images"]["layout"]["covered_pixels"] / 128 ** 2
    assert abs(cov - r["utilization"]) < 0.1


def test_layout_command_marks_overlaps_honestly(capfd, caplog, tmp_path):
    # a layout of two charts stacked on each other: pixels marked, a warning, exit 0
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [2, 1, 0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    UV = np.array([[0.1, 0.1], [0.8, 0.1], [0.1, 0.8]] * 2)
    p = tmp_path / "stack.obj"
    write_obj(p, V, F, UV=UV, FUV=F)
    out = tmp_path / "l.png"
    code, stdout, err = run(capfd, "layout", p, "-o", out, "--size", "64", "--json")
    assert code == 0 and "covered by two charts" in caplog.text
    assert json.loads(stdout)["overlap_pixels"] > 0


@pytest.mark.parametrize("args,message", [
    (["checker-render", "{nouv}", "-o", "{out}"], "no texture coordinates"),
    (["checker-render", "{missing}", "-o", "{out}"], "not found"),
    (["checker-render", "{uv}", "-o", "{out}", "--view", "upside"], "unknown view"),
    (["checker-render", "{uv}", "-o", "{tmp}/r.bmp"], "unsupported extension"),
    (["checker-render", "{uv}", "-o", "{tmp}/nodir/r.png"], "does not exist"),
    (["checker-render", "{uv}", "-o", "{out}", "--size", "3"], "8 to 16384"),
    (["checker-render", "{uv}", "-o", "{out}", "--background", "mauve-ish"], "unknown colour"),
    (["checker-render", "{uv}", "-o", "{out}", "--color-by", "stretch", "--range", "2", "1"], "empty value range"),
    (["layout", "{nouv}", "-o", "{out}"], "no texture coordinates"),
    (["unwrap", "{nouv}", "-o", "{tmp}/m.obj", "--layout", "{tmp}/l.bmp"], "unknown image format"),
])
def test_bad_input_one_line_exit_2_no_output(capfd, tmp_path, square_obj, args, message):
    nouv = tmp_path / "nouv.obj"
    V, F = torus(10, 6)
    write_obj(nouv, V, F)
    subs = {"nouv": nouv, "uv": square_obj, "out": tmp_path / "r.png", "missing": tmp_path / "none.obj",
            "tmp": tmp_path}
    before = set(os.listdir(tmp_path))
    code, _, err = run(capfd, *[a.format(**subs) for a in args])
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert set(os.listdir(tmp_path)) == before


def test_render_of_a_shared_mesh(capfd, tmp_path):
    src = shared_mesh("closed/spot-low.obj")
    uv, img = tmp_path / "spot.obj", tmp_path / "spot.png"
    assert run(capfd, "unwrap", src, "-o", uv)[0] == 0
    code, stdout, err = run(capfd, "checker-render", uv, "-o", img, "--size", "128", "--color-by", "flips",
                            "--json")
    assert code == 0, err
    assert json.loads(stdout)["flipped"] == 0
