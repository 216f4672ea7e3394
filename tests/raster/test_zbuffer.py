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
                    best = min(best, (z, f))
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


def _zbuffer_reference(P, key, F, W, H):
    """The face seen at every pixel centre, face by face over the whole image (no box, no
    spans): the edge functions of `edge_setup` >= 0 at the centre, the nearest float32 depth
    of the face's screen plane, then the lowest face id."""
    A, B, C, area2 = edge_setup(P, F)
    I, J = np.meshgrid(np.arange(W), np.arange(H))
    cx, cy = I + 0.5, J + 0.5
    best = np.full((H, W), np.inf)
    face = np.full((H, W), -1)
    Z = key[F]
    for f in range(len(F)):
        if area2[f] == 0:
            continue
        lo, hi = P[F[f]].min(axis=0), P[F[f]].max(axis=0)
        ok = (I >= lo[0] - 0.5) & (I <= hi[0] - 0.5) & (J >= lo[1] - 0.5) & (J <= hi[1] - 0.5)
        for k in range(3):
            ok &= (A[f, k] * cy - C[f, k]) - B[f, k] * cx >= 0
        Zr = Z[f, [2, 0, 1]] / area2[f]
        zx, zy, z0 = -(B[f] * Zr).sum(), (A[f] * Zr).sum(), -(C[f] * Zr).sum()
        z = np.maximum(zx * cx + zy * cy + z0, 0.0).astype(np.float32)
        nearer = ok & (z < best)
        best[nearer] = z[nearer]
        face[nearer] = f
    return face


def test_rasterize_fans_of_slivers_match_the_per_pixel_reference():
    W, H = 70, 50
    rng = np.random.default_rng(11)
    n = 400
    a = 2 * np.pi * np.arange(n) / n
    parts, faces = [], []
    for centre, radius, star in (((30.123, 24.057), 40.0, False), ((41.61, 20.33), 18.0, True)):
        r = radius * np.where((np.arange(n) % 2 == 1) & star, 0.3, 1.0)
        rim = np.asarray(centre) + r[:, None] * np.c_[np.cos(a + 0.01), np.sin(a + 0.01)]
        base = sum(len(p) for p in parts)
        if star:  # around a centre vertex
            parts.append(np.r_[[centre], rim])
            faces.append(base + np.c_[np.zeros(n, int), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n])
        else:  # from one corner: slivers across the image, partly outside it
            parts.append(rim)
            faces.append(base + np.c_[np.zeros(n - 2, int), np.arange(1, n - 1), np.arange(2, n)])
    P = np.concatenate(parts)
    F = np.concatenate(faces)
    key = rng.uniform(0.1, 1.0, len(P))
    got = rasterize(P, key, F, W, H)
    assert (got >= 0).sum() > 1000
    assert np.array_equal(got, _zbuffer_reference(P, key, F, W, H))
