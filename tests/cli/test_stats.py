"""`uvtool stats`."""

import json

import pytest
from conftest import PLANAR, assert_uvtool_error, run


def test_stats_errors(capfd, tmp_path):
    # a mesh without texture coordinates
    code, out, err = run(capfd, "stats", PLANAR)
    assert code == 2
    assert_uvtool_error(err, "planar-disk.obj", "no texture coordinates")
    assert out == ""
    code, out, err = run(capfd, "stats", tmp_path / "nope.obj")
    assert code == 2
    assert_uvtool_error(err, "nope.obj", "not found")


def test_stats_of_an_atlas_matches_its_report(capfd, tmp_path, torus_obj):
    rep = tmp_path / "r.json"
    code, _, err = run(capfd, "unwrap", torus_obj, "-o", tmp_path / "o.obj", "--report", rep)
    assert code == 0, err
    code, out, err = run(capfd, "stats", tmp_path / "o.obj")
    assert code == 0, err
    s, r = json.loads(out)["metrics"], json.loads(rep.read_text())["metrics"]
    for key in ("charts", "flipped", "mirrored_charts", "overlapping_pixels", "stretch_l2", "seam_length"):
        assert s[key] == pytest.approx(r[key], rel=1e-9), key
