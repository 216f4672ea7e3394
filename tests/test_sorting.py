"""Stable unique (`uvtool.sorting`)."""

import numpy as np
import pytest


@pytest.mark.parametrize("seed", range(3))
def test_unique_inverse_matches_numpy(seed):
    from uvtool.sorting import unique_inverse

    rng = np.random.default_rng(seed)
    key = np.concatenate([rng.integers(0, 50, 300), np.arange(100, 0, -1), [7, 7, 7]])
    u, inv = unique_inverse(key)
    ru, rinv = np.unique(key, return_inverse=True)
    assert np.array_equal(u, ru) and np.array_equal(inv, rinv.ravel()) and np.array_equal(u[inv], key)
    assert [len(a) for a in unique_inverse(np.zeros(0, dtype=np.int64))] == [0, 0]


def test_unique_rows_inverse_matches_numpy_unique_axis0():
    from uvtool.sorting import unique_rows_inverse

    rng = np.random.default_rng(2)
    X = rng.integers(0, 4, size=(500, 2)).astype(float) / 3
    X[::7] = -0.0 * X[::7]  # -0.0 equals 0.0
    u, inv = unique_rows_inverse(X)
    u2, inv2 = np.unique(X, axis=0, return_inverse=True)
    assert np.array_equal(u, u2) and np.array_equal(inv, inv2.ravel())
    assert np.array_equal(u[inv], X)
