"""Atlas metrics (`uvtool.metrics.atlas`): charts, seams, mirrored charts, flips, self-overlap, against xatlas's counts."""

import numpy as np
import pytest
from conftest import split_square

from uvtool.metrics.atlas import atlas_metrics, chart_labels
from uvtool.topology import boundary_edges


def test_split_square_charts_and_seam():
    V, F, UV, FUV = split_square()
    assert chart_labels(FUV).tolist() == [0, 0, 1, 1]
    M = atlas_metrics(V, F, UV, FUV)
    assert M["charts"] == 2
    assert M["seam_length"] == pytest.approx(1.0)  # the edge (1, 4), counted once
    assert M["seam_length_relative"] == pytest.approx(1 / np.sqrt(2))
    assert (M["mirrored_charts"], M["flipped"], M["flipped_file_winding"]) == (0, 0, 0)
    assert M["uv_in_unit_square"] and M["charts_with_self_overlap"] == 0
    assert M["stretch_l2"] == pytest.approx(1.0)  # distortion keys merged in


def test_single_chart_has_no_seam():
    V, F, _, _ = split_square()
    M = atlas_metrics(V, F, V[:, :2] / 2, F)
    assert M["charts"] == 1 and M["seam_length"] == 0.0


def test_mirrored_chart():
    V, F, UV, FUV = split_square()
    UV = UV.copy()
    UV[4:, 0] = 1 - UV[4:, 0]  # u -> 1 - u on chart 1
    M = atlas_metrics(V, F, UV, FUV)
    assert M["mirrored_charts"] == 1
    assert M["flipped"] == 0
    assert M["flipped_file_winding"] == 2


def test_single_flipped_face():
    V, F, UV, FUV = split_square()
    UV = UV.copy()
    UV[1] = [0.16, 0.24]  # UV 1 (only in face 0) just across the diagonal 0-2 of chart 0
    M = atlas_metrics(V, F, UV, FUV)
    assert M["flipped"] == 1 and M["mirrored_charts"] == 0
    assert M["flipped_file_winding"] == 1


def test_reversed_file_winding_with_consistent_uvs():
    V, F, UV, FUV = split_square()
    F, FUV = F.copy(), FUV.copy()
    F[1], FUV[1] = F[1, ::-1], FUV[1, ::-1]  # same triangle and UVs, other winding
    M = atlas_metrics(V, F, UV, FUV)
    assert M["mirrored_charts"] == 0 and M["flipped"] == 0
    assert M["flipped_file_winding"] == 1
    # reversing the whole chart turns the surface over: now its texture shows mirrored
    F[0], FUV[0] = F[0, ::-1], FUV[0, ::-1]
    M = atlas_metrics(V, F, UV, FUV)
    assert M["mirrored_charts"] == 1 and M["flipped"] == 0


def test_reversed_windings_in_one_chart():
    # a 3x3 grid, one chart; the file reverses the first face (the chart's root) and another
    n = 3
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    V = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()
    F = np.concatenate([np.column_stack([a, a + n + 1, a + n + 2]), np.column_stack([a, a + n + 2, a + 1])])
    UV = V[:, :2] / n
    assert atlas_metrics(V, F, UV, F)["flipped_file_winding"] == 0
    F[[0, 7]] = F[[0, 7], ::-1]
    M = atlas_metrics(V, F, UV, F)
    assert (M["charts"], M["mirrored_charts"], M["flipped"], M["flipped_file_winding"]) == (1, 0, 0, 2)
    # mirror the UVs: the chart is mirrored, no face flipped
    M = atlas_metrics(V, F, UV * [-1, 1] + [1, 0], F)
    assert (M["mirrored_charts"], M["flipped"], M["flipped_file_winding"]) == (1, 0, 16)


def test_chart_labels_ordered_by_lowest_face():
    _, _, _, FUV = split_square()
    assert chart_labels(FUV[[2, 0, 3, 1]]).tolist() == [0, 1, 0, 1]


def test_self_overlapping_chart():
    # a strip of four triangles folded so that its last triangle crosses its first
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], dtype=float)
    F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    UV = V[:, :2].copy() / 2
    UV[[2, 5]] = [[-0.1, 0.25], [-0.1, 0.45]]  # fold the right square back across the left one
    M = atlas_metrics(V, F, UV, F)
    assert M["charts"] == 1 and M["charts_with_self_overlap"] == 1


def test_xatlas_atlas_against_xatlas_counts():
    pytest.importorskip("xatlas")
    trimesh = pytest.importorskip("trimesh")
    from uvtool.baselines.xatlas import run_xatlas
    from uvtool.topology import edge_face_counts

    m = trimesh.creation.icosphere(subdivisions=2)
    V, F = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    r = run_xatlas(V, F)
    M = atlas_metrics(V, F, r["UV"], r["FUV"])
    assert M["charts"] == r["chart_count"]
    assert M["uv_in_unit_square"] and M["flipped"] == 0
    # second computation: the UV boundary, measured in 3D, runs along each seam twice
    # (closed mesh: no mesh boundary)
    assert edge_face_counts(F)[0].max() == 2
    fuv_to_v = np.zeros(len(r["UV"]), dtype=np.int64)
    fuv_to_v[r["FUV"].ravel()] = F.ravel()
    B = fuv_to_v[boundary_edges(r["FUV"])]
    assert np.linalg.norm(V[B[:, 0]] - V[B[:, 1]], axis=1).sum() == pytest.approx(2 * M["seam_length"])


def test_invariant_under_renumbering():
    # permuting faces and UV indices changes no count (chart ids are renumbered, not changed)
    V, F, UV, FUV = split_square()
    UV = UV.copy()
    UV[1] = [0.16, 0.24]
    rng = np.random.default_rng(0)
    pf, pt = rng.permutation(len(F)), rng.permutation(len(UV))
    inv = np.argsort(pt)
    a = atlas_metrics(V, F, UV, FUV)
    b = atlas_metrics(V, F[pf], UV[pt], inv[FUV[pf]])
    keys = ["charts", "mirrored_charts", "flipped", "flipped_file_winding", "seam_length", "charts_with_self_overlap"]
    assert [a[k] for k in keys] == [pytest.approx(b[k]) for k in keys]
    assert len(np.unique(chart_labels(inv[FUV[pf]]))) == 2


def test_atlas_metrics_deterministic_and_json_ready():
    import json

    V, F, UV, FUV = split_square()
    a, b = atlas_metrics(V, F, UV, FUV), atlas_metrics(V, F, UV, FUV)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
