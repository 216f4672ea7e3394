"""Seam-aware bisection (`uvtool.atlas.segment`)."""

import numpy as np
from conftest import grid

from uvtool.atlas.preprocess import manifold_pieces
from uvtool.atlas.segment import bisect, dual_graph, feature_regions, hard_pairs, quad_partners
from uvtool.synthetic import closed_cylinder
from uvtool.topology import connected_components


def test_bisect_gives_two_connected_halves():
    V, F = grid(20, 10)
    P = manifold_pieces(V, F)
    W = dual_graph(V[P.vertex], P.F, P.glued)
    a, b = bisect(W, np.arange(len(F)))
    assert len(a) + len(b) == len(F) and len(np.intersect1d(a, b)) == 0
    for half in (a, b):
        assert connected_components(F[half])[0] == 1
    assert 0.3 < len(a) / len(F) < 0.7


def _pieces(V, F):
    P = manifold_pieces(V, F)
    Vp = V[P.vertex]
    return P, Vp, dual_graph(Vp, P.F, P.glued)


def test_hard_edges_of_a_closed_cylinder_cut_caps_and_side():
    V, F = closed_cylinder(32)
    P, Vp, W = _pieces(V, F)
    hard = hard_pairs(Vp, P.F, P.glued)
    # the 64 rim edges (90 degrees) and none of the side's 11.25 degrees
    assert hard.sum() == 64
    assert hard_pairs(Vp, P.F, P.glued, hard_angle=10.0).sum() == 64 + 32
    assert hard_pairs(Vp, P.F, P.glued, hard_angle=180.0).sum() == 0
    regions = feature_regions(W, P.glued, hard, [np.arange(len(F))])[0]
    assert sorted(len(r) for r in regions) == [32, 32, 64]
    side = next(r for r in regions if len(r) == 64)
    assert np.array_equal(side, np.arange(64))  # the side quads come first in closed_cylinder


def test_groups_are_hard():
    V, F = grid(6, 6)
    P, Vp, W = _pieces(V, F)
    groups = (V[F].mean(axis=1)[:, 0] > 2.5).astype(int)
    hard = hard_pairs(Vp, P.F, P.glued, groups=groups)
    assert hard.any() and np.all(hard == (groups[P.glued[:, 0]] != groups[P.glued[:, 1]]))
    regions = feature_regions(W, P.glued, hard, [np.arange(len(F))])[0]
    assert sorted(map(len, regions)) == sorted(np.bincount(groups).tolist())


def test_a_crease_that_fades_out_still_lies_between_two_regions():
    """A sheet folded along x = 5 for y < 4 only: the fold's edges have no closed loop, so the
    soft regions are one; the region is cut until no hard pair is inside a region."""
    V, F = grid(11, 9)
    x, y = V[:, 0], V[:, 1]
    V = V.copy()
    V[:, 2] = 2.5 * np.abs(x - 5) * np.clip((4 - y) / 4, 0, 1)
    P, Vp, W = _pieces(V, F)
    hard = hard_pairs(Vp, P.F, P.glued, hard_angle=30.0)
    assert hard.any()
    regions = feature_regions(W, P.glued, hard, [np.arange(len(F))])[0]
    assert len(regions) >= 2
    label = np.empty(len(F), dtype=int)
    for k, r in enumerate(regions):
        label[r] = k
        assert connected_components(F[r])[0] == 1
    assert np.all(label[P.glued[hard, 0]] != label[P.glued[hard, 1]])
    assert np.array_equal(np.sort(np.concatenate(regions)), np.arange(len(F)))


def test_bisect_keeps_planar_quads_whole():
    """A band of 32 planar quads (a cylinder's side): Voronoi halves cut a quad's diagonal;
    with the quad partners each quad goes whole to one half, and the halves stay connected."""
    V, F = closed_cylinder(32)
    P, Vp, W = _pieces(V, F)
    partner = quad_partners(Vp, P.F, P.glued, P.glued_edge)
    assert np.array_equal(partner[:64], np.arange(64) ^ 1)  # side faces 2q, 2q + 1 form quad q
    assert np.all(partner[64:] == -1)  # the caps' equal spokes are no diagonals
    side = np.arange(64)
    plain = bisect(W, side)
    whole = bisect(W, side, partner=partner)
    def split(halves):
        return sum(np.isin(halves[0], q).sum() == 1 for q in side.reshape(-1, 2))

    assert split(plain) > 0  # (else this band does not test the snapping)
    assert split(whole) == 0
    for half in whole:
        assert connected_components(F[half])[0] == 1


def _tube_obj(path, n=16, rows=4, split=(), flat=False):
    """An open tube of n facets (22.5 degrees apart at 16: under the hard angle) as an OBJ with
    normals: radial (smooth) or per face (flat); the vertical edges at the facet indices in
    `split` get a normal on each side (their faces' own), as an exporter writes a hard edge."""
    t = 2 * np.pi * np.arange(n) / n
    z = np.linspace(0, 2, rows + 1)
    V = np.array([[np.cos(a), np.sin(a), h] for h in z for a in t])
    lines = [f"v {x:.17g} {y:.17g} {w:.17g}" for x, y, w in V]
    vn = [(np.cos(a), np.sin(a), 0.0) for a in t]  # radial, one per column
    for k in range(n):  # then each facet's own normal
        a = t[k] + np.pi / n
        vn.append((np.cos(a), np.sin(a), 0.0))
    lines += [f"vn {x:.17g} {y:.17g} {w:.17g}" for x, y, w in vn]
    faces = []
    for r in range(rows):
        for k in range(n):
            a, b = r * n + k, r * n + (k + 1) % n
            c, d = b + n, a + n
            # a corner's normal: the facet's own where flat or at a split column, else radial
            nk = [n + k if flat or k in split else k, n + k if flat or (k + 1) % n in split else (k + 1) % n]
            na, nb = nk
            for tri in ((a, na), (b, nb), (c, nb)), ((a, na), (c, nb), (d, na)):
                faces.append("f " + " ".join(f"{v + 1}//{m + 1}" for v, m in tri))
    path.write_text("\n".join(lines + faces) + "\n")
    return n, rows


def _charts_across(chart_ids, n, rows, k):
    """Whether the faces on the two sides of vertical edge k are in different charts."""
    left = [(r * n + (k - 1) % n) * 2 for r in range(rows)]
    right = [(r * n + k) * 2 + 1 for r in range(rows)]
    return all(chart_ids[a] != chart_ids[b] for a, b in zip(left, right))


def test_split_normals_on_smooth_shading_are_seams_flat_shading_is_not(tmp_path, capfd):
    from conftest import run

    n, rows = _tube_obj(tmp_path / "s.obj", split=(0, 8))
    code, _, err = run(capfd, "unwrap", tmp_path / "s.obj", "-o", tmp_path / "o.obj",
                       "--chart-ids", tmp_path / "c.txt")
    assert code == 0, err
    ids = np.loadtxt(tmp_path / "c.txt", dtype=int)
    assert _charts_across(ids, n, rows, 0) and _charts_across(ids, n, rows, 8)
    assert len(np.unique(ids)) == 2  # the two halves between the marked edges
    # flat shading: every edge splits its normals; the band is not cut into facets
    _tube_obj(tmp_path / "f.obj", flat=True)
    code, _, err = run(capfd, "unwrap", tmp_path / "f.obj", "-o", tmp_path / "o2.obj",
                       "--chart-ids", tmp_path / "c2.txt")
    assert code == 0, err
    assert len(np.unique(np.loadtxt(tmp_path / "c2.txt", dtype=int))) <= 2


def test_steep_edges_of_a_dense_terrain_are_noise_the_creases_of_a_dense_box_are_not():
    from uvtool.atlas.segment import noise_creases, pair_cosines

    def hard_and_noise(V, F):
        p = manifold_pieces(V, F)
        Vp = V[p.vertex]
        hard = hard_pairs(Vp, p.F, p.glued, 60.0, cos=pair_cosines(Vp, p.F, p.glued))
        piece = p.labels[p.glued[:, 0]]
        dense = np.bincount(p.labels) > 25_000
        return hard, noise_creases(Vp, p.glued_edge, hard, piece, dense)

    # a 28,322-face terrain with five one-vertex spikes: steep edges, a tiny share of the length
    V, F = grid(120, 120)
    for k in (1000, 3000, 5000, 7000, 9000):
        V[k, 2] = 3.0
    hard, noise = hard_and_noise(V, F)
    assert hard.sum() > 0 and np.array_equal(noise, hard)
    # a box of 6 x 2 x 70^2 = 58,800 faces: its 12 crease lines are about 1% of the edge length
    n = 70
    t = np.linspace(-1, 1, n + 1)
    Vs, Fs = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = np.meshgrid(t, t, indexing="ij")
            P = np.zeros((n + 1, n + 1, 3))
            P[..., axis] = sign
            P[..., (axis + 1) % 3], P[..., (axis + 2) % 3] = u, v
            i = np.arange((n + 1) ** 2).reshape(n + 1, n + 1) + sum(len(x) for x in Vs)
            q = np.stack([i[:-1, :-1], i[1:, :-1], i[1:, 1:], i[:-1, 1:]], -1).reshape(-1, 4)
            tri = np.r_[q[:, [0, 1, 2]], q[:, [0, 2, 3]]]
            Fs.append(tri if sign > 0 else tri[:, ::-1])
            Vs.append(P.reshape(-1, 3))
    from uvtool.atlas.preprocess import weld_coincident

    V = np.concatenate(Vs)
    w = weld_coincident(V)
    hard, noise = hard_and_noise(V, w[np.concatenate(Fs)])
    assert hard.sum() >= 12 * n and not noise.any()


def test_small_face_sets_bisect_as_the_sparse_path(monkeypatch):
    """`bisect` on adjacency lists (sets of at most SMALL_GRAPH faces) against scipy's
    Dijkstra and components on the sparse submatrix: the same halves, seeds given or not,
    quads kept whole or not, on grids (ties of equal paths everywhere), a cylinder and two
    pieces that are not connected."""
    from uvtool.atlas import segment

    rng = np.random.default_rng(5)
    cases = []
    for V, F in (grid(9, 7), closed_cylinder(12), grid(4, 3)):
        P, Vp, W = _pieces(V, F)
        cases.append((W, quad_partners(Vp, P.F, P.glued, P.glued_edge), len(F)))
    V1, F1 = grid(5, 4)
    V2, F2 = grid(3, 3)
    V, F = np.r_[V1, V2 + [5.0, 0, 0]], np.r_[F1, F2 + len(V1)]
    P, Vp, W = _pieces(V, F)
    cases.append((W, None, len(F)))
    for W, partner, m in cases:
        for trial in range(12):
            faces = np.arange(m) if trial == 0 else np.sort(rng.choice(m, int(rng.integers(2, m + 1)), replace=False))
            seeds = None if trial % 3 else rng.choice(len(faces), 2, replace=False)
            for part in (None, partner):
                monkeypatch.setattr(segment, "SMALL_GRAPH", 10 ** 6)
                a = bisect(W, faces, seeds, part)
                monkeypatch.setattr(segment, "SMALL_GRAPH", 0)
                b = bisect(W, faces, seeds, part)
                assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
