"""Checker textures and UV layout images (`uvtool.render.layout`)."""

import numpy as np
from conftest import folded_mesh

from uvtool.render.colors import FLIP_COLOR, OVERLAP_COLOR
from uvtool.render.layout import checker_image, checker_texture, layout_image
from uvtool.render.scene import checker_colors


def test_checker_texture():
    T = checker_image(64, 4)
    assert T.shape == (64, 64, 3) and T.dtype == np.uint8
    assert not np.array_equal(T[8, 8], T[8, 24])  # neighbouring squares differ
    assert np.array_equal(T[8, 8], T[24, 24])


def test_checker_texture_agrees_with_render_checker():
    tex = checker_texture(40, 5)
    r, c = np.mgrid[0:40, 0:40]
    uv = np.c_[(c.ravel() + 0.5) / 40, 1 - (r.ravel() + 0.5) / 40]
    assert np.allclose(tex.reshape(-1, 3), checker_colors(uv, 5))
    assert checker_texture((30, 20), 3).shape == (20, 30, 3)


def test_layout_marks_overlaps_and_flips():
    # two charts on top of each other
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [2, 1, 0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    UV = np.array([[0.1, 0.1], [0.8, 0.1], [0.1, 0.8]] * 2)
    img, info = layout_image(V, F, UV, F, size=64, wireframe=False, outlines=False)
    over = np.all(img == OVERLAP_COLOR, axis=2)
    assert info["overlap_pixels"] == over.sum() > 500
    # apart: no overlap
    UV2 = UV.copy()
    UV2[3:] = [[0.9, 0.9], [0.95, 0.9], [0.9, 0.95]]
    _, info2 = layout_image(V, F, UV2, F, size=64)
    assert info2["overlap_pixels"] == 0
    Vf, Ff, UVf = folded_mesh()
    img3, info3 = layout_image(Vf, Ff, UVf * 0.4 + 0.1, Ff, size=64, wireframe=False, outlines=False, aa=1)
    assert info3["flipped"] == 1 and np.all(img3 == FLIP_COLOR, axis=2).sum() > 10


def test_layout_fill_equals_pixel_centre_coverage():
    from uvtool.raster.coverage import center_coverage

    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    UV = np.array([[0.1, 0.2], [0.9, 0.3], [0.3, 0.85]])
    img, info = layout_image(V, F, UV, F, size=50, wireframe=False, outlines=False, aa=1, mark_overlaps=False)
    pix = center_coverage(UV, F, 50)  # rows from v = 0 up
    expect = np.zeros(2500, dtype=bool)
    expect[pix] = True
    filled = ~np.all(np.isclose(img, img[0, 0]), axis=2)  # the corner is outside the triangle
    assert np.array_equal(filled, expect.reshape(50, 50)[::-1]) and info["covered_pixels"] == len(pix)


def test_overlap_pixels_are_centres_in_two_charts():
    from uvtool.raster.coverage import center_coverage
    from uvtool.render.layout import overlap_pixels

    # three charts of slivers: fans from one corner, shifted over each other
    n, R = 200, 64
    a = np.linspace(0.2, 2.0, n - 1)
    fan = np.r_[[[0.0, 0.0]], 0.4 * np.c_[np.cos(a), np.sin(a)]]  # the corner, then the rim
    F = np.c_[np.zeros(n - 2, int), np.arange(1, n - 1), np.arange(2, n)]
    UV = np.concatenate([fan + s for s in ([0.5, 0.3], [0.6, 0.35], [0.2, 0.1])])
    FF = np.concatenate([F + k * n for k in range(3)])
    chart = np.repeat(np.arange(3), len(F))
    per_chart = [set(center_coverage(UV, FF[chart == c], R).tolist()) for c in range(3)]
    count = np.zeros(R * R, int)
    for s in per_chart:
        count[list(s)] += 1
    got = overlap_pixels(UV, FF, chart, R)
    assert got.sum() > 50
    assert np.array_equal(got, (count >= 2).reshape(R, R)[::-1])
    assert not overlap_pixels(UV, FF, np.zeros(len(FF), int), R).any()  # one chart
