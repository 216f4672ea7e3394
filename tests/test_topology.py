import numpy as np
import pytest

from uvtool import synthetic
from uvtool.errors import TopologyError
from uvtool.topology import edge_face_counts, boundary_loops, check_disk, connected_components, describe, euler_characteristic, orient_faces


def test_disk_has_one_ccw_boundary_loop():
    V, F = synthetic.planar_disk(rings=5)
    loops = boundary_loops(F)
    assert len(loops) == 1 and len(loops[0]) == 30
    P = V[loops[0], :2]
    signed = 0.5 * np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])
    assert signed > 0  # surface on the left: counter-clockwise
    assert euler_characteristic(F) == 1


def test_components_and_describe():
    V, F = synthetic.planar_disk(rings=3)
    F2 = np.vstack([F, F + len(V)])
    count, labels = connected_components(F2)
    assert count == 2 and labels[0] == 0 and labels[-1] == 1
    d = describe(F2)
    assert d["components"] == 2 and d["euler_characteristic"] == 2


def test_orientation_repair_recovers_random_flips():
    V, F = synthetic.bumpy_disk(rings=8)
    rng = np.random.default_rng(1)
    flip = rng.random(len(F)) < 0.4
    flip[0] = False
    Fb = F.copy()
    Fb[flip] = Fb[flip][:, [0, 2, 1]]
    Fo, flipped, ok = orient_faces(Fb)
    assert ok and np.array_equal(flipped, flip) and np.array_equal(Fo, F)


def test_moebius_strip_is_not_orientable():
    n = 12
    top, bot = np.arange(n), np.arange(n) + n
    F = []
    for i in range(n - 1):
        F += [[top[i], bot[i], top[i + 1]], [top[i + 1], bot[i], bot[i + 1]]]
    F += [[top[-1], bot[-1], bot[0]], [bot[0], bot[-1], top[0]]]  # glue with a half twist
    _, _, ok = orient_faces(np.array(F))
    assert not ok


def test_check_disk_messages():
    V, F = synthetic.planar_disk(rings=4)
    with pytest.raises(TopologyError, match="2 connected components"):
        check_disk(np.vstack([F, F + len(V)]))
    # a third face on an interior edge makes it non-manifold
    counts, E = edge_face_counts(F)
    a, b = E[np.argmax(counts == 2)]
    with pytest.raises(TopologyError, match="not edge-manifold: 1 edges"):
        check_disk(np.vstack([F, [[a, b, len(V)]]]))
    Fo, info = check_disk(F)
    assert info["boundary_loops"] == 1 and info["genus"] == 0 and len(info["reoriented_faces"]) == 0


def test_check_disk_rejects_closed_and_annulus():
    V, F = synthetic.cylinder_patch(10, 5, angle=2 * np.pi)
    # merge the seam of the full cylinder: columns 0 and 9 coincide -> annulus
    F = np.where(F >= 9 * 5, F - 9 * 5, F)
    with pytest.raises(TopologyError, match="2 boundary loops"):
        check_disk(F)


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



@pytest.mark.parametrize("seed", range(3))
def test_unique_inverse_matches_numpy(seed):
    from uvtool.sorting import unique_inverse

    rng = np.random.default_rng(seed)
    key = np.concatenate([rng.integers(0, 50, 300), np.arange(100, 0, -1), [7, 7, 7]])
    u, inv = unique_inverse(key)
    ru, rinv = np.unique(key, return_inverse=True)
    assert np.array_equal(u, ru) and np.array_equal(inv, rinv.ravel()) and np.array_equal(u[inv], key)
    assert [len(a) for a in unique_inverse(np.zeros(0, dtype=np.int64))] == [0, 0]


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
        bmod._ordered_by_search(np.array([0, 1]), np.array([1, 2]))
