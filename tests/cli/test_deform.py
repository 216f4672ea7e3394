"""`uvtool deform`."""

import json
import os

import numpy as np
import pytest
from conftest import handles_spec, json_file, run

from uvtool.deform.methods import Arap
from uvtool.io import read_mesh, write_obj
from uvtool.jobs.deform import read_handles
from uvtool.synthetic import bar

V, F, S = bar(30, 4)  # along x, length 1


def test_cli_steps_report_and_outputs(capfd, tmp_path):
    mesh = tmp_path / "bar.obj"
    write_obj(mesh, V, F, UV=V[:, :2], FUV=F)
    out, rep = tmp_path / "d.obj", tmp_path / "r.json"
    code, _, err = run(capfd, "deform", mesh, "-o", out, "--handles", handles_spec(tmp_path), "-m", "bilaplacian",
                       "--steps", "3", "--report", rep)
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert [os.path.basename(p) for p in r["output"]] == ["d_0001.obj", "d_0002.obj", "d_0003.obj"]
    assert r["handle_residual"] < 1e-8 and [f["fraction"] for f in r["frames"]] == pytest.approx([1 / 3, 2 / 3, 1])
    m = read_mesh(tmp_path / "d_0003.obj", with_uv=True)
    assert np.array_equal(m.F, F) and np.allclose(m.UV, V[:, :2])


@pytest.mark.parametrize("case,message", [
    ("missing", "file not found"), ("range", "out of range"), ("sel", "vertex statuses"),
])
def test_cli_bad_handles_exit_2_nothing_written(capfd, tmp_path, case, message):
    mesh = tmp_path / "bar.obj"
    write_obj(mesh, V, F)
    if case == "missing":
        spec = tmp_path / "none.json"
    elif case == "range":
        spec = json_file(tmp_path, {"handles": [{"select": {"ids": [len(V)]}, "transform": {"translate": [1, 0, 0]}}]})
    else:
        (tmp_path / "s.def").write_text("\n".join(" ".join(map(str, r)) for r in np.eye(4)))
        spec = tmp_path / "s.sel"
        spec.write_text("0\n2\n")
    out = tmp_path / "d.obj"
    code, _, err = run(capfd, "deform", mesh, "-o", out, "--handles", spec)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_cli_smoothness(capfd, tmp_path):
    mesh = tmp_path / "bar.obj"
    write_obj(mesh, V, F)
    spec = handles_spec(tmp_path, angle=120)
    h = read_handles(spec, V)
    outs = {}
    for a in ("0", "0.01"):
        out = tmp_path / f"d{a}.obj"
        code, _, err = run(capfd, "deform", mesh, "-o", out, "--handles", spec, "--smoothness", a,
                           "--iterations", "20")
        assert code == 0, err
        outs[a] = read_mesh(out).V
    X, _ = Arap(V, F, h.constrained(), handles=h, iterations=20, smoothness=0).solve(h.targets(V))
    assert np.abs(outs["0"] - X).max() < 1e-9 and np.abs(outs["0.01"] - X).max() > 1e-4
    code, _, err = run(capfd, "deform", mesh, "-o", tmp_path / "bad.obj", "--handles", spec, "--smoothness", "-1")
    assert code == 2 and not (tmp_path / "bad.obj").exists()
