"""The unwrap job end to end (`uvtool.jobs.unwrap`): repairs, coordinate ranges."""

import numpy as np

from uvtool import synthetic
from uvtool.io import read_mesh, write_obj
from uvtool.jobs.stats import stats_file
from uvtool.jobs.unwrap import unwrap_file


def test_repairs_keep_vertex_list_and_output_agrees_with_report(tmp_path):
    V, F = synthetic.bumpy_disk(rings=5)
    V = np.vstack([V, [[9.0, 9.0, 9.0]]])  # unreferenced
    F = np.vstack([F, F[3, ::-1], [[0, 0, 1]]])  # a reversed duplicate, a repeated-index face
    src = tmp_path / "in.obj"
    write_obj(src, V, F)
    for ext in (".obj", ".ply"):
        out = tmp_path / ("out" + ext)
        rep = unwrap_file(src, out, method="lscm")
        back = read_mesh(out, with_uv=True)
        assert np.array_equal(back.V, V)  # every vertex, in order, even the unused one
        assert len(back.F) == len(F) - 1  # only the duplicate is left out
        assert np.all((back.UV >= 0) & (back.UV <= 1))
        if ext == ".obj":
            st = stats_file(out)["metrics"]
            assert st["flipped"] == rep["metrics"]["flipped"] == 0
            assert st["degenerate_3d"] == 1  # the repeated-index face, kept with valid UVs
            assert np.isclose(st["stretch_l2"], rep["metrics"]["stretch_l2"])


def test_extreme_coordinate_ranges_give_the_same_map(tmp_path, recwarn):
    V, F = synthetic.bumpy_disk(rings=6)
    results = []
    for s in (1.0, 1e300, 1e-300):
        src = tmp_path / f"s{s:g}.obj"
        write_obj(src, V * s + 3 * s, F)
        rep = unwrap_file(src, tmp_path / f"o{s:g}.obj", method="lscm")
        results.append(rep["metrics"]["stretch_l2"])
        assert rep["metrics"]["flipped"] == 0
    assert np.allclose(results, results[0], rtol=1e-9)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_fixed_boundary_method_on_an_atlas_flattens_charts_with_the_atlas_method(tmp_path):
    """A tube is no disk: its atlas charts pinned to circles (harmonic) would miss the stretch
    bound down to tiny charts; the job flattens them with the atlas's method and says so."""
    from uvtool.atlas import CHART_METHOD, MAX_STRETCH

    V, F = synthetic.tube(40, 10)
    src = tmp_path / "tube.obj"
    write_obj(src, V, F)
    own = unwrap_file(src, tmp_path / "own.obj", method=CHART_METHOD)
    rep = unwrap_file(src, tmp_path / "h.obj", method="harmonic", options={"boundary": "square"})
    assert rep["mode"] == "atlas" and rep["method"] == CHART_METHOD
    assert any("not harmonic" in n for n in rep["notes"])
    assert rep["charts"] == own["charts"] <= 4
    assert rep["metrics"]["stretch_l2"] <= MAX_STRETCH
