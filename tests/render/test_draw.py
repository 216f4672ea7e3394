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
