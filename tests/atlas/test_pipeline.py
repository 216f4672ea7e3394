"""Whole atlases (`uvtool.atlas.pipeline`): segmentation into checked disks, guarantees on every shared
mesh, coarse-to-fine, workers."""

import numpy as np
import pytest
from conftest import icosphere, shared_meshes

from uvtool.atlas.charts import disk_faces
from uvtool.atlas.pipeline import build_atlas, segment
from uvtool.geometry.measures import doublearea, signed_doublearea_2d
from uvtool.metrics.atlas import atlas_metrics
from uvtool.raster.coverage import atlas_pixel_report
from uvtool.atlas.segment import hard_pairs, quad_partners
from uvtool.synthetic import box, box_with_cylinder, closed_cylinder, cylinder_patch, moebius, torus


@pytest.mark.parametrize("make", [lambda: icosphere(3), lambda: torus(), lambda: moebius(),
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
    V, F = icosphere(3)
    tight = segment(V, F, max_stretch=1.01)
    loose = segment(V, F, max_stretch=1.01, max_charts=2)
    assert len(loose.charts) < len(tight.charts)
    assert max(c.stretch for c in loose.charts) > 1.01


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
    """Every shared mesh, resolution 2048, padding 4, atlas mode."""
    from uvtool.errors import InputError
    from uvtool.io import read_mesh
    from uvtool.jobs.unwrap import unwrap_file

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
    _same_charts_with_1_and_2_workers(*torus(40, 16, noise=0.02))


def _same_charts_with_1_and_2_workers(V, F):
    one = segment(V, F, workers=1)
    two = segment(V, F, workers=2)
    assert len(one.charts) == len(two.charts) > 1
    for a, b in zip(one.charts, two.charts):
        assert np.array_equal(a.faces, b.faces) and np.array_equal(a.UV, b.UV)


def _coarse_setup(monkeypatch):
    import uvtool.atlas.coarse as co
    import uvtool.atlas.pipeline as pl

    monkeypatch.setattr(pl, "COARSE_ABOVE", 2000)
    monkeypatch.setattr(co, "COARSE_FACES", 1500)
    return pl


def test_coarse_charts_start_the_fine_flattenings(monkeypatch):
    pl = _coarse_setup(monkeypatch)
    V, F = torus(120, 40, noise=0.002)
    calls = []
    orig = pl.interpolate_map
    monkeypatch.setattr(pl, "interpolate_map", lambda *a: calls.append(len(a[-1])) or orig(*a))
    at = build_atlas(V, F)
    assert calls and sum(calls) >= 0.5 * len(V)  # most fine vertices started from a coarse map
    _check_atlas(V, F, at)


def test_a_coarse_start_that_fails_is_replaced_by_a_fresh_one(monkeypatch):
    pl = _coarse_setup(monkeypatch)
    V, F = torus(120, 40, noise=0.002)
    orig_cc, orig_fc = pl._coarse_charts, pl.flatten_chart
    # every flattening started from a coarse map fails: each such chart is flattened afresh, not split
    monkeypatch.setattr(pl, "interpolate_map", lambda Vc, Fc, UVc, P: np.full((len(P), 2), 12345.0))
    monkeypatch.setattr(pl, "flatten_chart", lambda V, F, fl, b, init=None: (None, "flipped", np.inf)
                        if init is not None and np.all(init == 12345.0) else orig_fc(V, F, fl, b, init=init))
    bad = segment(V, F, workers=1)
    monkeypatch.setattr(pl, "flatten_chart", orig_fc)
    monkeypatch.setattr(pl, "_coarse_charts", lambda *a: [(f, None) for f, _ in orig_cc(*a)])
    fresh = segment(V, F, workers=1)
    assert len(bad.charts) == len(fresh.charts) > 1
    assert bad.stats == fresh.stats
    for a, b in zip(bad.charts, fresh.charts):
        assert np.array_equal(a.faces, b.faces) and np.array_equal(a.UV, b.UV)


def test_coarse_to_fine_is_identical_with_worker_processes(monkeypatch):
    pl = _coarse_setup(monkeypatch)
    monkeypatch.setattr(pl._Pool, "MIN_FACES", 0)
    monkeypatch.setattr(pl._Pool, "MIN_FACES_SHARED", 0)
    _same_charts_with_1_and_2_workers(*torus(120, 40, noise=0.002))


def test_a_mirrored_coarse_start_is_reflected_back(monkeypatch):
    pl = _coarse_setup(monkeypatch)
    V, F = torus(120, 40, noise=0.002)
    ref = segment(V, F, workers=1)
    orig = pl.interpolate_map

    def mirrored(*a):
        UV = orig(*a)
        UV[:, 0] = -UV[:, 0]
        return UV

    monkeypatch.setattr(pl, "interpolate_map", mirrored)
    got = segment(V, F, workers=1)
    assert len(got.charts) == len(ref.charts)
    for a, b in zip(got.charts, ref.charts):
        assert np.array_equal(a.faces, b.faces) and np.array_equal(a.UV, b.UV)


def _soup(m, seed=0):
    """m disconnected random triangles (the issue's reproducer, at unit size)."""
    rng = np.random.default_rng(seed)
    C = rng.uniform(0, 1, (m, 3))
    V = (C[:, None, :] + rng.normal(0, 0.005, (m, 3, 3))).reshape(-1, 3)
    return V, np.arange(3 * m).reshape(m, 3)


def test_single_triangle_pieces_in_bulk_equal_the_general_path():
    """The vectorized charts of one-triangle pieces: what disk_faces + flatten_chart give each."""
    from uvtool.atlas.charts import flatten_chart, local_mesh
    from uvtool.atlas.pipeline import single_triangle_charts

    V, F = _soup(40, seed=1)
    F = F.copy()
    F[::3] = F[::3][:, [2, 0, 1]]  # corners in every order
    F[1::3] = F[1::3][:, [1, 0, 2]]
    bulk = single_triangle_charts(V, F, np.arange(len(F)))
    assert len(bulk) == len(F)
    for f, c in enumerate(bulk):
        verts, Fl = local_mesh(F[f:f + 1])
        Fd = disk_faces(Fl, V[verts])
        UV, status, stretch = flatten_chart(V[verts], Fd, None)
        assert status == "ok" and stretch == c.stretch == 1.0
        assert c.faces.tolist() == [f] and np.array_equal(c.verts, verts) and np.array_equal(c.F, Fd)
        assert np.allclose(c.UV, UV, rtol=0, atol=1e-15)
        assert signed_doublearea_2d(c.UV, c.F)[0] > 0


def test_chart_list_views_and_order():
    from uvtool.atlas.pipeline import Chart, ChartList

    a = Chart(np.array([4, 7]), np.array([1, 2, 3, 5]), np.array([[0, 1, 2], [1, 3, 2]]), np.arange(8.0).reshape(4, 2),
              1.01)
    b = Chart(np.array([2]), np.array([0, 6, 9]), np.array([[0, 1, 2]]), np.ones((3, 2)), 1.0)
    cl = ChartList.concatenate([ChartList.of([a]), ChartList.of([b])])
    assert len(cl) == 2 and [int(c.faces[0]) for c in cl] == [2, 4]  # by first face
    got = cl[1]
    assert np.array_equal(got.faces, a.faces) and np.array_equal(got.F, a.F) and np.array_equal(got.UV, a.UV)
    assert got.stretch == 1.01 and cl[-1].stretch == 1.01
    with pytest.raises(IndexError):
        cl[2]
    assert len(ChartList.concatenate([])) == 0


def test_soup_atlas_one_chart_per_triangle_with_guarantees():
    """A soup of 1500 triangles: 1500 charts (no solver), the row packer, every guarantee."""
    V, F = _soup(1500)
    at = build_atlas(V, F, resolution=1024, padding=4)
    assert len(at.segmentation.charts) == len(F) and at.pack_info["strategy"] == "rows"
    assert sorted(at.pack_info) == ["atlas_height_used", "strategy", "texels_per_unit", "trials", "utilization"]
    assert at.rotations.shape == (len(F),) and at.translations.shape == (len(F), 2)
    m, _ = _check_atlas(V, F, at, 1024, 4)
    assert m["charts"] == len(F) and np.array_equal(at.chart, np.arange(len(F)))
    assert m["stretch_l2"] == pytest.approx(1.0)


def test_mixed_mesh_and_soup_and_small_parts():
    """A torus, a soup and strips of 2-6 triangles in one mesh: checked disks for the torus,
    one chart per soup triangle, the guarantees everywhere, the same as packing them alone."""
    Vt, Ft = torus(30, 12)
    Vs, Fs = _soup(1200, seed=2)
    parts = []
    rng = np.random.default_rng(4)
    for i in range(60):  # strips of k quads' halves, k in 1..3, lifted apart
        k = int(rng.integers(1, 4))
        x = np.arange(k + 1, dtype=float)
        P = np.concatenate([np.stack([x, np.zeros(k + 1), np.zeros(k + 1)], 1),
                            np.stack([x, np.ones(k + 1), 0.2 * x ** 2], 1)]) * 0.01 + [0, 0, 2 + i * 0.05]
        Q = [[j, j + 1, k + 2 + j] for j in range(k)] + [[j, k + 2 + j, k + 1 + j] for j in range(k)]
        parts.append((P, np.array(Q)))
    V = Vt
    F = Ft
    for P, Q in [(Vs, Fs)] + parts:
        F = np.concatenate([F, Q + len(V)])
        V = np.concatenate([V, P])
    at = build_atlas(V, F, resolution=2048, padding=4)
    m, px = _check_atlas(V, F, at)
    # (the torus's charts, and any cut for packing: `test_large_charts_cut_for_packing`)
    torus_charts = len(segment(Vt, Ft).charts) + at.segmentation.stats["splits"].get("box", 0)
    assert m["charts"] == torus_charts + len(Fs) + len(parts)
    assert px["utilization"] > 0.2


def _strips(n, seed=0):
    """n separate bent strips of 2 to 8 triangles (pieces whose glued pairs form a tree)."""
    rng = np.random.default_rng(seed)
    V, F = [], []
    for i in range(n):
        k = int(rng.integers(1, 5))
        x = np.arange(k + 1, dtype=float)
        bend = rng.uniform(-0.5, 0.5)
        P = np.concatenate([np.stack([x, np.zeros(k + 1), bend * x ** 2], 1),
                            np.stack([x, np.ones(k + 1), bend * x ** 2 + 0.1], 1)]) * 0.02 + [0, 0, i * 0.1]
        Q = np.array([[j, j + 1, k + 2 + j] for j in range(k)] + [[j, k + 2 + j, k + 1 + j] for j in range(k)])
        F.append(Q + sum(len(p) for p in V))
        V.append(P)
    return np.concatenate(V), np.concatenate(F)


def _check_unfolded(a, b, Vl, rtol, atol):
    """Chart `a` (a bulk flattening) is counter-clockwise, keeps the edge lengths of its
    positions `Vl`, and is congruent to chart `b` (the general path's) within rtol / atol."""
    assert np.all(signed_doublearea_2d(a.UV, a.F) > 0)
    for k in range(3):
        i, j = a.F[:, k], a.F[:, (k + 1) % 3]
        assert np.allclose(np.linalg.norm(a.UV[i] - a.UV[j], axis=1), np.linalg.norm(Vl[i] - Vl[j], axis=1),
                           rtol=1e-12)

    def dist(U):
        return np.linalg.norm(U[:, None] - U[None], axis=2)

    assert np.allclose(dist(a.UV), dist(b.UV), rtol=rtol, atol=atol)


def test_tree_pieces_unfold_in_bulk_like_the_general_path(monkeypatch):
    """Strips unfold exactly (edge lengths, counter-clockwise, stretch 1) into the charts the
    general path (ARAP) makes of them: the same faces, vertices and winding."""
    import uvtool.atlas.pipeline as pl

    V, F = _strips(40)
    bulk = segment(V, F)
    monkeypatch.setattr(pl, "TREE_MAX_FACES", 0)
    general = segment(V, F)
    assert len(bulk.charts) == len(general.charts) == 40
    for a, b in zip(bulk.charts, general.charts):
        assert np.array_equal(a.faces, b.faces) and np.array_equal(a.verts, b.verts) and np.array_equal(a.F, b.F)
        assert a.stretch == 1.0 and b.stretch < 1.001
        _check_unfolded(a, b, V[bulk.pieces.vertex[a.verts]], rtol=2e-3, atol=1e-6)  # congruent to ARAP's
    at = build_atlas(V, F, resolution=512, padding=2)
    _check_atlas(V, F, at, 512, 2)


def test_a_tree_piece_whose_unfolding_overlaps_goes_to_the_general_path():
    """An open fan turning 450 degrees around its apex overlaps itself when unfolded: it is
    flattened and split by the general path, and every chart passes the checks."""
    from uvtool.atlas.pipeline import unfolded_tree_charts

    k = 10
    t = np.radians(45.0) * np.arange(k + 1)
    V = np.r_[[[0.0, 0, 0]], np.stack([np.cos(t), np.sin(t), 0.05 * np.arange(k + 1)], 1)]
    F = np.array([[0, 1 + i, 2 + i] for i in range(k)])
    from uvtool.atlas.preprocess import manifold_pieces

    pc = manifold_pieces(V, F)
    charts, rejected = unfolded_tree_charts(V[pc.vertex], pc.F, pc.glued, pc.labels, np.arange(k))
    assert len(charts) == 0 and np.array_equal(np.sort(rejected), np.arange(k))
    seg = segment(V, F)
    assert len(seg.charts) >= 2
    seen = np.sort(np.concatenate([c.faces for c in seg.charts]))
    assert np.array_equal(seen, np.arange(k))
    for c in seg.charts:
        assert np.all(signed_doublearea_2d(c.UV, c.F) > 0)


@pytest.mark.parametrize("make, charts", [(lambda: closed_cylinder(32), 4), (lambda: box((1, 2, 0.5)), 6),
                                          (lambda: closed_cylinder(8), 4), (box_with_cylinder, 10)])
def test_hard_edges_are_seams_and_charts_are_cut_there(make, charts):
    """Caps as disks, the side as two strips of whole quads, a box as its 6 sides: every edge
    above the hard angle lies between two charts, every chart is exact (developable)."""
    V, F = make()
    at = build_atlas(V, F)
    assert at.chart.max() + 1 == charts
    P = at.segmentation.pieces
    hard = hard_pairs(V[P.vertex], P.F, P.glued)
    assert hard.any() and np.all(at.chart[P.glued[hard, 0]] != at.chart[P.glued[hard, 1]])
    assert np.all(at.segmentation.charts.stretch < 1 + 1e-6)
    # the strips keep their quads: both triangles of a side quad in one chart
    quads = quad_partners(V[P.vertex], P.F, P.glued, P.glued_edge)
    q = np.flatnonzero(quads >= 0)
    assert np.all(at.chart[q] == at.chart[quads[q]])
    rep = atlas_pixel_report(at.UV, at.FUV, at.chart, 2048, 4)
    assert rep["overlapping_pixels"] == 0


def test_bent_charts_are_split_for_shape():
    """A flat L of two 10 x 1 arms (area over hull area about 0.35) is cut until every chart
    is compact; a flat square stays one chart."""
    from conftest import grid

    from uvtool.atlas.pipeline import MIN_COMPACTNESS, compactness

    V, F = grid(11, 11)
    x, y = V[F].mean(axis=1)[:, 0], V[F].mean(axis=1)[:, 1]
    L = F[(x < 1) | (y < 1)]
    used = np.unique(L)
    remap = np.full(len(V), -1)
    remap[used] = np.arange(len(used))
    VL, FL = V[used], remap[L]
    seg = segment(VL, FL)
    assert len(seg.charts) >= 2 and seg.stats["splits"]["shape"] >= 1
    for c in seg.charts:
        assert compactness(c.UV, c.F) >= MIN_COMPACTNESS
    whole = segment(V, F)
    assert len(whole.charts) == 1 and compactness(whole.charts[0].UV, whole.charts[0].F) > 0.99


@pytest.mark.parametrize("make", [lambda: box((1, 2, 0.5)), lambda: closed_cylinder(8), box_with_cylinder])
def test_small_regions_at_hard_edges_flatten_in_bulk_like_the_general_path(make, monkeypatch):
    """The regions hard edges cut (a box's sides, a cylinder's caps) are unfolded in bulk
    (`region_charts`) into the charts the general path makes of them: the same faces,
    vertices and winding, edge lengths kept, congruent to the general path's maps."""
    import uvtool.atlas.pipeline as pl

    V, F = make()
    bulk = segment(V, F)
    monkeypatch.setattr(pl, "TREE_MAX_FACES", 0)
    general = segment(V, F)
    assert len(bulk.charts) == len(general.charts)
    for a, b in zip(bulk.charts, general.charts):
        assert np.array_equal(a.faces, b.faces) and np.array_equal(a.verts, b.verts) and np.array_equal(a.F, b.F)
        assert a.stretch <= b.stretch + 1e-9
        # planar: the same map as the projection, up to a rigid motion
        _check_unfolded(a, b, V[bulk.pieces.vertex[a.verts]], rtol=1e-6, atol=1e-9)
    at = build_atlas(V, F, resolution=512, padding=2)
    _check_atlas(V, F, at, 512, 2)


def _hexagons(k, rings=3):
    """k flat regular hexagons side by side, each a Delaunay-triangulated disk (one chart each,
    filling 3/4 of its least rectangle)."""
    from scipy.spatial import Delaunay

    Vs, Fs, n = [], [], 0
    for i in range(k):
        t = np.arange(6) * np.pi / 3 + 0.1 * i
        rim = np.c_[np.cos(t), np.sin(t)]
        pts = [np.zeros(2)] + [rim[j] * r / rings + (rim[(j + 1) % 6] - rim[j]) * r / rings * q / r
                               for r in range(1, rings + 1) for j in range(6) for q in range(r)]
        pts = np.array(pts)
        Fs.append(Delaunay(pts).simplices + n)
        Vs.append(np.c_[pts, np.zeros(len(pts))] + [3.0 * i, 0, 0])
        n += len(pts)
    return np.concatenate(Vs), np.concatenate(Fs).astype(np.int64)


def test_large_charts_cut_for_packing(monkeypatch):
    """Two hexagons leave a square atlas half empty; one of them cut in two packs much better.
    The cut halves keep the map of their chart (no new distortion), the guarantees hold, and
    without the cuts (`BOX_UTIL` 0) the two charts stay whole."""
    from uvtool.atlas import pipeline

    V, F = _hexagons(2)
    at = build_atlas(V, F)
    m, px = _check_atlas(V, F, at)
    monkeypatch.setattr(pipeline, "BOX_UTIL", 0.0)
    whole = build_atlas(V, F)
    m0, px0 = _check_atlas(V, F, whole)
    assert m0["charts"] == 2 and "box" not in whole.segmentation.stats["splits"]
    assert m["charts"] == 2 + at.segmentation.stats["splits"]["box"] > 2
    assert px["utilization"] > px0["utilization"] + 0.1
    assert m["stretch_l2"] == pytest.approx(1.0, abs=1e-9)  # flat charts, cut: still isometric
    # a single hexagon: nothing to gain, nothing cut
    monkeypatch.setattr(pipeline, "BOX_UTIL", 0.72)
    V1, F1 = _hexagons(1)
    one = build_atlas(V1, F1)
    assert len(one.segmentation.charts) == 1


def test_cut_chart_keeps_the_map_of_its_halves():
    """`cut_chart`: two disks whose faces partition the chart's, each vertex at its chart UV."""
    from uvtool.atlas import pipeline

    V, F = _hexagons(1, rings=4)
    seg = segment(V, F)
    assert len(seg.charts) == 1
    cut = pipeline.cut_chart(seg.charts, 0, seg.cutter)
    assert cut is not None and len(cut) == 2
    ch = seg.charts[0]
    assert np.array_equal(np.sort(np.concatenate([c.faces for c in cut])), np.sort(ch.faces))
    pos = {int(v): ch.UV[i] for i, v in enumerate(ch.verts)}
    for c in cut:
        assert pipeline.disk_faces(c.F) is not None
        np.testing.assert_array_equal(c.UV, np.array([pos[int(v)] for v in c.verts]))
    # a half over the stretch bound on its own: no cut (flat halves have stretch 1)
    seg.cutter.max_stretch = 0.99
    assert pipeline.cut_chart(seg.charts, 0, seg.cutter) is None
