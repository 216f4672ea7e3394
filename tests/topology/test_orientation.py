"""Consistent orientation (`uvtool.topology.orientation`)."""

import numpy as np

from uvtool import synthetic
from uvtool.topology import orient_faces


def test_orientation_repair_recovers_random_flips():
    V, F = synthetic.bumpy_disk(rings=8)
    rng = np.random.default_rng(1)
    flip = rng.random(len(F)) < 0.4
    flip[0] = False
    Fb = F.copy()
    Fb[flip] = Fb[flip][:, [0, 2, 1]]
    Fo, flipped, ok = orient_faces(Fb)
    assert ok and np.array_equal(flipped, flip) and np.array_equal(Fo, F)


def test_moebius_strip_is_not_orientable():
    n = 12
    top, bot = np.arange(n), np.arange(n) + n
    F = []
    for i in range(n - 1):
        F += [[top[i], bot[i], top[i + 1]], [top[i + 1], bot[i], bot[i + 1]]]
    F += [[top[-1], bot[-1], bot[0]], [bot[0], bot[-1], top[0]]]  # glue with a half twist
    _, _, ok = orient_faces(np.array(F))
    assert not ok
