"""Run fills (uvtool.raster.fill): compiled and numpy loops against a plain loop."""

import numpy as np
import pytest

from uvtool.raster import fill
from uvtool.raster.coverage import atlas_pixel_report, center_coverage, conservative_pixels


def _runs(rng, n, N):
    start = rng.integers(0, N, n)
    length = np.minimum(rng.integers(0, 12, n), N - start)
    return start.astype(np.int64), length.astype(np.int64)


@pytest.mark.parametrize("enabled", [True, False])
def test_fill_set_and_labels_equal_a_plain_loop(monkeypatch, enabled):
    if enabled and fill.LOOPS.native is None:
        pytest.skip("the compiled fills were not built")
    monkeypatch.setattr(fill.LOOPS, "enabled", enabled)
    rng = np.random.default_rng(4)
    N = 500
    for dtype, multi in ((np.int16, np.iinfo(np.int16).max), (np.int32, np.iinfo(np.int32).max)):
        for _ in range(5):
            start, length = _runs(rng, 300, N)
            labels = rng.integers(0, 6, len(start)).astype(dtype)
            want_set = np.zeros(N, bool)
            want = np.full(N, -1, dtype)
            for s, ln, c in zip(start, length, labels):
                want_set[s:s + ln] = True
                for p in range(s, s + ln):
                    want[p] = c if want[p] in (-1, c) else multi
            got_set = np.zeros(N, bool)
            got = np.full(N, -1, dtype)
            # in several calls: labels written by an earlier call meet later runs
            for part in np.array_split(np.arange(len(start)), 3):
                fill.fill_set(got_set, start[part], length[part])
                fill.fill_labels(got, start[part], length[part], labels[part], multi)
            assert np.array_equal(got_set, want_set)
            assert np.array_equal(got, want)


@pytest.mark.parametrize("enabled", [True, False])
def test_fills_refuse_runs_outside_the_image(monkeypatch, enabled):
    if enabled and fill.LOOPS.native is None:
        pytest.skip("the compiled fills were not built")
    monkeypatch.setattr(fill.LOOPS, "enabled", enabled)
    img = np.zeros(10, bool)
    for start, length in (([8], [3]), ([-1], [1]), ([0], [-2])):
        with pytest.raises(ValueError):
            fill.fill_set(img, np.array(start), np.array(length))
        with pytest.raises(ValueError):
            fill.fill_labels(np.full(10, -1, np.int16), np.array(start), np.array(length), np.array([1], np.int16),
                             99)
    assert not img.any()


def test_coverage_and_report_equal_with_and_without_the_compiled_fills(monkeypatch):
    """The rasterizers' results through the compiled fills equal the numpy ones (soup of
    random triangles over several charts, pixels covered by two charts included)."""
    if fill.LOOPS.native is None:
        pytest.skip("the compiled fills were not built")
    rng = np.random.default_rng(2)
    P = rng.random((300, 2))
    F = rng.integers(0, 300, (100, 3))
    chart = rng.integers(0, 7, 100)
    out = []
    for enabled in (True, False):
        monkeypatch.setattr(fill.LOOPS, "enabled", enabled)
        out.append((conservative_pixels(P, F, 64), center_coverage(P, F, 64), atlas_pixel_report(P, F, chart, 64, 2),
                    atlas_pixel_report(P, F, np.zeros(100, int), 64, 2)))
    a, b = out
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert a[2] == b[2] and a[3] == b[3]
    assert a[2]["overlapping_pixels"] > 0


def _proximity_by_loops(L, p, multi):
    """Covered pixels with another chart, or a pixel of two, within Chebyshev distance p."""
    R = L.shape[0]
    count = 0
    for j in range(R):
        for i in range(R):
            if L[j, i] < 0:
                continue
            w = L[max(j - p, 0):j + p + 1, max(i - p, 0):i + p + 1]
            labels = set(w[w >= 0].tolist())
            count += len(labels) > 1 or multi in labels
    return count, int((L >= 0).sum())


@pytest.mark.parametrize("dtype", [np.int16, np.int32])
def test_compiled_proximity_equals_a_plain_loop(dtype):
    """The padding test of the pixel report (compiled) against a window search per pixel:
    random blocky label images with gaps, pixels of two charts, charts at the border."""
    if fill.LOOPS.native is None:
        pytest.skip("the compiled fills were not built")
    rng = np.random.default_rng(11)
    multi = int(np.iinfo(dtype).max)
    for R, p in ((1, 0), (2, 3), (17, 0), (23, 1), (31, 2), (40, 4), (29, 7), (12, 20)):
        for _ in range(3):
            L = np.full((R, R), -1, dtype)
            for _ in range(rng.integers(1, 8)):  # rectangles of random labels, some overlapping
                j0, i0 = rng.integers(0, R, 2)
                L[j0:j0 + rng.integers(1, R + 1), i0:i0 + rng.integers(1, R + 1)] = rng.integers(0, 5)
            L[rng.random((R, R)) < 0.02] = multi
            want = _proximity_by_loops(L, p, multi)
            assert fill.LOOPS.native.proximity(L.reshape(-1), R, p, multi) == want
    with pytest.raises(ValueError):
        fill.LOOPS.native.proximity(np.zeros(10, np.int16), 3, 1, multi)
