"""Distortion metrics (`uvtool.metrics.distortion`) on maps with known answers."""

import numpy as np

from uvtool import synthetic
from uvtool.metrics.distortion import boundary_self_intersections, distortion_metrics


def test_identity_map_of_planar_mesh_is_ideal():
    V, F = synthetic.planar_disk(rings=6)
    m = distortion_metrics(V, F, V[:, :2] * 3.0)  # uniform scale must not matter
    assert np.isclose(m["stretch_l2"], 1) and np.isclose(m["stretch_linf"], 1)
    assert np.isclose(m["conformal_mean"], 1) and np.isclose(m["area_distortion_max"], 1)
    assert np.isclose(m["symmetric_dirichlet"], 4) and m["flipped"] == 0


def test_anisotropic_scale_has_known_stretch():
    V, F = synthetic.planar_disk(rings=6)
    UV = V[:, :2] * [2.0, 0.5]  # area preserving, s1 = 2, s2 = 1/2
    m = distortion_metrics(V, F, UV)
    # Sander L2 of the inverse map (singular values 1/2, 2): sqrt((1/4 + 4)/2)
    assert np.isclose(m["stretch_l2"], np.sqrt((0.25 + 4) / 2))
    assert np.isclose(m["stretch_linf"], 2.0)
    assert np.isclose(m["conformal_max"], 4.0)
    assert np.isclose(m["symmetric_dirichlet"], 4 + 0.25 + 0.25 + 4)


def test_flips_and_self_intersection_are_counted():
    V, F = synthetic.planar_disk(rings=6)
    UV = V[:, :2].copy()
    UV[0] = [0.9, 0.0]  # drag the centre vertex: some faces fold over
    m = distortion_metrics(V, F, UV)
    assert m["flipped"] > 0
    # a boundary vertex pulled across the disk makes the boundary cross itself
    from uvtool.topology import boundary_loops

    UV2 = V[:, :2].copy()
    b = boundary_loops(F)[0]
    UV2[b[0]] = -UV2[b[0]] * 2
    assert boundary_self_intersections(UV2, F) > 0
    assert boundary_self_intersections(V[:, :2], F) == 0


def test_duplicated_vt_with_equal_coordinates_is_not_a_crossing():
    V, F = synthetic.planar_disk(rings=4)
    UV = np.vstack([V[:, :2], V[:, :2]])
    FUV = F.copy()
    FUV[::2] += len(V)  # every other face uses a copy of the same vt: a "seam" of coincident edges
    assert boundary_self_intersections(UV, FUV) == 0
    assert distortion_metrics(V, F, UV, FUV)["flipped"] == 0
