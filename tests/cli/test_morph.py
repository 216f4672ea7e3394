"""`uvtool morph`."""

import json
import os

import numpy as np
import pytest
from conftest import bar_poses, run, shape_rms

from uvtool.io import read_mesh, write_obj
from uvtool.synthetic import bar, bend_bar

V, F, S = bar(40, 4)  # length 1, 658 vertices, 1312 faces


@pytest.fixture
def bar_keys(tmp_path):
    A, B = bar_poses(bend_bar, np.radians(120))
    UV = np.c_[S, (V[:, 1] + V[:, 2]) * 5 + 0.5]
    pa, pb = tmp_path / "a.obj", tmp_path / "b.obj"
    write_obj(pa, A, F, UV=UV, FUV=F)
    write_obj(pb, B, F)
    return pa, pb, UV


def test_cli_writes_frames_with_the_first_keys_faces_and_uvs(capfd, tmp_path, bar_keys):
    pa, pb, UV = bar_keys
    out, rep = tmp_path / "frames", tmp_path / "r.json"
    code, _, err = run(capfd, "morph", pa, pb, "-o", out, "--t", "0,0.5,1.5", "--report", rep)
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert [f["t"] for f in r["frames"]] == [0.0, 0.5, 1.5]
    names = sorted(os.listdir(out))
    assert names == ["frame_0000.obj", "frame_0001.obj", "frame_0002.obj"]
    m = read_mesh(out / names[1], with_uv=True)
    assert np.array_equal(m.F, F) and np.allclose(m.UV, UV) and np.array_equal(m.FUV, F)
    assert shape_rms(m.V, bend_bar(V, S, np.radians(60))) < 0.01
    first = read_mesh(out / names[0])
    assert np.allclose(first.V, read_mesh(pa).V, atol=1e-9)
    # deterministic
    out2 = tmp_path / "again"
    assert run(capfd, "morph", pa, pb, "-o", out2, "--t", "0,0.5,1.5")[0] == 0
    assert all((out / n).read_bytes() == (out2 / n).read_bytes() for n in names)


def test_cli_frames_ply_and_methods(capfd, tmp_path, bar_keys):
    pa, pb, _ = bar_keys
    for method in ("linear", "shells"):
        out = tmp_path / method
        code, stdout, err = run(capfd, "morph", pa, pb, "-o", out, "--frames", "3", "-m", method, "--format",
                                "ply", "--json", "--prefix", "bar")
        assert code == 0, err
        assert sorted(os.listdir(out)) == ["bar_0000.ply", "bar_0001.ply", "bar_0002.ply"]
        assert json.loads(stdout)["method"] == method


@pytest.mark.parametrize("case,message", [
    ("vertices", "vertices"), ("faces", "face list differs"), ("t", "out of range"),
    ("weights", "sum to 1"), ("one", "at least two keys"), ("both", "only one of"),
])
def test_cli_bad_input_one_line_exit_2_nothing_written(capfd, tmp_path, bar_keys, case, message):
    pa, pb, _ = bar_keys
    other = tmp_path / "other.obj"
    if case == "vertices":
        Vc, Fc, _ = bar(20, 4)
        write_obj(other, Vc, Fc)
    elif case == "faces":
        write_obj(other, V, F[:, [1, 2, 0]][::-1].copy())
    else:
        other = pb
    args = {"t": ["--t", "0.5,2.5"], "weights": ["--weights", "0.3,0.3"], "both": ["--frames", "3", "--t", "0.5"]}
    keys = [pa] if case == "one" else [pa, other]
    out = tmp_path / "frames"
    code, _, err = run(capfd, "morph", *keys, "-o", out, *args.get(case, []))
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
