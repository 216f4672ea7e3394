"""xatlas baseline in a child process: outputs aligned with the input, crash and timeout paths."""

import glob
import os
import tempfile

import numpy as np
import pytest

from uvtool.baselines import xatlas as xb  # noqa: E402
from uvtool.baselines.xatlas_worker import FAULT_ENV  # noqa: E402
from uvtool.errors import InputError, ProcessingError  # noqa: E402

pytest.importorskip("xatlas")


def grid(n=6):
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    V = np.column_stack([x.ravel(), y.ravel(), 0.1 * np.sin(x.ravel())])
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()
    F = np.concatenate([np.column_stack([a, a + n + 1, a + n + 2]), np.column_stack([a, a + n + 2, a + 1])])
    return V, F


def sphere():
    trimesh = pytest.importorskip("trimesh")
    m = trimesh.creation.icosphere(subdivisions=2)
    return np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)


def _temp_dirs():
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "uvtool-xatlas-*")))


@pytest.mark.parametrize("mesh", [grid, sphere])
def test_outputs_aligned_with_input(mesh):
    V, F = mesh()
    r = xb.run_xatlas(V, F, resolution=256, padding=2)
    UV, FUV, vm = r["UV"], r["FUV"], r["vmapping"]
    assert UV.dtype == np.float64 and UV.shape[1] == 2 and FUV.dtype == np.int64
    assert UV.min() >= 0 and UV.max() <= 1
    assert FUV.shape == F.shape and np.array_equal(vm[FUV], F)  # same faces, order and winding
    assert r["atlas_count"] == 1 and r["chart_count"] >= 1 and r["ignored_faces"] == 0
    assert 0 < r["utilization"] <= 1 and r["atlas_width"] > 0 and r["atlas_height"] > 0
    assert 0 < r["seconds"] <= r["wall_seconds"]
    # UVs are texel coordinates over the atlas size: they reach (nearly) its far edges
    assert UV.max(axis=0) @ [r["atlas_width"], 0] > r["atlas_width"] - 10
    assert len(vm) == len(UV) and len(r["atlas_index"]) == len(UV)


def test_deterministic():
    V, F = grid()
    a, b = xb.run_xatlas(V, F, resolution=128), xb.run_xatlas(V, F, resolution=128)
    assert np.array_equal(a["UV"], b["UV"]) and np.array_equal(a["FUV"], b["FUV"])


def test_ignored_degenerate_faces_are_kept_as_xatlas_leaves_them():
    V, F = grid(3)
    F = np.vstack([F, [[0, 1, 1]], [[0, 1, 2]]])  # a repeated index; a zero-area (colinear) face
    r = xb.run_xatlas(V, F, resolution=128)
    assert r["ignored_faces"] == 2 and r["notes"]
    assert np.array_equal(r["vmapping"][r["FUV"]], F)
    assert r["UV"].min() >= 0 and r["UV"].max() <= 1
    # not repaired: each ignored face is collapsed onto one UV point
    corners = r["UV"][r["FUV"][-2:]]
    assert np.allclose(corners, corners[:, :1])


def test_crash_is_reported(monkeypatch):
    V, F = grid(2)
    before = _temp_dirs()
    monkeypatch.setenv(FAULT_ENV, "segv")
    with pytest.raises(ProcessingError, match=r"xatlas crashed \(signal SIGSEGV\)") as e:
        xb.run_xatlas(V, F, path="m.obj")
    assert e.value.path == "m.obj" and e.value.exit_code == 1
    assert _temp_dirs() == before  # temporary folder removed


def test_timeout_is_reported(monkeypatch):
    V, F = grid(2)
    before = _temp_dirs()
    monkeypatch.setenv(FAULT_ENV, "hang")
    with pytest.raises(ProcessingError, match=r"xatlas timed out after 0.5 s"):
        xb.run_xatlas(V, F, timeout=0.5)
    assert _temp_dirs() == before


def test_worker_failure_is_reported(monkeypatch):
    V, F = grid(2)
    monkeypatch.setattr(xb, "worker_command", lambda *a: [xb.sys.executable, "-c", "raise SystemExit('boom')"])
    with pytest.raises(ProcessingError, match="xatlas failed: boom"):
        xb.run_xatlas(V, F)


def test_bad_input():
    V, F = grid(2)
    with pytest.raises(InputError):
        xb.run_xatlas(V, F + len(V))
    with pytest.raises(InputError):
        xb.run_xatlas(V[:, :2], F)


FAKE_TWO_PAGES = """
import io, sys, numpy as np
z = np.load(io.BytesIO(sys.stdin.buffer.read())); V, F = z["V"], z["F"]
uv = (V[:, :2] - V[:, :2].min(0)) / np.ptp(V[:, :2], axis=0)
page = (np.arange(len(V)) % 2).astype(np.int64)
out = io.BytesIO()
np.savez(out, vmapping=np.arange(len(V), dtype=np.uint32), indices=F.astype(np.uint32), uvs=uv.astype(np.float32),
         atlas_index=page, chart_index=np.zeros(len(V), dtype=np.int64), chart_count=1, atlas_count=2,
         width=64, height=64, texels_per_unit=1.0, utilization=np.array([0.5, 0.25]), seconds=0.01)
sys.stdout.buffer.write(out.getvalue())
"""


def test_several_atlas_pages_are_reported(monkeypatch):
    # xatlas only makes several pages with a fixed texel density; fake a worker that did
    V, F = grid(2)
    monkeypatch.setattr(xb, "worker_command", lambda *a: [xb.sys.executable, "-c", FAKE_TWO_PAGES])
    r = xb.run_xatlas(V, F)
    assert r["atlas_count"] == 2 and r["utilization_per_atlas"] == [0.5, 0.25] and r["utilization"] == 0.5
    assert "2 atlas pages" in r["notes"][0]
    assert set(r["atlas_index"].tolist()) == {0, 1}
    assert np.array_equal(r["vmapping"][r["FUV"]], F)


def test_missing_xatlas_is_a_clear_error(monkeypatch, tmp_path, capfd):
    import importlib.util

    from conftest import ROOT, run

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "xatlas" else real(name, *a))
    code, _, err = run(capfd, "unwrap", ROOT / "sample_meshes" / "torus.obj", "-o", tmp_path / "x.obj",
                       "-m", "xatlas")
    assert code == 1 and "xatlas baseline is not installed (pip install xatlas)" in err
    assert not (tmp_path / "x.obj").exists()
