"""`uvtool geometry-image` and `--decode` (issue 19)."""

import json

import numpy as np
import pytest
from conftest import PLANAR, assert_nothing_written, assert_uvtool_error, icosphere, run, shared_mesh

from uvtool.io import read_mesh, write_obj
from uvtool.io.image import read_image, write_image


@pytest.fixture
def sphere_obj(tmp_path):
    V, F = icosphere(3)
    p = tmp_path / "sphere.obj"
    write_obj(p, V, F)
    return p


def test_encode_decode_round_trip(capfd, caplog, tmp_path, sphere_obj):
    out = tmp_path / "out"
    out.mkdir()
    gim, nrm, rep = out / "g.exr", out / "n.exr", out / "r.json"
    code, _, err = run(capfd, "geometry-image", sphere_obj, "-o", gim, "--size", "65", "--normals", nrm,
                       "--report", rep, "--samples", "5000", "-v")
    assert code == 0, err
    assert "RMS" in caplog.text and "Hausdorff" in caplog.text  # distances logged (stderr) at -v
    r = json.loads(rep.read_text())
    assert r["command"] == "geometry-image" and r["size"] == 65
    assert r["distance"]["rms"] < r["distance"]["hausdorff"] < 0.05
    img = read_image(gim)
    assert img.dtype == np.float32 and img.shape == (65, 65, 3)
    assert np.allclose(np.linalg.norm(read_image(nrm), axis=2), 1, atol=1e-5)
    mesh = out / "m.obj"
    code, _, err = run(capfd, "geometry-image", "--decode", gim, "-o", mesh, "--reference", sphere_obj,
                       "--no-weld", "--json", "--samples", "5000")
    assert code == 0, err
    d = read_mesh(mesh, with_uv=True)
    assert len(d.V) == 65 ** 2 and len(d.F) == 2 * 64 ** 2 and d.UV is not None
    code, out_json, err = run(capfd, "geometry-image", "--decode", gim, "-o", mesh, "--reference", sphere_obj,
                              "--json", "--samples", "5000")
    assert code == 0, err
    dec = json.loads(out_json)
    assert dec["decoded"]["welded"] > 0 and dec["decoded"]["open_edges"] == 0
    assert dec["distance"]["rms"] == pytest.approx(r["distance"]["rms"], rel=1e-6)  # same as the encode run's
    # the rebuilt mesh renders with its grid UVs
    code, _, err = run(capfd, "checker-render", mesh, "-o", out / "c.png", "--size", "64")
    assert code == 0, err


def test_a_mesh_with_a_boundary_is_refused_and_nothing_written(capfd, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    code, _, err = run(capfd, "geometry-image", PLANAR, "-o", out / "g.exr", "--normals", out / "n.exr",
                       "--report", out / "r.json")
    assert code == 2
    assert_uvtool_error(err, "boundary edges", "closed surface")
    assert_nothing_written(out)


def test_several_components_are_refused(capfd, tmp_path):
    V, F = icosphere(1)
    p = tmp_path / "two.obj"
    write_obj(p, np.vstack([V, V + 3]), np.vstack([F, F + len(V)]))
    code, _, err = run(capfd, "geometry-image", p, "-o", tmp_path / "g.exr")
    assert code == 2
    assert_uvtool_error(err, "2 connected components")
    assert not (tmp_path / "g.exr").exists()


@pytest.mark.parametrize("size", ["2", "5000", "x"])
def test_bad_size(capfd, tmp_path, sphere_obj, size):
    code, _, err = run(capfd, "geometry-image", sphere_obj, "-o", tmp_path / "g.exr", "--size", size)
    assert code == 2
    assert_uvtool_error(err, "--size")


def test_bad_combinations_and_formats(capfd, tmp_path, sphere_obj):
    code, _, err = run(capfd, "geometry-image", sphere_obj, "-o", tmp_path / "g.png")
    assert code == 2
    assert_uvtool_error(err, "float image format")
    code, _, err = run(capfd, "geometry-image", sphere_obj, "-o", tmp_path / "g.exr", "--reference", sphere_obj)
    assert code == 2
    assert_uvtool_error(err, "--reference")
    code, _, err = run(capfd, "geometry-image", "--decode", tmp_path / "g.exr", "-o", tmp_path / "m.obj",
                       "--size", "9")
    assert code == 2
    assert_uvtool_error(err, "--size")
    png = tmp_path / "g8.png"
    write_image(png, np.zeros((9, 9, 3)))
    code, _, err = run(capfd, "geometry-image", "--decode", png, "-o", tmp_path / "m.obj")
    assert code == 2
    assert_uvtool_error(err, "8-bit")
    code, _, err = run(capfd, "geometry-image", "--decode", tmp_path / "missing.exr", "-o", tmp_path / "m.obj")
    assert code == 2
    assert not (tmp_path / "m.obj").exists()


def test_a_failed_decode_writes_nothing(capfd, tmp_path, sphere_obj):
    out = tmp_path / "out"
    out.mkdir()
    bad = tmp_path / "nan.exr"
    img = np.zeros((9, 9, 3), dtype=np.float32)
    img[4, 4] = np.nan
    write_image(bad, img)
    code, _, err = run(capfd, "geometry-image", "--decode", bad, "-o", out / "m.obj", "--report", out / "r.json")
    assert code == 2
    assert_uvtool_error(err, "not finite")
    assert_nothing_written(out)


def test_shared_genus_zero_scan(capfd, tmp_path):
    src = shared_mesh("closed/spot-low.obj")
    rep = tmp_path / "r.json"
    code, _, err = run(capfd, "geometry-image", src, "-o", tmp_path / "g.exr", "--size", "65", "--report", rep,
                       "--samples", "5000", "--augment", "2")
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert r["cut"]["genus_generators"] == 0 and r["decoded"]["open_edges"] == 0
    assert r["distance"]["rms_relative"] < 0.005
