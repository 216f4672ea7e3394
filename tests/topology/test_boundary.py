"""Boundary edges and loops (`uvtool.topology.boundary`, `edges`)."""

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.topology import boundary_loops, euler_characteristic


def test_disk_has_one_ccw_boundary_loop():
    V, F = synthetic.planar_disk(rings=5)
    loops = boundary_loops(F)
    assert len(loops) == 1 and len(loops[0]) == 30
    P = V[loops[0], :2]
    signed = 0.5 * np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])
    assert signed > 0  # surface on the left: counter-clockwise
    assert euler_characteristic(F) == 1


def _boundary_edges_loop(F):
    """Slow reference: half-edges whose undirected edge is used by exactly one face."""
    uses = {}
    for f in F.tolist():
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            uses.setdefault((min(a, b), max(a, b)), []).append((a, b))
    return sorted(h[0] for h in uses.values() if len(h) == 1)


@pytest.mark.parametrize("seed", range(6))
def test_boundary_edges_match_a_loop_on_messy_meshes(seed):
    """Random faces over few vertices: repeated, non-manifold and inconsistently oriented edges."""
    from uvtool.topology import boundary_edges

    rng = np.random.default_rng(seed)
    n = 12
    F = np.array([rng.choice(n, 3, replace=False) for _ in range(40)])
    F = np.concatenate([F, F[:5, ::-1], F[5:8]])  # flipped copies and exact duplicates
    B = boundary_edges(F)
    assert B.tolist() == [list(h) for h in _boundary_edges_loop(F)]
    V, Fd = synthetic.bumpy_disk(rings=6)
    assert boundary_edges(Fd).tolist() == [list(h) for h in _boundary_edges_loop(Fd)]


def test_long_boundaries_searched_like_the_walk(monkeypatch):
    """The compiled depth-first search gives the pointer walk's loops (order, starts, direction)."""
    from uvtool.topology import boundary as bmod

    V, F = synthetic.bumpy_disk(rings=12)
    rng = np.random.default_rng(5)
    used = np.zeros(len(V), dtype=bool)
    used[boundary_loops(F)[0]] = True
    holes = []  # stars of interior vertices far apart: separate holes, no pinch points
    for v in rng.permutation(len(V)):
        star = np.flatnonzero((F == v).any(axis=1))
        ring2 = np.unique(F[np.isin(F, np.unique(F[star])).any(axis=1)])
        if not used[ring2].any():
            used[ring2] = True
            holes.append(star)
    assert len(holes) > 8
    for Fm in (F, np.delete(F, np.concatenate(holes), axis=0), np.delete(F, np.concatenate(holes[:3]), axis=0)):
        monkeypatch.setattr(bmod, "LONG_BOUNDARY", 10 ** 9)
        walked = bmod.boundary_loops(Fm)
        monkeypatch.setattr(bmod, "LONG_BOUNDARY", 0)
        monkeypatch.setattr(bmod, "SEARCH_MAX_LOOPS", 10 ** 9)
        searched = bmod.boundary_loops(Fm)
        assert [w.tolist() for w in walked] == [s.tolist() for s in searched]
    with pytest.raises(ValueError):  # a chain 0 -> 1 -> 2, not a loop
        bmod.ordered_by_search(np.array([0, 1]), np.array([1, 2]))
