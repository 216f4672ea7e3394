"""Per-face Jacobians and 2x2 singular values (`uvtool.geometry.jacobian`)."""

import numpy as np

from uvtool import synthetic
from uvtool.geometry import (
    closest_rotations,
    jacobians,
    local_gradients,
    singular_values_2x2,
    svd_2x2,
)


def test_singular_values_match_numpy():
    J = np.random.default_rng(3).standard_normal((500, 2, 2))
    s1, s2 = singular_values_2x2(J)
    ref = np.linalg.svd(J, compute_uv=False)
    assert np.allclose(s1, ref[:, 0]) and np.allclose(np.abs(s2), ref[:, 1])
    assert np.array_equal(s2 < 0, np.linalg.det(J) < 0)
    U, s, Vt = svd_2x2(J)
    assert np.allclose(U @ (s[:, :, None] * Vt), J)
    R = closest_rotations(J)
    # the closest rotation beats random rotations
    t = np.random.default_rng(4).uniform(0, 2 * np.pi, len(J))
    Rr = np.stack([np.stack([np.cos(t), -np.sin(t)], 1), np.stack([np.sin(t), np.cos(t)], 1)], 1)
    assert np.all(((J - R) ** 2).sum((1, 2)) <= ((J - Rr) ** 2).sum((1, 2)) + 1e-12)


def test_jacobian_of_known_linear_map():
    V, F = synthetic.planar_disk(rings=4)
    A = np.array([[1.0, 2.0], [-0.5, 3.0]])
    G, area = local_gradients(V, F)
    J = jacobians(G, V[:, :2] @ A.T, F)
    # local frames are rotations of the plane, so singular values are A's
    s1, s2 = singular_values_2x2(J)
    ref = np.linalg.svd(A, compute_uv=False)
    assert np.allclose(s1, ref[0]) and np.allclose(s2, ref[1])
