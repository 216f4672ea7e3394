"""Flip-free maps on real and random disks."""

import numpy as np
import pytest
from conftest import shared_meshes
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from uvtool import synthetic
from uvtool.io import read_mesh
from uvtool.metrics.distortion import distortion_metrics
from uvtool.param.mean_value import mean_value
from uvtool.param.slim import slim
from uvtool.param.tutte import tutte
from uvtool.topology import boundary_loops
from uvtool.topology.repair import clean_mesh

FIXED = {"tutte": tutte, "mean-value": mean_value}


_cache = {}


def one_loop_disk(path):
    """(V, F) of a shared disk mesh, read and cleaned; skip unless it has exactly one boundary loop."""
    if path not in _cache:
        m = read_mesh(path)
        c = clean_mesh(m.V, m.F)
        try:
            n = len(boundary_loops(c.F))
        except ValueError:  # pinched boundary
            n = -1
        _cache[path] = (c.V, c.F, n)
    V, F, n = _cache[path]
    if n != 1:
        pytest.skip(f"{path.name} has {n} boundary loops (not a disk with one loop)")
    return V, F


DISKS = [pytest.param(p, id=p.name) for p in shared_meshes("disk")]


@pytest.mark.parametrize("boundary", ["circle", "square"])
@pytest.mark.parametrize("method", sorted(FIXED))
@pytest.mark.parametrize("path", DISKS)
def test_fixed_boundary_maps_do_not_flip(path, method, boundary):
    """Tutte and mean value on every one-loop disk of ../shared/meshes/disk: 0 flipped faces."""
    V, F = one_loop_disk(path)
    UV = FIXED[method](V, F, boundary=boundary)
    assert np.all(np.isfinite(UV))
    assert distortion_metrics(V, F, UV)["flipped"] == 0


@pytest.mark.parametrize("boundary", ["circle", "square"])
@pytest.mark.parametrize("method", sorted(FIXED))
@pytest.mark.parametrize("path", DISKS)
def test_fixed_boundary_maps_are_injective(path, method, boundary):
    """Stronger than no flips: no face collapses either (degenerate_uv == 0)."""
    V, F = one_loop_disk(path)
    UV = FIXED[method](V, F, boundary=boundary)
    assert distortion_metrics(V, F, UV)["degenerate_uv"] == 0


@pytest.mark.parametrize("path", DISKS)
def test_slim_on_real_disks(path):
    """SLIM, 10 iterations, on every one-loop disk: 0 flips, energy strictly decreasing at every
    accepted step (none may be left when the LSCM start is already all but isometric)."""
    from uvtool.param.slim import LSCM_START

    V, F = one_loop_disk(path)
    info = {}
    UV = slim(V, F, iterations=10, info=info)
    m = distortion_metrics(V, F, UV)
    assert m["flipped"] == 0
    assert m["degenerate_uv"] == 0
    assert m["boundary_self_intersections"] == 0
    energy = np.asarray(info["energy"])
    assert info["iterations"] <= 10 and len(energy) == info["iterations"] + 1
    assert info["iterations"] >= 1 or energy[0] <= 4 * LSCM_START
    assert np.all(np.isfinite(energy))
    assert np.all(np.diff(energy) < 0)
    assert energy[-1] >= 4 - 1e-9  # the symmetric Dirichlet energy is >= 4 (isometry)


disks = st.builds(
    dict,
    rings=st.integers(4, 14),
    bumps=st.integers(1, 8),
    height=st.floats(0.0, 1.0, allow_nan=False),
    seed=st.integers(0, 2 ** 31 - 1),
    jitter=st.floats(0.0, 0.45, allow_nan=False),
)


def _bumpy(params):
    V, F = synthetic.bumpy_disk(**params)
    # the generator drops Delaunay slivers; should that ever open a hole, the mesh is not a one-loop disk
    assume(len(boundary_loops(F)) == 1)
    return V, F


@settings(max_examples=25, deadline=None)
@given(params=disks, boundary=st.sampled_from(["circle", "square"]))
def test_fixed_boundary_maps_do_not_flip_on_random_bumpy_disks(params, boundary):
    """Property (25 random examples): tutte and mean value flip no face of a random bumpy disk.

    rings 4..14, bumps 1..8, height 0..1, any seed, jitter 0..0.45; circle or square boundary.
    With the strictly convex circle no face may collapse either.
    """
    V, F = _bumpy(params)
    for name, func in FIXED.items():
        m = distortion_metrics(V, F, func(V, F, boundary=boundary))
        assert m["flipped"] == 0, name
        if boundary == "circle":
            assert m["degenerate_uv"] == 0, name


@settings(max_examples=25, deadline=None)
@given(params=disks)
def test_slim_on_random_bumpy_disks(params):
    """Property (25 random examples): SLIM flips no face and its final energy is <= the initial one."""
    V, F = _bumpy(params)
    info = {}
    UV = slim(V, F, info=info)
    assert distortion_metrics(V, F, UV)["flipped"] == 0
    energy = info["energy"]
    assert np.isfinite(energy[0])
    assert energy[-1] <= energy[0]
    assert all(b <= a for a, b in zip(energy, energy[1:]))
