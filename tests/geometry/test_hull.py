"""Planar convex hulls (`uvtool.geometry.hull`) against scipy's qhull."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from uvtool.geometry.hull import convex_hull_2d


@pytest.mark.parametrize("n", [3, 5, 63, 64, 300, 5000])
def test_hull_has_qhulls_vertices_counter_clockwise(n):
    rng = np.random.default_rng(n)
    for trial in range(20):
        P = rng.normal(size=(n, 2)) * [1.0, rng.uniform(0.1, 1.0)]
        if trial % 3 == 0:
            P = np.round(P * 2) / 2  # repeated points and collinear runs
        try:
            ref = ConvexHull(P).vertices
        except Exception:  # qhull refuses flat sets; so must we
            with pytest.raises(ValueError):
                convex_hull_2d(P)
            continue
        h = convex_hull_2d(P)
        assert set(map(tuple, P[h])) == set(map(tuple, P[ref]))
        Q = P[h]
        a, b = np.roll(Q, -1, 0) - Q, np.roll(Q, -2, 0) - np.roll(Q, -1, 0)
        turn = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        assert (turn > 0).all()  # strictly convex, counter-clockwise: no collinear vertex kept


def test_flat_sets_are_refused():
    for P in (np.zeros((1, 2)), np.array([[0, 0], [1, 1.0]]), np.c_[np.arange(10.0), 2 * np.arange(10.0)]):
        with pytest.raises(ValueError):
            convex_hull_2d(P)
