"""Geometric measures (`uvtool.geometry.measures`)."""

import numpy as np

from uvtool import synthetic
from uvtool.geometry.measures import face_frames, face_normals


def test_face_normals_and_frames_are_isometric():
    V, F = synthetic.bumpy_disk(rings=6)
    N = face_normals(V, F)
    assert np.allclose(np.linalg.norm(N, axis=1), 1)
    X = face_frames(V, F)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        l3 = np.linalg.norm(V[F[:, a]] - V[F[:, b]], axis=1)
        l2 = np.linalg.norm(X[:, a] - X[:, b], axis=1)
        assert np.allclose(l2, l3)
    assert np.all(X[:, 2, 1] > 0)
