"""The default install (permissive solvers only) gives the same results as the `cholmod`
extra: whole commands in a child process with ``UVTOOL_SPD_BACKEND=permissive``."""

import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import SAMPLES
from uvtool.io import read_mesh
from uvtool.solvers import backends


def uvtool(env_backend, *args):
    env = dict(os.environ, UVTOOL_SPD_BACKEND=env_backend)
    r = subprocess.run([sys.executable, "-m", "uvtool", "-q", *map(str, args)], env=env, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("method", ["lscm", "harmonic", "slim"])
def test_unwrap_same_map(tmp_path, method):
    if not backends.CvxoptCholmod.available():
        pytest.skip("the cholmod extra is not installed: nothing to compare with")
    for b in ("auto", "permissive"):
        uvtool(b, "unwrap", SAMPLES / "bumpy-disk.obj", "-o", tmp_path / f"{b}.obj", "-m", method)
    a = read_mesh(tmp_path / "auto.obj", with_uv=True)
    p = read_mesh(tmp_path / "permissive.obj", with_uv=True)
    assert np.array_equal(a.V, p.V) and np.array_equal(a.F, p.F)
    assert np.abs(a.UV - p.UV).max() < 1e-6


def test_morph_and_deform_same_shapes(tmp_path):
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
