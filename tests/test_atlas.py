"""Atlas pipeline: pre-processing, segmentation, chart checks, and whole atlases."""

import numpy as np
import pytest

from uvtool.atlas.charts import disk_faces, flatten_chart, local_mesh, triangle_chart
from uvtool.atlas.pipeline import build_atlas, segment
from uvtool.atlas.preprocess import manifold_pieces, weld_coincident
from uvtool.atlas.raster import atlas_pixel_report
from uvtool.atlas.segment import bisect, dual_graph
from uvtool.metrics.atlas import atlas_metrics
from uvtool.operators.geometry import doublearea, signed_doublearea_2d
from uvtool.param import get_method
from uvtool.synthetic import cylinder_patch, grid as grid_faces, moebius, torus, tube
from uvtool.topology import connected_components, describe

from conftest import shared_meshes


def grid(nu, nv):
    """A flat nu x nv vertex grid in the z = 0 plane: (V, F)."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    V = np.stack([i.ravel(), j.ravel(), np.zeros(nu * nv)], 1).astype(np.float64)
    return V, grid_faces(nu, nv)


def _sphere(sub=3):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=sub)
    return np.asarray(s.vertices, dtype=np.float64), np.asarray(s.faces, dtype=np.int64)


# --- pre-processing -----------------------------------------------------------

def test_weld_keeps_lowest_index_and_merges_signed_zero():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.0, -0.0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)
    assert weld_coincident(V).tolist() == [0, 1, 0, 1, 4]


def test_soup_welds_into_one_manifold_piece():
    V, F = _sphere(2)
    soup_V = V[F].reshape(-1, 3)  # every corner its own vertex, as STL stores it
    soup_F = np.arange(len(soup_V)).reshape(-1, 3)
    w = weld_coincident(soup_V)
    P = manifold_pieces(soup_V, w[soup_F])
    assert P.labels.max() == 0 and P.nonmanifold_edges == 0
    assert describe(P.F)["euler_characteristic"] == 2


def test_pinch_vertex_is_split_and_pieces_separate():
    # two triangles touching at vertex 0 only (a bow tie)
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    P = manifold_pieces(V, F)
    assert P.split_vertices == 1
    assert P.labels.tolist() == [0, 1]
    assert len(set(P.F[0]) & set(P.F[1])) == 0
    assert np.array_equal(V[P.vertex[P.F]], V[F])  # every corner keeps its position


def test_nonmanifold_edge_is_cut():
    # three triangles on edge (0, 1)
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]], dtype=float)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    P = manifold_pieces(V, F)
    assert P.nonmanifold_edges == 1
    assert len(np.unique(P.labels)) == 3
    assert len(P.glued) == 0


def test_inconsistent_winding_is_reoriented_minority_only():
    V, F = _sphere(2)
    F = F.copy()
    bad = np.array([3, 17, 40])
    F[bad] = F[bad][:, [0, 2, 1]]
    P = manifold_pieces(V, F)
    assert np.flatnonzero(P.reoriented).tolist() == bad.tolist()


def test_moebius_is_one_nonorientable_piece():
    V, F = moebius()
    P = manifold_pieces(V, F)
    assert P.labels.max() == 0
    verts, Fl = local_mesh(P.F)
    assert disk_faces(Fl) is None  # chi = 0


# --- chart checks ---------------------------------------------------------------

def test_disk_faces_accepts_disks_and_rejects_others():
    V, F = grid(6, 5)
    assert disk_faces(F) is not None
    _, Ft = tube()
    assert disk_faces(Ft) is None  # two boundary loops
    _, Fs = _sphere(1)
    assert disk_faces(Fs) is None  # closed
    # two squares touching at one corner vertex: boundary pinched
    Vg, Fg = grid(3, 3)
    F2 = np.concatenate([Fg, Fg + 9])
    F2[F2 == 9] = 8
    verts, Fl = local_mesh(F2)
    assert disk_faces(Fl) is None


def test_disk_faces_repairs_winding():
    V, F = grid(5, 5)
    F = F.copy()
    F[[2, 7]] = F[[2, 7]][:, [0, 2, 1]]
    Fd = disk_faces(F, V)
    assert Fd is not None
    lo = np.flatnonzero(np.any(Fd != F, axis=1))
    assert lo.tolist() == [2, 7]


def test_triangle_chart_is_isometric():
    V = np.array([[0.1, 0.2, 0.3], [1.0, -0.5, 2.0], [0.3, 1.5, -1.0]])
    F = np.array([[0, 1, 2]])
    UV = triangle_chart(V, F)
    for i, j in [(0, 1), (1, 2), (2, 0)]:
        assert np.isclose(np.linalg.norm(UV[i] - UV[j]), np.linalg.norm(V[i] - V[j]))
    assert signed_doublearea_2d(UV, F)[0] > 0


def test_flatten_chart_reports_stretch_failure_and_keeps_map():
    V, F = _sphere(3)
    keep = V[F].mean(axis=1)[:, 2] > -0.3  # a cap bigger than a hemisphere
    verts, Fl = local_mesh(F[keep])
    Fd = disk_faces(Fl, V[verts])
    assert Fd is not None
    arap = get_method("arap").func
    UV, status, stretch = flatten_chart(V[verts], Fd, lambda v, f: arap(v, f, iterations=10), max_stretch=1.01)
    assert status in ("stretch", "overlap")
    assert stretch > 1.01


def test_developable_tube_unrolls_isometrically():
    V, F = tube(nu=48, nv=12)
    seg = segment(V, F, method="arap")
    assert 1 <= len(seg.charts) <= 4
    for c in seg.charts:
        assert c.stretch < 1.0 + 1e-3
        Vl = V[seg.pieces.vertex[c.verts]]
        # edge lengths preserved
        for k in range(3):
            a, b = c.F[:, k], c.F[:, (k + 1) % 3]
            l3 = np.linalg.norm(Vl[a] - Vl[b], axis=1)
            l2 = np.linalg.norm(c.UV[a] - c.UV[b], axis=1)
            assert np.allclose(l2, l3, rtol=2e-3)


# --- segmentation ---------------------------------------------------------------

def test_bisect_gives_two_connected_halves():
    V, F = grid(20, 10)
    P = manifold_pieces(V, F)
    W = dual_graph(V[P.vertex], P.F, P.glued)
    a, b = bisect(W, np.arange(len(F)))
    assert len(a) + len(b) == len(F) and len(np.intersect1d(a, b)) == 0
    for half in (a, b):
        assert connected_components(F[half])[0] == 1
    assert 0.3 < len(a) / len(F) < 0.7


@pytest.mark.parametrize("make", [lambda: _sphere(3), lambda: torus(), lambda: moebius(),
                                  lambda: cylinder_patch(), lambda: torus(30, 12, noise=0.05)])
def test_segment_partitions_into_checked_disks(make):
    V, F = make()
    seg = segment(V, F, method="arap", max_stretch=1.05)
    seen = np.concatenate([c.faces for c in seg.charts])
    assert np.array_equal(np.sort(seen), np.arange(len(F)))  # every face in exactly one chart
    for c in seg.charts:
        assert disk_faces(c.F) is not None
        assert np.all(signed_doublearea_2d(c.UV, c.F) > 0)
        assert c.stretch <= 1.05
        Vl = V[seg.pieces.vertex[c.verts]]
        assert np.isclose(np.abs(signed_doublearea_2d(c.UV, c.F)).sum(), doublearea(Vl, c.F).sum())


def test_max_charts_trades_stretch_for_fewer_charts():
    V, F = _sphere(3)
    tight = segment(V, F, max_stretch=1.01)
    loose = segment(V, F, max_stretch=1.01, max_charts=2)
    assert len(loose.charts) < len(tight.charts)
    assert max(c.stretch for c in loose.charts) > 1.01


# --- whole atlases ----------------------------------------------------------------

def _check_atlas(V, F, at, resolution=2048, padding=4):
    m = atlas_metrics(V, at.F, at.UV, at.FUV)
    px = atlas_pixel_report(at.UV, at.FUV, at.chart, resolution, padding)
    assert m["flipped"] == 0 and m["mirrored_charts"] == 0 and m["charts_with_self_overlap"] == 0
    assert m["uv_in_unit_square"]
    assert px["overlapping_pixels"] == 0
    # the output winding is the input's, up to the reported repairs
    assert np.all(np.sort(at.F, axis=1) == np.sort(F, axis=1))
    assert np.all(signed_doublearea_2d(at.UV, at.FUV) > 0)
    return m, px


@pytest.mark.parametrize("resolution,padding", [(512, 2), (2048, 4)])
def test_atlas_of_torus_meets_guarantees(resolution, padding):
    V, F = torus(40, 16)
    at = build_atlas(V, F, resolution=resolution, padding=padding)
    m, px = _check_atlas(V, F, at, resolution, padding)
    assert m["charts"] == len(at.segmentation.charts)
    assert px["utilization"] > 0.3


def test_atlas_is_deterministic():
    V, F = torus(30, 12, noise=0.05)
    a = build_atlas(V, F)
    b = build_atlas(V, F)
    assert np.array_equal(a.UV, b.UV) and np.array_equal(a.FUV, b.FUV) and np.array_equal(a.chart, b.chart)


_REAL = [p for sub in ("closed", "disk", "dirty") for p in shared_meshes(sub)]


@pytest.mark.parametrize("path", _REAL, ids=[p.name for p in _REAL])
def test_every_shared_mesh_unwraps_with_guarantees(path, tmp_path):
    """The Must-show of issue 3: every shared mesh, resolution 2048, padding 4, atlas mode."""
    from uvtool.errors import InputError
    from uvtool.io import read_mesh
    from uvtool.unwrap import unwrap_file

    out = tmp_path / "out.obj"
    try:
        rep = unwrap_file(path, out, atlas=True, resolution=2048, padding=4)
    except InputError as exc:  # too broken to unwrap: a clear message, no output
        assert "no usable faces" in exc.message
        assert not out.exists()
        return
    got = read_mesh(out, with_uv=True)
    src = read_mesh(path)
    assert np.array_equal(got.V, src.V)  # the v list untouched, in order
    m = atlas_metrics(got.V, got.F, got.UV, got.FUV)
    from uvtool.metrics.atlas import chart_labels

    a = doublearea(got.V, got.F)
    good = a > 1e-12 * a.max()
    px = atlas_pixel_report(got.UV, got.FUV[good], chart_labels(got.FUV)[good], 2048, 4)
    assert m["flipped"] == 0 and m["mirrored_charts"] == 0 and m["charts_with_self_overlap"] == 0
    assert px["overlapping_pixels"] == 0
    assert m["uv_in_unit_square"]
    assert rep["guarantees"]["overlapping_pixels"] == 0


# --- coarse-to-fine ---------------------------------------------------------------

def test_collapse_short_edges_removes_slivers_without_holes():
    from uvtool.atlas.coarse import _collapse_short_edges

    V, F = _sphere(2)
    V = np.vstack([V, V[F[0, 0]] + 1e-14])  # a copy of a vertex, a hair away
    # two slivers on the hair-thin edge (v, copy), as edge collapse leaves them
    v = F[0, 0]
    F2 = np.vstack([F, [[v, len(V) - 1, F[0, 1]]], [[len(V) - 1, v, F[0, 2]]]])
    out = _collapse_short_edges(V, F2)
    assert len(out) == len(F)  # the two slivers vanished, nothing else
    assert describe(out)["euler_characteristic"] == 2 and describe(out)["boundary_edges"] == 0


def test_transfer_labels_gives_connected_regions_matching_the_coarse_ones():
    import trimesh

    from uvtool.atlas.coarse import transfer_labels

    Vc, Fc = _sphere(2)
    Vf, Ff = trimesh.remesh.subdivide(Vc, Fc)
    Vf = Vf / np.linalg.norm(Vf, axis=1, keepdims=True)
    lab_c = (Vc[Fc].mean(axis=1)[:, 2] > 0.1).astype(np.int64) + 2 * (Vc[Fc].mean(axis=1)[:, 0] > 0.5)
    P = manifold_pieces(Vf, Ff)
    W = dual_graph(Vf[P.vertex], P.F, P.glued)
    lab = transfer_labels(Vf, Ff, Vc, Fc, lab_c, W)
    # subdivision splits each coarse face into 4 children (trimesh orders them face by face)
    parent = np.repeat(np.arange(len(Fc)), 4) if len(Ff) == 4 * len(Fc) else None
    assert parent is not None
    assert np.mean(lab == lab_c[parent]) > 0.97
    for L in np.unique(lab):
        assert connected_components(Ff[lab == L])[0] == 1


def test_large_pieces_go_coarse_to_fine_and_still_meet_guarantees(monkeypatch):
    import uvtool.atlas.pipeline as pl

    V, F = torus(120, 40, noise=0.002)
    monkeypatch.setattr(pl, "COARSE_ABOVE", 2000)
    import uvtool.atlas.coarse as co

    monkeypatch.setattr(co, "COARSE_FACES", 1500)
    calls = []
    orig = pl.coarse_parts
    monkeypatch.setattr(pl, "coarse_parts", lambda *a: calls.append(1) or orig(*a))
    at = build_atlas(V, F)
    assert calls
    _check_atlas(V, F, at)


def test_worker_processes_give_identical_charts(monkeypatch):
    import uvtool.atlas.pipeline as pl

    monkeypatch.setattr(pl._Pool, "MIN_FACES", 0)  # use the pool even on a small mesh
    V, F = torus(40, 16, noise=0.02)
    one = segment(V, F, workers=1)
    two = segment(V, F, workers=2)
    assert len(one.charts) == len(two.charts) > 1
    for a, b in zip(one.charts, two.charts):
        assert np.array_equal(a.faces, b.faces) and np.array_equal(a.UV, b.UV)
