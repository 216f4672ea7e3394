"""Drawing primitives and colour bars (`uvtool.render.draw`)."""

import numpy as np

from uvtool.render.colors import colormap_lut
from uvtool.render.draw import colorbar, segment_mask


def test_colorbar_shows_the_colormap_top_to_bottom():
    img = colorbar(300, 100, 1.0, 3.0, "viridis", "L2 stretch")
    lut = colormap_lut("viridis")
    col = img[:, 25]  # inside the bar
    inside = np.flatnonzero(np.abs(col - lut[None, 0]).sum(axis=1) < 1e-9)
    top = np.flatnonzero(np.abs(col - lut[None, 255]).sum(axis=1) < 1e-9)
    assert len(inside) and len(top) and top.max() < inside.min()  # high values on top


def test_segment_mask_draws_exact_rows_and_diagonals():
    m = segment_mask([[0.0, 3.5]], [[10.0, 3.5]], 8, 10)
    assert m[3].all() and m.sum() == 10
    d = segment_mask([[0.5, 0.5]], [[7.5, 7.5]], 8, 8)
    assert np.array_equal(d, np.eye(8, dtype=bool))


def _sampled(P0, P1, height, width, thickness):
    """segment_mask's rule, one point at a time: ``n = ceil(2 * max |P1 - P0|) + 1`` samples
    (at most ``4 (h + w)``) evenly from P0 to P1, each stamped as a thickness x thickness
    square of offsets."""
    m = np.zeros((height, width), dtype=bool)
    off = np.arange(thickness) - (thickness - 1) / 2.0
    for a, b in zip(P0, P1):
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            continue
        n = min(int(np.ceil(2 * np.abs(b - a).max())) + 1, 4 * (height + width))
        for k in range(n):
            q = a + k / max(n - 1, 1) * (b - a)
            for dx in off:
                for dy in off:
                    i, j = int(np.floor(q[0] + dx)), int(np.floor(q[1] + dy))
                    if 0 <= i < width and 0 <= j < height:
                        m[j, i] = True
    return m


def test_segment_mask_of_many_long_segments_in_small_blocks(monkeypatch):
    from uvtool.render import draw

    rng = np.random.default_rng(2)
    n = 60
    a = 2 * np.pi * np.arange(n) / n
    # spokes of a fan reaching past the image, short random segments, a non-finite one
    P0 = np.r_[np.tile([[5.3, 30.1]], (n, 1)), rng.uniform(-5, 45, (20, 2)), [[np.nan, 1.0]]]
    P1 = np.r_[[5.3, 30.1] + 50 * np.c_[np.cos(a), np.sin(a)], rng.uniform(-5, 45, (20, 2)), [[3.0, 3.0]]]
    monkeypatch.setattr(draw, "_SAMPLES", 37)  # segments split over many blocks
    for thickness in (1, 2, 3):
        assert np.array_equal(segment_mask(P0, P1, 40, 48, thickness), _sampled(P0, P1, 40, 48, thickness))


def test_legend_captions_fit_the_strip():
    """A caption longer than the strip at the default type size is set smaller, not cut at the
    border: ink ends inside the strip (the chart legend of an 800 x 600 grid was clipped)."""
    from uvtool.render.draw import legend

    for width, text in ((120, "136 charts"), (60, "12345 charts"), (400, "7 charts")):
        img = legend(200, width, [((0.0, 0.0, 1.0), text)])
        ink = np.flatnonzero((img.sum(axis=2) < 1.5).any(axis=0))  # dark text pixels, by column
        assert len(ink) and ink.max() < width - 1, (width, text, ink.max())
