"""Lightmap atlases (`uvtool.atlas.lightmap`, `uvtool unwrap --lightmap`): charts on the texel
grid, every triangle still counter-clockwise, the padding kept at the lightmap's resolution."""

import json

import numpy as np
import pytest

from conftest import SAMPLES, run, shared_mesh
from uvtool.atlas.lightmap import snap_to_texels
from uvtool.geometry.measures import signed_doublearea_2d
from uvtool.io import read_mesh
from uvtool.metrics.atlas import atlas_measures, chart_labels


def _charts_on_grid(UV, FUV, R, half):
    """Per chart: every vertex on a grid point, or (translated only) the box corner on one
    (zero-area faces the job put back on a chart's vertex are not charts of their own)."""
    lab = chart_labels(FUV)
    on, corner = [], []
    for c in range(lab.max() + 1):
        if not (signed_doublearea_2d(UV, FUV[lab == c]) > 0).any():
            continue
        T = UV[np.unique(FUV[lab == c])] * R - half
        on.append(np.allclose(T, np.round(T), atol=1e-9))
        lo = T.min(axis=0)
        corner.append(np.allclose(lo, np.round(lo), atol=1e-9))
    return np.array(on), np.array(corner)


@pytest.mark.parametrize("snap, half", [("corners", 0.0), ("centres", 0.5)])
def test_snap_moves_charts_at_most_a_texel_and_keeps_them_valid(snap, half):
    rng = np.random.default_rng(3)
    # four charts of two triangles each, placed off the grid, one with a sub-texel sliver
    R = 64
    quads = []
    for k, (x, y, w, h) in enumerate([(3.3, 4.7, 10.2, 6.6), (20.6, 3.1, 7.4, 12.9), (40.2, 40.4, 9.9, 9.7),
                                      (5.5, 30.5, 12.0, 0.2)]):
        quads.append(np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]]) / R)
    UV = np.concatenate(quads) + rng.uniform(-1e-4, 1e-4, (16, 2))
    FUV = np.concatenate([np.array([[0, 1, 2], [0, 2, 3]]) + 4 * k for k in range(4)])
    out, info = snap_to_texels(UV, FUV, chart_labels(FUV), R, snap)
    on, corner = _charts_on_grid(out, FUV, R, half)
    assert info["charts"] == 4 and info["vertices_snapped"] == on.sum() and corner.all()
    assert on[:3].all() and not on[3]  # the 0.2-texel-high quad would collapse: moved whole only
    assert np.abs(out - UV).max() * R <= 1.0 + 1e-9
    assert (signed_doublearea_2d(out, FUV) > 0).all()
    assert ((out >= 0) & (out <= 1)).all()


def test_lightmap_unwrap_keeps_padding_at_the_lightmap_resolution(capfd, tmp_path):
    src = shared_mesh("assets/city-builder-building-small-a.glb")
    out, rep = tmp_path / "lm.obj", tmp_path / "r.json"
    code, _, err = run(capfd, "unwrap", src, "-o", out, "--lightmap", "--resolution", "128", "--padding", "2",
                       "--report", rep)
    assert code == 0, err
    r = json.loads(rep.read_text())
    lm = r["method_info"]["lightmap"]
    assert lm["padding"] == 2 and lm["packing_padding"] == 4 and lm["resolution"] == 128
    m = read_mesh(out, with_uv=True)
    on, corner = _charts_on_grid(m.UV, m.FUV, 128, 0.0)
    assert corner.all() and on.sum() == lm["vertices_snapped"] and on.mean() > 0.5
    # an independent pass of the checks at the stated padding and resolution
    metrics, pixel, _ = atlas_measures(m.V, m.F, m.UV, m.FUV, 128, 2)
    assert pixel["overlapping_pixels"] == 0 and metrics["flipped"] == 0 and metrics["mirrored_charts"] == 0
    assert metrics["charts_with_self_overlap"] == 0
    # at a much larger padding than packed for, charts are too close: the check is not vacuous
    assert atlas_measures(m.V, m.F, m.UV, m.FUV, 128, 8)[1]["overlapping_pixels"] > 0


def test_lightmap_refuses_xatlas(capfd, tmp_path):
    code, _, err = run(capfd, "unwrap", SAMPLES / "torus.obj", "-o", tmp_path / "o.obj", "--lightmap", "-m", "xatlas")
    assert code == 2 and "--lightmap" in err and not (tmp_path / "o.obj").exists()
