"""Mesh cleaning (`uvtool.topology.repair`)."""

import numpy as np

from uvtool import synthetic
from uvtool.topology.repair import clean_mesh


def test_clean_mesh_keeps_vertex_order():
    V, F = synthetic.planar_disk(rings=3)
    V = np.vstack([V, [[5.0, 5, 5]]])  # unreferenced
    F2 = np.vstack([F, F[:2], [[0, 0, 1]], [[0, 1, 1]]])  # duplicates, repeated index
    c = clean_mesh(V, F2)
    kinds = {r["repair"]: r["count"] for r in c.repairs}
    assert kinds == {"set_aside_faces_repeated_vertex": 2, "dropped_faces_duplicate": 2,
                     "ignored_unreferenced_vertices": 1}
    assert np.array_equal(c.vertex_ids, np.arange(len(V) - 1))
    assert np.array_equal(c.F, F)
