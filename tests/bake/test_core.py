"""Baking against analytic ground truth: a unit sphere baked onto a coarse sphere's atlas."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from uvtool.bake.core import Surface, ambient_occlusion, bake
from uvtool.bake.dilate import dilate
from uvtool.bake.encode import encode
from uvtool.bake.texels import texel_samples
from uvtool.geometry.measures import doublearea
from uvtool.rays.cast import RayCaster
from uvtool.rays.registry import available
from uvtool.render.scene import vertex_normals
from conftest import icosphere, shared_mesh


def sphere_low():
    from uvtool.atlas.pipeline import build_atlas

    V, F = icosphere(2)
    atlas = build_atlas(V, F, resolution=256, padding=2)
    F = atlas.F
    return Surface(V, F, vertex_normals(V, F)[F], atlas.UV, atlas.FUV)


@pytest.fixture(scope="module")
def spheres():
    V, F = icosphere(5)
    high = Surface(V, F, vertex_normals(V, F)[F], ids=np.zeros(len(F), dtype=np.int64))
    low = sphere_low()
    res = bake(low, high, ["normal", "object-normal", "position", "displacement"], 256, 0.2)
    return low, high, res


def angle_deg(a, b):
    c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(c, -1, 1)))


def test_object_normals_are_the_sphere_normals_at_the_hits(spheres):
    _, _, res = spheres
    assert res.hit.all() and res.info["texels"] > 10000
    X = res.maps["position"]
    assert np.abs(np.linalg.norm(X, axis=1) - 1).max() < 1e-3  # the hits lie on HIGH
    assert angle_deg(res.maps["object-normal"], X).max() < 0.5


def test_displacement_is_the_distance_to_the_unit_sphere(spheres):
    _, _, res = spheres
    d = res.maps["displacement"][:, 0]
    expected = 1 - np.linalg.norm(res.points, axis=1)
    assert np.abs(d - expected).max() < 1e-3
    assert d.min() > 0  # LOW's chords lie inside the sphere


def test_tangent_normals_rebuild_the_object_normals(spheres):
    # the renderer's side: normalize(x T + y B + z N) with the same frame is HIGH's normal
    from uvtool.geometry.tangents import mikktspace

    low, _, res = spheres
    pix, face, bary = texel_samples(low.UV, low.FUV, 256)
    assert np.array_equal(pix, res.pixel)
    T4 = mikktspace(low.V[low.F], low.normals, low.UV[low.FUV])
    T = np.einsum("tc,tcd->td", bary, T4[face, :, :3])
    N = np.einsum("tc,tcd->td", bary, low.normals[face])
    B = T4[face, 0, 3][:, None] * np.cross(N, T)
    x = res.maps["normal"]
    rebuilt = x[:, :1] * T + x[:, 1:2] * B + x[:, 2:] * N
    assert angle_deg(rebuilt, res.maps["object-normal"]).max() < 1e-4  # arccos resolves ~1e-6 degrees
    assert (x[:, 2] > 0.9).all()  # HIGH is close to LOW's shading: near (0, 0, 1)


def test_baking_a_mesh_onto_itself_gives_flat_normals():
    low = sphere_low()
    res = bake(low, low, ["normal", "displacement"], 256, 0.1)
    assert res.hit.all()
    assert np.abs(res.maps["normal"] - [0, 0, 1]).max() < 1e-6
    assert np.abs(res.maps["displacement"]).max() < 1e-9
    img, covered = encode(res, "normal", raw=False)
    rgb = np.rint(img[covered] * 255)
    assert np.abs(rgb - [128, 128, 255]).max() <= 1


@pytest.mark.skipif(not available("embree"), reason="embreex is not installed")
def test_numpy_backend_bakes_the_same_maps(spheres):
    low, high, res = spheres
    other = bake(low, high, ["normal", "displacement"], 256, 0.2, backend="numpy")
    assert np.abs(other.maps["normal"] - res.maps["normal"]).max() < 1e-6
    assert np.abs(other.maps["displacement"] - res.maps["displacement"]).max() < 1e-9


def test_a_cage_gives_the_same_distances(spheres):
    low, high, res = spheres
    caged = bake(low, high, ["displacement"], 256, 0.2, cage=low.V * 1.1)
    assert caged.hit.all()
    assert np.abs(caged.maps["displacement"] - res.maps["displacement"]).max() < 2e-3
    # a cage that touches LOW (here: is LOW) falls back to the nearest hit either way
    touching = bake(low, high, ["displacement"], 256, 0.2, cage=low.V)
    assert np.array_equal(touching.maps["displacement"], res.maps["displacement"])


def test_ambient_occlusion_under_a_disk():
    # a point under a disk of radius r at height h: the cosine-weighted unoccluded fraction is
    # h^2 / (r^2 + h^2)
    k, r, h = 512, 1.0, 0.5
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    V = np.vstack([[0, 0, h], np.column_stack([r * np.cos(a), r * np.sin(a), np.full(k, h)])])
    F = np.column_stack([np.zeros(k, int), 1 + np.arange(k), 1 + (np.arange(k) + 1) % k])
    caster = RayCaster(V, F)
    p = np.zeros((1, 3))
    n = np.array([[0.0, 0.0, 1.0]])
    ao = ambient_occlusion(caster, p, n, 1024, 10.0, np.array([0]))
    assert abs(ao[0] - h * h / (r * r + h * h)) < 0.01
    assert ambient_occlusion(caster, p, n, 64, 0.4, np.array([0]))[0] == 1.0  # out of reach
    assert ambient_occlusion(caster, p, -n, 64, 10.0, np.array([0]))[0] == 1.0  # facing away


def test_dilation_copies_the_nearest_covered_texel():
    rng = np.random.default_rng(0)
    covered = np.zeros((40, 40), dtype=bool)
    covered[5:15, 8:20] = True
    covered[25:33, 22:35] = rng.random((8, 13)) > 0.3
    img = rng.random((40, 40, 3))
    out, filled = dilate(img, covered, 4)
    cov = np.argwhere(covered)
    tree = cKDTree(cov)
    for r, c in np.argwhere(~covered):
        dist, idx = tree.query([r, c], k=16)
        near = cov[idx[dist <= dist[0] + 1e-9]]
        if dist[0] <= 4:
            assert filled[r, c]
            assert any(np.array_equal(out[r, c], img[a, b]) for a, b in near), (r, c)
        else:
            assert not filled[r, c] and np.array_equal(out[r, c], img[r, c])
    assert np.array_equal(out[covered], img[covered])


def test_gutter_texels_carry_their_border_value(spheres):
    _, _, res = spheres
    img, covered = encode(res, "object-normal", raw=True)
    out, filled = dilate(img, covered, 3)
    gutter = np.argwhere(filled & ~covered)
    assert len(gutter) > 1000
    cov = np.argwhere(covered)
    dist, idx = cKDTree(cov).query(gutter, k=8)
    for (r, c), d, i in zip(gutter, dist, idx):
        near = cov[i[d <= d[0] + 1e-9]]
        assert d[0] <= 3
        assert any(np.array_equal(out[r, c], img[a, b]) for a, b in near)


@pytest.mark.parametrize("backend", ["embree", "numpy"])
def test_hard_surface_asset_baked_onto_itself_misses_no_texel(backend):
    # flat-shaded walls meeting at angles: texel centres on an edge must still hit (the bake
    # moves them a hair inside their triangle)
    from uvtool.atlas.pipeline import build_atlas
    from uvtool.io import read_mesh

    if not available(backend):
        pytest.skip(f"{backend} is not installed")
    path = shared_mesh("assets/city-builder-building-small-a.glb")
    mesh = read_mesh(path, asset=True)
    N = mesh.asset.corner_normals()
    atlas = build_atlas(mesh.V, mesh.F, resolution=512, padding=2)
    assert np.array_equal(np.sort(atlas.F, axis=1), np.sort(mesh.F, axis=1))
    order = np.argsort(atlas.F, axis=1)  # the corners' normals follow atlas.F's corner order
    src = np.argsort(mesh.F, axis=1)
    Nc = np.empty_like(N)
    np.put_along_axis(Nc, order[..., None], np.take_along_axis(N, src[..., None], axis=1), axis=1)
    low = Surface(mesh.V, atlas.F, Nc, atlas.UV, atlas.FUV)
    res = bake(low, low, ["normal"], 512, 0.1, backend=backend)
    assert res.info["texels"] > 100000
    # every texel of a triangle with an area hits (zero-area triangles cannot be hit)
    _, face, _ = texel_samples(low.UV, low.FUV, 512)
    solid = doublearea(low.V, low.F)[face] > 0
    assert solid.sum() > 100000
    assert res.hit[solid].all()
    # the flat normal, or its opposite where a double-sided wall's back face (at the same place,
    # turned the other way) is the hit
    assert np.abs(np.abs(res.maps["normal"][solid]) - [0, 0, 1]).max() < 1e-5
    assert (res.maps["normal"][solid, 2] > 0).mean() > 0.9


def test_worker_processes_bake_the_same_maps(spheres):
    low, high, res = spheres
    maps = ["normal", "object-normal", "position", "displacement", "ao"]
    import uvtool.bake.core as core

    one = bake(low, high, maps, 256, 0.2, ao_rays=4, workers=1)
    limit = core.PARALLEL_TEXELS
    core.PARALLEL_TEXELS = 1000  # 30,419 texels: shared among three processes
    try:
        two = bake(low, high, maps, 256, 0.2, ao_rays=4, workers=3)
    finally:
        core.PARALLEL_TEXELS = limit
    assert one.info["workers"] == 1 and two.info["workers"] == 3
    for m in maps:
        assert np.array_equal(one.maps[m], two.maps[m]), m
    assert np.array_equal(one.hit, two.hit) and np.array_equal(one.points, two.points)
