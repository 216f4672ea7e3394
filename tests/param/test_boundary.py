"""Boundary curves of fixed-boundary methods (`uvtool.param.boundary`)."""

import numpy as np

from uvtool import synthetic
from uvtool.topology import boundary_loops


def test_square_boundary_is_a_strictly_convex_bowed_square():
    from uvtool.param.boundary import SQUARE_BOW, boundary_to_square

    V, F = synthetic.planar_disk(rings=6)
    loop = boundary_loops(F)[0]
    P = boundary_to_square(V, loop)
    assert P.min() >= -SQUARE_BOW - 1e-12 and P.max() <= 1 + SQUARE_BOW + 1e-12
    # strictly convex and counter-clockwise: every turn is a strict left turn
    d1 = np.roll(P, -1, axis=0) - P
    d2 = np.roll(P, -2, axis=0) - np.roll(P, -1, axis=0)
    assert np.all(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] > 0)
