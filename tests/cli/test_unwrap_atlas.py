"""`uvtool unwrap` of atlases: guarantees, determinism, GLB, fixed texel density, xatlas method."""

import json

import numpy as np
import pytest
from conftest import run, shared_mesh

from uvtool.io import read_mesh


def test_closed_mesh_gets_a_checked_atlas(capfd, tmp_path, torus_obj):
    out, rep, ids = tmp_path / "o.obj", tmp_path / "r.json", tmp_path / "charts.txt"
    code, _, err = run(capfd, "unwrap", torus_obj, "-o", out, "--report", rep, "--chart-ids", ids)
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert r["mode"] == "atlas" and r["charts"] >= 2
    assert r["guarantees"] == {"flipped": 0, "mirrored_charts": 0, "overlapping_pixels": 0,
                               "charts_with_self_overlap": 0, "uv_in_unit_square": True}
    for stage in ("read", "repair", "segment", "pack", "metrics", "write"):
        assert stage in r["timings"]
    chart = np.loadtxt(ids, dtype=np.int64)
    got = read_mesh(out, with_uv=True)
    assert len(chart) == len(got.F) and len(np.unique(chart)) == r["charts"]
    # faces of one chart never share a vt with another chart's faces (seams live in vt)
    owner = {}
    for f, c in zip(got.FUV, chart):
        for t in f:
            assert owner.setdefault(int(t), int(c)) == c
    # texel density is uniform: UV area / 3D area is the same for every chart
    from uvtool.geometry.measures import doublearea, signed_doublearea_2d

    a3, auv = doublearea(got.V, got.F), signed_doublearea_2d(got.UV, got.FUV)
    ratios = np.array([auv[chart == c].sum() / a3[chart == c].sum() for c in np.unique(chart)])
    stretches = r["metrics"]["stretch_l2"]
    assert stretches < 1.05
    assert ratios.max() / ratios.min() < 1.12  # equal up to each chart's own distortion


def test_outputs_are_byte_identical_across_runs(capfd, tmp_path, torus_obj):
    outs = []
    for k in range(2):
        d = tmp_path / f"run{k}"
        d.mkdir()
        for ext in (".obj", ".ply", ".glb"):
            code, _, err = run(capfd, "unwrap", torus_obj, "-o", d / f"o{ext}", "--report", d / f"r{ext}.json")
            assert code == 0, err
        outs.append(d)
    for ext in (".obj", ".ply", ".glb"):
        assert (outs[0] / f"o{ext}").read_bytes() == (outs[1] / f"o{ext}").read_bytes(), ext
        r0, r1 = (json.loads((o / f"r{ext}.json").read_text()) for o in outs)
        for r in (r0, r1):
            r.pop("timings"), r.pop("output")
        assert r0 == r1


def test_glb_has_the_atlas_and_a_texture(capfd, tmp_path, torus_obj):
    import trimesh

    code, _, err = run(capfd, "unwrap", torus_obj, "-o", tmp_path / "o.glb", "--report", tmp_path / "r.json")
    assert code == 0, err
    m = trimesh.load(tmp_path / "o.glb", force="mesh")
    src = read_mesh(torus_obj)
    assert len(m.faces) == len(src.F)
    assert m.visual.uv.min() >= -1e-6 and m.visual.uv.max() <= 1 + 1e-6
    assert m.visual.material.baseColorTexture is not None
    # the atlas texture is sampled clamped (charts may touch the border; padding is between charts)
    data = (tmp_path / "o.glb").read_bytes()
    n = int.from_bytes(data[12:16], "little")
    gltf = json.loads(data[20:20 + n])
    assert gltf["samplers"][0]["wrapS"] == gltf["samplers"][0]["wrapT"] == 33071


def test_disk_goes_atlas_on_request_and_max_charts_trades(capfd, tmp_path):
    path = shared_mesh("disk/hemisphere.obj")
    counts = {}
    for opts in ([], ["--atlas", "--max-stretch", "1.01"], ["--atlas", "--max-stretch", "1.01", "--max-charts", "1"]):
        rep = tmp_path / "r.json"
        code, _, err = run(capfd, "unwrap", path, "-o", tmp_path / "o.obj", "--report", rep, *opts)
        assert code == 0, err
        r = json.loads(rep.read_text())
        counts[" ".join(opts)] = (r["mode"], r["charts"], r["metrics"]["stretch_l2"])
    assert counts[""][:2] == ("disk", 1)
    tight = counts["--atlas --max-stretch 1.01"]
    capped = counts["--atlas --max-stretch 1.01 --max-charts 1"]
    assert tight[0] == "atlas" and tight[1] > capped[1] >= 1
    assert tight[2] <= 1.01 < capped[2]


def test_texels_per_unit_fixes_the_density_and_fails_when_too_big(capfd, tmp_path, torus_obj):
    rep = tmp_path / "r.json"
    code, _, err = run(capfd, "unwrap", torus_obj, "-o", tmp_path / "o.obj", "--report", rep,
                       "--texels-per-unit", "100", "--resolution", "1024")
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert r["uv"]["texels_per_unit"] == pytest.approx(100, rel=1e-9)
    code, _, err = run(capfd, "unwrap", torus_obj, "-o", tmp_path / "big.obj", "--texels-per-unit", "1e6")
    assert code == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "big.obj").exists()


def test_xatlas_method_writes_the_same_kind_of_output(capfd, tmp_path, torus_obj):
    pytest.importorskip("xatlas")
    rep = tmp_path / "r.json"
    code, _, err = run(capfd, "unwrap", torus_obj, "-o", tmp_path / "x.obj", "--method", "xatlas", "--report", rep)
    assert code == 0, err
    r = json.loads(rep.read_text())
    assert r["mode"] == "xatlas" and r["charts"] >= 1
    got = read_mesh(tmp_path / "x.obj", with_uv=True)
    assert np.array_equal(got.V, read_mesh(torus_obj).V)
    assert got.UV.min() >= 0 and got.UV.max() <= 1


def test_a_broken_guarantee_is_refused_and_nothing_written(capfd, tmp_path, torus_obj, monkeypatch):
    """The checks run on the result before writing: a packer that stacks two charts is caught."""
    import uvtool.atlas.pack as pack

    real = pack.pack_chart_arrays

    def stacked(charts, **kw):
        UV, info = real(charts, **kw)
        if kw.get("estimate"):  # (a coarse estimate for the cuts for packing: no layout)
            return UV, info
        a, b = slice(*charts.voff[0:2]), slice(*charts.voff[1:3])
        UV[b] = (UV[b] - UV[b].mean(axis=0) + UV[a].mean(axis=0)).clip(0, 1)  # chart 1 on top of chart 0
        return UV, info

    monkeypatch.setattr(pack, "pack_chart_arrays", stacked)
    out = tmp_path / "o.obj"
    code, _, err = run(capfd, "unwrap", torus_obj, "-o", out, "--report", tmp_path / "r.json")
    assert code == 1
    assert "internal check failed" in err and "overlapping_pixels" in err and "Traceback" not in err
    assert not out.exists() and not (tmp_path / "r.json").exists()
