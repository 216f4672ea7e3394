"""Sliding-window maxima and minima (`uvtool.raster.window`) against scipy.ndimage's filters."""

import numpy as np
import pytest
from scipy import ndimage

from uvtool.raster.window import square_max, square_min, window_max, window_min


@pytest.mark.parametrize("size", [1, 3, 5, 9, 17, 41, 65])
def test_windows_equal_ndimage_filters(size):
    rng = np.random.default_rng(size)
    for shape, axis in (((37,), -1), ((5, 23), 0), ((5, 23), 1), ((3, 4, 11), 2), ((2,), 0)):
        A = rng.integers(-1000, 1000, size=shape).astype(np.int32)
        for cval in (-7, 2000):
            assert np.array_equal(window_max(A, size, axis, cval),
                                  ndimage.maximum_filter1d(A, size, axis=axis, mode="constant", cval=cval))
            assert np.array_equal(window_min(A, size, axis, cval),
                                  ndimage.minimum_filter1d(A, size, axis=axis, mode="constant", cval=cval))
    B = rng.integers(-5, 5, size=(31, 19)).astype(np.int64)
    assert np.array_equal(square_max(B, size, cval=-1), ndimage.maximum_filter(B, size=size, mode="constant", cval=-1))
    assert np.array_equal(square_min(B, size, cval=9), ndimage.minimum_filter(B, size=size, mode="constant", cval=9))


def test_even_window_is_refused():
    with pytest.raises(ValueError):
        window_max(np.zeros(4), 4)


def test_square_filters_over_blocks_of_rows_equal_ndimage(monkeypatch):
    import uvtool.raster.window as W

    monkeypatch.setattr(W, "BLOCK_ROWS", 4)  # many blocks, margins crossing them
    rng = np.random.default_rng(1)
    B = rng.integers(-50, 50, size=(23, 17)).astype(np.int32)
    for size in (3, 5, 9, 11):
        assert np.array_equal(square_max(B, size, cval=-99), ndimage.maximum_filter(B, size=size, mode="constant", cval=-99))
        assert np.array_equal(square_min(B, size, cval=99), ndimage.minimum_filter(B, size=size, mode="constant", cval=99))
