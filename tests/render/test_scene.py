"""Renders (`uvtool.render.scene`): the checker, heatmaps, occlusion, framing, normals."""

import numpy as np
import pytest
from conftest import flat_grid, folded_mesh

from uvtool.errors import InputError
from uvtool.io.image import read_image, to_uint8, write_image
from uvtool.render.camera import parse_view
from uvtool.render.colors import FLIP_COLOR
from uvtool.render.layout import checker_texture
from uvtool.render.scene import face_colors, render_mesh, render_view

SQUARE_V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])


SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])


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


@pytest.mark.parametrize("metric", ["stretch", "area", "conformal", "flips"])
def test_flipped_face_gets_the_flip_colour(metric):
    V, F, UV = folded_mesh()
    colors, key = face_colors(metric, V, F, UV, None)
    assert key["flipped"] == 1
    assert np.allclose(colors[1], FLIP_COLOR) and not np.allclose(colors[0], FLIP_COLOR)
    img, face = render_view(V, F, 60, 90, parse_view("front"), UV=UV, colors=colors, ortho=True, margin=0.0)
    assert np.allclose(img[face == 1], FLIP_COLOR)
    assert not np.allclose(img[face == 0], FLIP_COLOR)


def test_render_mesh_grid_colorbar_and_determinism():
    V, F = flat_grid(6)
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
