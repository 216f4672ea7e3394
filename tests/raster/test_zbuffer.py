"""The z-buffer rasterizer (`uvtool.raster.zbuffer`) against brute force and ray casting."""

import numpy as np
from conftest import flat_grid

from uvtool.raster.zbuffer import edge_setup, interpolate, rasterize
from uvtool.render.camera import frame, parse_view
from uvtool.render.scene import render_view


def test_occlusion_front_quad_hides_back_quad():
    Vb, Fb = flat_grid(4, z=0.0)
    Vf, Ff = flat_grid(2, z=0.5)
    Vf[:, :2] = 0.25 + 0.5 * Vf[:, :2]  # the front quad covers the middle half
    V = np.r_[Vb, Vf]
    for F in (np.r_[Fb, Ff + len(Vb)], np.r_[Ff + len(Vb), Fb]):  # either drawing order
        front = np.zeros(len(F), dtype=bool)
        front[np.flatnonzero((F >= len(Vb)).all(axis=1))] = True
        for ortho in (True, False):
            _, face = render_view(V, F, 80, 80, parse_view("front"), UV=V[:, :2], ortho=ortho, margin=0.0)
            mid = face[25:55, 25:55]
            assert (mid >= 0).all() and front[mid].all()
            # from behind, the back quad hides the front one
            _, face_b = render_view(V, F, 80, 80, parse_view("back"), UV=V[:, :2], ortho=ortho, margin=0.0)
            assert (~front[face_b[face_b >= 0]]).all()


def test_rasterize_matches_brute_force_point_in_triangle():
    rng = np.random.default_rng(3)
    P = rng.uniform(-5, 45, size=(30, 2))
    key = rng.uniform(0, 1, size=30)
    F = rng.integers(0, 30, size=(40, 3))
    face = rasterize(P, key, F, 40, 32)
    # slow loop version: nearest (then lowest id) face whose closed triangle holds the centre
    for j in range(32):
        for i in range(40):
            c = np.array([i + 0.5, j + 0.5])
            best = (np.inf, -1)
            for f, (a, b, d) in enumerate(F):
                A, B, D = P[a], P[b], P[d]
                area = (B[0] - A[0]) * (D[1] - A[1]) - (B[1] - A[1]) * (D[0] - A[0])
                if area == 0:
                    continue
                l = [((Q2[0] - Q1[0]) * (c[1] - Q1[1]) - (Q2[1] - Q1[1]) * (c[0] - Q1[0])) / area
                     for Q1, Q2 in ((B, D), (D, A), (A, B))]
                if min(l) >= -1e-12:
                    z = np.float32(max(l[0] * key[a] + l[1] * key[b] + l[2] * key[d], 0))
                    if (z, f) < best:
                        best = (z, f)
            assert face[j, i] == best[1], (i, j)


def test_perspective_correct_interpolation_matches_ray_casting():
    V, F = flat_grid(3)
    V = V @ np.array([[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]])  # tilted towards the camera
    V[:, 0] *= 2
    cam = frame(V, 120, 90, (30.0, 20.0))
    P, key, q = cam.project(V)
    setup = edge_setup(P, F)
    face = rasterize(P, key, F, 120, 90, setup)
    # interpolate the corners' own 3D positions: the result must be the point the ray hits
    pix, X = interpolate(face, setup, q[F], V[F])
    f = face.ravel()[pix]
    x, y = pix % 120 + 0.5, pix // 120 + 0.5
    s = np.c_[(x - 60) / cam.scale + cam.center[0], -(y - 45) / cam.scale + cam.center[1]]
    d = cam.forward + s[:, :1] * cam.right + s[:, 1:] * cam.up
    A, B, C = V[F[f, 0]], V[F[f, 1]], V[F[f, 2]]
    n = np.cross(B - A, C - A)
    t = np.einsum("kd,kd->k", n, A - cam.eye) / np.einsum("kd,kd->k", n, d)
    hit = cam.eye + t[:, None] * d
    assert len(pix) > 1000
    assert np.abs(X - hit).max() < 1e-5 * np.ptp(V, axis=0).max()
    # and plain screen-space interpolation is not the same thing (the test can fail)
    _, X_affine = interpolate(face, setup, np.ones_like(q[F]), V[F])
    assert np.abs(X_affine - hit).max() > 1e-2
