"""Colour maps and colours (`uvtool.render.colors`)."""

import numpy as np
import pytest

from uvtool.errors import InputError
from uvtool.render.camera import parse_view
from uvtool.render.colors import apply_colormap, colormap_lut, parse_color
from uvtool.render.scene import face_colors, render_view


def test_heatmap_colors_equal_the_colormap_at_known_values():
    # two separate triangles: identity UVs, and UVs stretched 2x along x
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [2, 1, 0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    UV = V[:, :2] * 0.1
    UV[3:, 0] = 0.5 + 2 * (UV[3:, 0] - 0.2)
    # normalized so the total areas agree: sqrt(1.5) for the first, sqrt(0.9375) for the second
    expected = np.array([np.sqrt(1.5), np.sqrt((1.5 / 4 + 1.5) / 2)])
    colors, _ = face_colors("stretch", V, F, UV, None, value_range=(0.0, 2.0))
    lut = colormap_lut("viridis")
    idx = np.rint(expected / 2 * 255).astype(int)
    assert np.allclose(colors, lut[idx])
    img, _ = render_view(V, F, 120, 40, parse_view("front"), UV=UV, colors=colors, ortho=True, margin=0.0)
    # a pixel inside each triangle (flat, facing the headlight: shading factor exactly 1)
    assert np.allclose(img[30, 10], lut[idx[0]]) and np.allclose(img[30, 90], lut[idx[1]])
    # values on table points get exactly the table colour, NaN the no-value colour
    vals = np.array([0.0, 0.5, 1.0, np.nan])
    out = apply_colormap(vals, 0.0, 1.0, "viridis", n=3)
    assert np.allclose(out[:3], colormap_lut("viridis", 3)) and not np.allclose(out[3], out[0])


def test_parse_color():
    assert np.allclose(parse_color("#ff8000"), [1, 128 / 255, 0])
    assert np.allclose(parse_color("255,0,0"), [1, 0, 0])
    assert np.allclose(parse_color("0.5,0.5,0.5"), [0.5] * 3)
    assert np.allclose(parse_color("black"), [0, 0, 0])
    for bad in ("#12", "purple-ish", "300,0,0", "-1,0,0"):
        with pytest.raises(InputError):
            parse_color(bad)
