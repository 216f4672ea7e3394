"""Whole atlases (`uvtool.atlas.pipeline`): segmentation into checked disks, guarantees on every shared mesh, coarse-to-fine, workers."""

import numpy as np
import pytest
from conftest import icosphere, shared_meshes

from uvtool.atlas.charts import disk_faces
from uvtool.atlas.pipeline import build_atlas, segment
from uvtool.geometry.measures import doublearea, signed_doublearea_2d
from uvtool.metrics.atlas import atlas_metrics
from uvtool.raster.coverage import atlas_pixel_report
from uvtool.synthetic import cylinder_patch, moebius, torus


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
