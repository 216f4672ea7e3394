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


def test_texels_per_unit_misfit_is_stated_in_the_files_units(tmp_path):
    """A density too high for the atlas fails at once (no footprint of millions of texels is
    built), in the file's units, with the longest chart's length and the density that fits its
    side; nothing is written."""
    import pytest

    from uvtool.errors import ProcessingError

    V, F = synthetic.closed_cylinder(32, radius=10.0, height=20.0)
    L = 16 * 2 * 10 * np.sin(np.pi / 32)  # the side's two strips: 16 quads of the 32-gon each
    src, out = tmp_path / "cyl.obj", tmp_path / "out.obj"
    write_obj(src, V, F)
    for tpu in (1e7, 100.0):
        with pytest.raises(ProcessingError) as err:
            unwrap_file(src, out, texels_per_unit=tpu)
        msg = err.value.message
        assert f"at {tpu:g} texels per unit" in msg and f"would be {L * tpu:.0f} texels long" in msg, msg
        fit = float(msg.split("at most about ")[1].split(" ")[0])
        assert fit == pytest.approx(2048 / L, rel=0.01)  # the strip's length fills the side
        assert not out.exists()
    ok = unwrap_file(src, out, texels_per_unit=0.5 * fit)
    assert ok["uv"]["texels_per_unit"] == pytest.approx(0.5 * fit)
