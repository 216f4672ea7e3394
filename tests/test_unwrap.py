"""The unwrap job end to end through `uvtool.unwrap` (file in, files out)."""

import numpy as np

from uvtool import synthetic
from uvtool.io import read_mesh, write_obj
from uvtool.unwrap import stats_file, unwrap_file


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
