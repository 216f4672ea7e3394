"""Cameras and views (`uvtool.render.camera`)."""

import numpy as np
import pytest
from conftest import flat_grid

from uvtool.errors import InputError
from uvtool.render.camera import VIEWS, frame, parse_view, view_axes


def test_views_and_camera_axes():
    for name, (az, el) in VIEWS.items():
        r, u, f = view_axes(az, el)
        M = np.array([r, u, f])
        assert np.allclose(M @ M.T, np.eye(3), atol=1e-12), name
        assert np.linalg.det(M) < 0  # right, up, forward: a left-handed screen frame, as cameras are
    assert np.allclose(view_axes(*VIEWS["front"])[2], [0, 0, -1])
    assert np.allclose(view_axes(*VIEWS["side"])[2], [-1, 0, 0])
    assert np.allclose(view_axes(*VIEWS["top"])[2], [0, -1, 0])
    assert np.allclose(view_axes(*VIEWS["front"], up="z")[1], [0, 0, 1])
    assert parse_view("30,-10") == (30.0, -10.0)
    for bad in ("sideways", "1,2,3", "0,95", "nan,0"):
        with pytest.raises(InputError):
            parse_view(bad)


def test_auto_framing_fills_the_image():
    V, _ = flat_grid(4)
    V = V * [3.0, 1.0, 1.0] + [100.0, -50.0, 7.0]  # anywhere, any aspect
    for view in ("front", "three-quarter", "top"):
        for ortho in (False, True):
            cam = frame(V, 200, 100, parse_view(view), ortho=ortho, margin=0.1)
            P, _, _ = cam.project(V)
            lo, hi = P.min(axis=0), P.max(axis=0)
            assert lo.min() >= -1e-6 and hi[0] <= 200 + 1e-6 and hi[1] <= 100 + 1e-6
            ext = hi - lo
            assert max(ext[0] / 200, ext[1] / 100) == pytest.approx(0.9, abs=1e-6)
            assert np.allclose((lo + hi) / 2, [100, 50], atol=1e-6)
