"""Pixel-level tests of the renderer, the colour maps, the layout images and the image IO."""

import numpy as np
import pytest

from uvtool.errors import InputError
from uvtool.io.image import read_image, to_uint8, write_image
from uvtool.render.camera import VIEWS, frame, parse_view, view_axes
from uvtool.render.colors import FLIP_COLOR, OVERLAP_COLOR, apply_colormap, colormap_lut, parse_color
from uvtool.render.draw import colorbar, segment_mask
from uvtool.render.layout import checker_texture, layout_image
from uvtool.render.raster import edge_setup, interpolate, rasterize
from uvtool.render.scene import checker_colors, face_colors, render_mesh, render_view

SQUARE_V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])


def _grid(n, z=0.0):
    """An n x n grid of squares on [0, 1]^2 at height z, two triangles each."""
    x = np.linspace(0, 1, n + 1)
    X, Y = np.meshgrid(x, x)
    V = np.c_[X.ravel(), Y.ravel(), np.full(X.size, z)]
    k = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()
    F = np.r_[np.c_[k, k + 1, k + n + 2], np.c_[k, k + n + 2, k + n + 1]]
    return V, F


@pytest.mark.parametrize("ortho", [True, False])
@pytest.mark.parametrize("size,squares", [(64, 8), (96, 6), (50, 5)])
def test_unit_square_gives_the_exact_checker(ortho, size, squares):
    # facing the camera the map is affine (perspective too), the headlight gives exactly 1
    img, face = render_view(SQUARE_V, SQUARE_F, size, size, parse_view("front"), UV=SQUARE_V[:, :2],
                            checker=squares, ortho=ortho, margin=0.0)
    assert (face >= 0).all()
    assert np.array_equal(to_uint8(img), to_uint8(checker_texture(size, squares)))


def test_unit_square_checker_through_render_mesh_and_png(tmp_path):
    img, info = render_mesh(SQUARE_V, SQUARE_F, SQUARE_V[:, :2], None, 64, 64, views=["front"], checker=4,
                            ortho=True, margin=0.0, aa=1)
    assert info["covered_pixels"] == 64 * 64
    write_image(tmp_path / "sq.png", img)
    back = read_image(tmp_path / "sq.png")
    assert back.dtype == np.uint8 and back.shape == (64, 64, 3)
    assert np.array_equal(back, to_uint8(checker_texture(64, 4)))


def test_occlusion_front_quad_hides_back_quad():
    Vb, Fb = _grid(4, z=0.0)
    Vf, Ff = _grid(2, z=0.5)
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
    V, F = _grid(3)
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


def test_views_and_camera_axes():
    for name, (az, el) in VIEWS.items():
        r, u, f = view_axes(az, el)
        M = np.array([r, u, f])
        assert np.allclose(M @ M.T, np.eye(3), atol=1e-12), name
        assert np.linalg.det(M) < 0  # right, up, forward: a left-handed screen frame, as cameras are
    assert np.allclose(view_axes(*VIEWS["front"])[2], [0, 0, -1])
    assert np.allclose(view_axes(*VIEWS["side"])[2], [-1, 0, 0])
    assert np.allclose(view_axes(*VIEWS["top"])[2], [0, -1, 0])
    assert np.allclose(view_axes(*VIEWS["front"], up="z")[1], [0, 0, 1])
    assert parse_view("30,-10") == (30.0, -10.0)
    for bad in ("sideways", "1,2,3", "0,95", "nan,0"):
        with pytest.raises(InputError):
            parse_view(bad)


def test_auto_framing_fills_the_image():
    V, F = _grid(4)
    V = V * [3.0, 1.0, 1.0] + [100.0, -50.0, 7.0]  # anywhere, any aspect
    for view in ("front", "three-quarter", "top"):
        for ortho in (False, True):
            cam = frame(V, 200, 100, parse_view(view), ortho=ortho, margin=0.1)
            P, _, _ = cam.project(V)
            lo, hi = P.min(axis=0), P.max(axis=0)
            assert lo.min() >= -1e-6 and hi[0] <= 200 + 1e-6 and hi[1] <= 100 + 1e-6
            ext = hi - lo
            assert max(ext[0] / 200, ext[1] / 100) == pytest.approx(0.9, abs=1e-6)
            assert np.allclose((lo + hi) / 2, [100, 50], atol=1e-6)


def test_heatmap_colors_equal_the_colormap_at_known_values():
    # two separate triangles: identity UVs, and UVs stretched 2x along x
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [2, 1, 0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    UV = V[:, :2] * 0.1
    UV[3:, 0] = 0.5 + 2 * (UV[3:, 0] - 0.2)
    # normalized so the total areas agree: sqrt(1.5) for the first, sqrt(0.9375) for the second
    expected = np.array([np.sqrt(1.5), np.sqrt((1.5 / 4 + 1.5) / 2)])
    colors, key = face_colors("stretch", V, F, UV, None, value_range=(0.0, 2.0))
    lut = colormap_lut("viridis")
    idx = np.rint(expected / 2 * 255).astype(int)
    assert np.allclose(colors, lut[idx])
    img, _ = render_view(V, F, 120, 40, parse_view("front"), UV=UV, colors=colors, ortho=True, margin=0.0)
    # a pixel inside each triangle (flat, facing the headlight: shading factor exactly 1)
    assert np.allclose(img[30, 10], lut[idx[0]]) and np.allclose(img[30, 90], lut[idx[1]])
    # values on table points get exactly the table colour, NaN the no-value colour
    vals = np.array([0.0, 0.5, 1.0, np.nan])
    out = apply_colormap(vals, 0.0, 1.0, "viridis", n=3)
    assert np.allclose(out[:3], colormap_lut("viridis", 3)) and not np.allclose(out[3], out[0])


def test_colorbar_shows_the_colormap_top_to_bottom():
    img = colorbar(300, 100, 1.0, 3.0, "viridis", "L2 stretch")
    lut = colormap_lut("viridis")
    col = img[:, 25]  # inside the bar
    inside = np.flatnonzero(np.abs(col - lut[None, 0]).sum(axis=1) < 1e-9)
    top = np.flatnonzero(np.abs(col - lut[None, 255]).sum(axis=1) < 1e-9)
    assert len(inside) and len(top) and top.max() < inside.min()  # high values on top


def _folded():
    """A chart of two triangles, the small one folded over the shared edge (flipped)."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0], [1, -1, 0]])
    F = np.array([[0, 1, 2], [0, 3, 1]])
    UV = V[:, :2].copy()
    UV[3] = [0.6, 0.4]  # reflected to the other side of edge (0, 1): flipped
    return V, F, UV


@pytest.mark.parametrize("metric", ["stretch", "area", "conformal", "flips"])
def test_flipped_face_gets_the_flip_colour(metric):
    V, F, UV = _folded()
    colors, key = face_colors(metric, V, F, UV, None)
    assert key["flipped"] == 1
    assert np.allclose(colors[1], FLIP_COLOR) and not np.allclose(colors[0], FLIP_COLOR)
    img, face = render_view(V, F, 60, 90, parse_view("front"), UV=UV, colors=colors, ortho=True, margin=0.0)
    assert np.allclose(img[face == 1], FLIP_COLOR)
    assert not np.allclose(img[face == 0], FLIP_COLOR)


def test_render_mesh_grid_colorbar_and_determinism():
    V, F = _grid(6)
    V[:, 2] = 0.3 * np.sin(3 * V[:, 0])
    UV = V[:, :2] * [1.0, 0.5]
    a, info = render_mesh(V, F, UV, None, 300, 200, views=["grid"], color_by="stretch")
    b, _ = render_mesh(V, F, UV, None, 300, 200, views=["grid"], color_by="stretch")
    assert a.shape == (200, 300, 3) and np.array_equal(a, b)
    assert info["views"] == ["front", "side", "top", "three-quarter"] and info["lo"] < info["hi"]
    with pytest.raises(InputError):
        render_mesh(V, F, None, None, 64, 64)
    with pytest.raises(InputError):
        render_mesh(V, F, UV, None, 64, 64, color_by="nope")


def test_checker_texture_agrees_with_render_checker():
    tex = checker_texture(40, 5)
    r, c = np.mgrid[0:40, 0:40]
    uv = np.c_[(c.ravel() + 0.5) / 40, 1 - (r.ravel() + 0.5) / 40]
    assert np.allclose(tex.reshape(-1, 3), checker_colors(uv, 5))
    assert checker_texture((30, 20), 3).shape == (20, 30, 3)


def test_segment_mask_draws_exact_rows_and_diagonals():
    m = segment_mask([[0.0, 3.5]], [[10.0, 3.5]], 8, 10)
    assert m[3].all() and m.sum() == 10
    d = segment_mask([[0.5, 0.5]], [[7.5, 7.5]], 8, 8)
    assert np.array_equal(d, np.eye(8, dtype=bool))


def test_layout_marks_overlaps_and_flips():
    # two charts on top of each other
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [2, 1, 0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    UV = np.array([[0.1, 0.1], [0.8, 0.1], [0.1, 0.8]] * 2)
    img, info = layout_image(V, F, UV, F, size=64, wireframe=False, outlines=False)
    over = np.all(img == OVERLAP_COLOR, axis=2)
    assert info["overlap_pixels"] == over.sum() > 500
    # apart: no overlap
    UV2 = UV.copy()
    UV2[3:] = [[0.9, 0.9], [0.95, 0.9], [0.9, 0.95]]
    _, info2 = layout_image(V, F, UV2, F, size=64)
    assert info2["overlap_pixels"] == 0
    Vf, Ff, UVf = _folded()
    img3, info3 = layout_image(Vf, Ff, UVf * 0.4 + 0.1, Ff, size=64, wireframe=False, outlines=False, aa=1)
    assert info3["flipped"] == 1 and np.all(img3 == FLIP_COLOR, axis=2).sum() > 10


def test_layout_fill_equals_pixel_centre_coverage():
    from uvtool.atlas.raster import center_coverage

    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2]])
    UV = np.array([[0.1, 0.2], [0.9, 0.3], [0.3, 0.85]])
    img, info = layout_image(V, F, UV, F, size=50, wireframe=False, outlines=False, aa=1, mark_overlaps=False)
    pix = center_coverage(UV, F, 50)  # rows from v = 0 up
    expect = np.zeros(2500, dtype=bool)
    expect[pix] = True
    filled = ~np.all(np.isclose(img, img[0, 0]), axis=2)  # the corner is outside the triangle
    assert np.array_equal(filled, expect.reshape(50, 50)[::-1]) and info["covered_pixels"] == len(pix)


def test_image_io_formats_and_atomicity(tmp_path):
    img = np.random.default_rng(0).uniform(size=(20, 30, 3))
    for ext in (".png", ".tif", ".jpg"):
        write_image(tmp_path / f"a{ext}", img)
        back = read_image(tmp_path / f"a{ext}")
        assert back.shape == (20, 30, 3) and back.dtype == np.uint8
        if ext != ".jpg":
            assert np.array_equal(back, to_uint8(img))
    write_image(tmp_path / "a.exr", img)
    assert np.allclose(read_image(tmp_path / "a.exr"), img, atol=1e-6)
    a, b = tmp_path / "x.png", tmp_path / "y.png"
    write_image(a, img)
    write_image(b, img)
    assert a.read_bytes() == b.read_bytes()
    with pytest.raises(InputError):
        write_image(tmp_path / "a.bmp", img)
    with pytest.raises(InputError):
        write_image(tmp_path / "missing" / "a.png", img)
    with pytest.raises(Exception):
        write_image(tmp_path / "bad.png", np.zeros((4, 4, 7)))  # no format takes 7 channels
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["a.png", "a.tif", "a.jpg", "a.exr", "x.png", "y.png"])


def test_parse_color():
    assert np.allclose(parse_color("#ff8000"), [1, 128 / 255, 0])
    assert np.allclose(parse_color("255,0,0"), [1, 0, 0])
    assert np.allclose(parse_color("0.5,0.5,0.5"), [0.5] * 3)
    assert np.allclose(parse_color("black"), [0, 0, 0])
    for bad in ("#12", "purple-ish", "300,0,0", "-1,0,0"):
        with pytest.raises(InputError):
            parse_color(bad)


def test_back_face_culling_changes_nothing_on_closed_meshes():
    from uvtool.render.scene import closed_orientation
    from uvtool.synthetic import torus

    V, F = torus(30, 12)
    assert closed_orientation(V, F) == 1
    assert closed_orientation(V, F[:, ::-1]) == -1
    assert closed_orientation(SQUARE_V, SQUARE_F) is None
    assert closed_orientation(V, F[1:]) is None  # a hole
    UV = V[:, :2] * 0.3
    for Fo, sign in ((F, 1), (F[:, ::-1], -1)):
        for view in ("three-quarter", "top", "10,-60"):
            a, fa = render_view(V, Fo, 90, 70, parse_view(view), UV=UV)
            b, fb = render_view(V, Fo, 90, 70, parse_view(view), UV=UV, cull=sign)
            assert np.array_equal(fa, fb) and np.array_equal(a, b)
        # culling with the wrong sign removes the visible side: the test can fail
        _, fw = render_view(V, Fo, 90, 70, parse_view("three-quarter"), UV=UV, cull=-sign)
        assert not np.array_equal(fa, fw)


def test_normals_are_shared_across_split_seams():
    from uvtool.render.scene import vertex_normals
    from uvtool.synthetic import torus

    V, F = torus(20, 10)
    # split every vertex of the first 40 faces (as glTF does along UV seams)
    Fs = F.copy()
    extra = np.unique(F[:40])
    new = {int(v): len(V) + k for k, v in enumerate(extra)}
    Fs[:40] = np.vectorize(new.get)(F[:40])
    Vs = np.r_[V, V[extra]]
    Ns = vertex_normals(Vs, Fs)
    N = vertex_normals(V, F)
    assert np.allclose(Ns[:len(V)], N) and np.allclose(Ns[len(V):], N[extra])
