"""The default install (permissive solvers only) gives the same results as the `cholmod`
extra: whole commands with ``UVTOOL_SPD_BACKEND=permissive`` against the automatic choice."""

import numpy as np
import pytest

from conftest import SAMPLES, run
from uvtool.io import read_mesh
from uvtool.solvers import backends


@pytest.fixture
def uvtool(monkeypatch, capfd):
    def call(env_backend, *args):
        monkeypatch.setenv(backends.ENV, env_backend)
        code, _, err = run(capfd, "-q", *args)
        assert code == 0, err
    return call


@pytest.mark.parametrize("method", ["lscm", "harmonic"])
def test_unwrap_same_map(tmp_path, uvtool, method):
    if not backends.CvxoptCholmod.available():
        pytest.skip("the cholmod extra is not installed: nothing to compare with")
    for b in ("auto", "permissive"):
        uvtool(b, "unwrap", SAMPLES / "bumpy-disk.obj", "-o", tmp_path / f"{b}.obj", "-m", method)
    a = read_mesh(tmp_path / "auto.obj", with_uv=True)
    p = read_mesh(tmp_path / "permissive.obj", with_uv=True)
    assert np.array_equal(a.V, p.V) and np.array_equal(a.F, p.F)
    assert np.abs(a.UV - p.UV).max() < 1e-6


def test_morph_and_deform_same_shapes(tmp_path, uvtool):
    if not backends.Cholespy.available() and not backends.CvxoptCholmod.available():
        pytest.skip("the cholmod extra is not installed: nothing to compare with")
    for b in ("auto", "permissive"):
        uvtool(b, "morph", SAMPLES / "bar-straight.obj", SAMPLES / "bar-twisted.obj", "-o", tmp_path / b,
               "--frames", "3")
        uvtool(b, "deform", SAMPLES / "bar-straight.obj", "-o", tmp_path / f"{b}-d.obj", "--handles",
               SAMPLES / "bar-twist.json", "-m", "arap")
    for name in ("frame_0001.obj", "frame_0002.obj"):
        a, p = read_mesh(tmp_path / "auto" / name), read_mesh(tmp_path / "permissive" / name)
        assert np.abs(a.V - p.V).max() < 1e-6
    a, p = read_mesh(tmp_path / "auto-d.obj"), read_mesh(tmp_path / "permissive-d.obj")
    assert np.abs(a.V - p.V).max() < 1e-5 * np.ptp(a.V, axis=0).max()
