"""Seam-aware bisection (`uvtool.atlas.segment`)."""

import numpy as np
from conftest import grid

from uvtool.atlas.preprocess import manifold_pieces
from uvtool.atlas.segment import bisect, dual_graph
from uvtool.topology import connected_components


def test_bisect_gives_two_connected_halves():
    V, F = grid(20, 10)
    P = manifold_pieces(V, F)
    W = dual_graph(V[P.vertex], P.F, P.glued)
    a, b = bisect(W, np.arange(len(F)))
    assert len(a) + len(b) == len(F) and len(np.intersect1d(a, b)) == 0
    for half in (a, b):
        assert connected_components(F[half])[0] == 1
    assert 0.3 < len(a) / len(F) < 0.7
