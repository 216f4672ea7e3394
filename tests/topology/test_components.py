"""Components, Euler characteristic, genus (`uvtool.topology.components`)."""

import numpy as np

from uvtool import synthetic
from uvtool.topology import connected_components, describe


def test_components_and_describe():
    V, F = synthetic.planar_disk(rings=3)
    F2 = np.vstack([F, F + len(V)])
    count, labels = connected_components(F2)
    assert count == 2 and labels[0] == 0 and labels[-1] == 1
    d = describe(F2)
    assert d["components"] == 2 and d["euler_characteristic"] == 2
