"""The packer's compiled loops (uvtool.atlas.pack._packc) against its numpy loops.

The numpy grid placement and footprint runs are tested against brute force in test_pack.py;
here the compiled ones must give the same placements, runs and atlases, and refuse malformed
input with a ValueError instead of reading outside their buffers.
"""

import shutil
import sysconfig

import numpy as np
import pytest

from conftest import shared_mesh
from uvtool.atlas.pack import compiled, footprint, grid, pack_charts
from uvtool.atlas.pack.footprint import Charts

native = compiled.LOOPS.native
needs_native = pytest.mark.skipif(native is None, reason="the compiled packer loops were not built")


def test_compiled_loops_are_built_where_a_compiler_is():
    """A silent build failure would leave every atlas several times slower: where the C
    compiler Python was built with is on the PATH, `_packc` must have been built."""
    cc = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(cc) is None:
        pytest.skip(f"no C compiler ({cc}) on this machine: the numpy loops are used")
    from uvtool.param import arap
    from uvtool.raster import fill

    assert native is not None and fill.LOOPS.native is not None and arap.LOOPS.native is not None


def _star(rng, n, scale, aspect):
    t = np.sort(rng.random(n)) * 2 * np.pi
    r = np.exp(0.35 * rng.normal(size=n))
    P = np.r_[[[0.0, 0.0]], np.stack([r * np.cos(t), aspect * r * np.sin(t)], 1)] * scale
    F = np.array([[0, 1 + i, 1 + (i + 1) % n] for i in range(n)])
    return P + rng.normal(size=2) * 3, F


def _charts(seed, n):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        if i % 5 == 0:  # single triangles, counter-clockwise
            P = rng.random((3, 2)) * np.exp(rng.normal(0, 0.5))
            F = np.array([[0, 1, 2]])
            if (P[1, 0] - P[0, 0]) * (P[2, 1] - P[0, 1]) < (P[1, 1] - P[0, 1]) * (P[2, 0] - P[0, 0]):
                F = F[:, ::-1].copy()
            out.append((P, F))
        else:
            out.append(_star(rng, int(rng.integers(3, 30)), np.exp(rng.normal(0, 0.6)), rng.uniform(0.2, 1)))
    return out


def _both(monkeypatch, fn):
    monkeypatch.setattr(compiled.LOOPS, "enabled", True)
    a = fn()
    monkeypatch.setattr(compiled.LOOPS, "enabled", False)
    b = fn()
    monkeypatch.setattr(compiled.LOOPS, "enabled", True)
    return a, b


@needs_native
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("kw", [1.0, 0.5, 0.0])
@pytest.mark.parametrize("g", [1, 2])
def test_grid_place_equals_the_numpy_search(monkeypatch, seed, kw, g):
    """Chart for chart the same orientation, offsets and height as the numpy best-first
    search (holes, overhangs, all turns, cells of 1 and 2 pixels, every key weight), and
    the same result when a chart finds no room."""
    ch = Charts(_charts(seed, 40))
    R = 160
    for s in (9.0, 13.0, 30.0):  # fits, nearly full, does not fit
        fps = [ch.footprints(s, 2, 0, None, g)]
        order = np.argsort(-ch.area, kind="stable")
        (h1, p1), (h2, p2) = _both(monkeypatch, lambda: grid.place(order, fps, R, g, kw))
        assert h1 == h2, s
        assert np.array_equal(p1, p2), s


@needs_native
def test_a_reset_grid_places_as_a_new_one():
    """`Atlas.reset` between the placements of one search: each placement (other orders,
    scales, key weights; some charts finding no room) equals the one on a new grid."""
    ch = Charts(_charts(5, 40))
    R, scratch = 160, {}
    rng = np.random.default_rng(0)
    for s in (9.0, 30.0, 13.0, 9.0):
        fps = [ch.footprints(s, 2, 0, None, 1)]
        for kw in (1.0, 0.0):
            order = rng.permutation(ch.n)
            h1, p1 = grid.place(order, fps, R, 1, kw, None, scratch)
            h2, p2 = grid.place(order, fps, R, 1, kw)
            assert h1 == h2 and np.array_equal(p1, p2), (s, kw)
    assert list(scratch) == [R]


@needs_native
def test_compiled_placements_are_disjoint_and_inside():
    """The compiled search's placements, rasterized independently of it: no cell taken twice,
    none outside the square, and the reported height covers them all."""
    ch = Charts(_charts(7, 60))
    R, g = 128, 1
    fps = [ch.footprints(5.0, 1, 0, None, g)]
    dims, runs = fps[0]
    order = np.argsort(-ch.area, kind="stable")
    height, place = grid.place(order, fps, R, g)
    assert height <= R
    occ = np.zeros((R, R), int)
    for c in range(ch.n):
        x, y, k, _ = (int(v) for v in place[c])
        ru, w, h = grid.turned_runs(k, int(dims[c, 0]), int(dims[c, 1]), *runs[c])
        assert x + w <= R and y + h <= height
        for i, j0, j1 in ru:
            occ[x + i, y + j0:y + j1 + 1] += 1
    assert occ.max() == 1
    assert occ.sum() == sum(int((r[0][:, 2] - r[0][:, 1] + 1).sum()) for r in runs.values())


@needs_native
@pytest.mark.parametrize("seed", range(3))
def test_footprint_runs_equal_the_numpy_runs(seed):
    """Dilated blocks and their runs equal footprint._dilate and footprint._runs, for every
    dilation radius, empty blocks and blocks of one cell included."""
    rng = np.random.default_rng(seed)
    blocks, base, H, W, off = [], [], [], [], 0
    for _ in range(60):
        h, w = int(rng.integers(0, 30)), int(rng.integers(0, 30))
        blk = np.zeros((h + 2, w + 1), bool)
        blk[1:-1, :-1] = rng.random((h, w)) < rng.uniform(0.0, 0.9)
        blocks.append(blk)
        base.append(off)
        H.append(h)
        W.append(w)
        off += blk.size
    canvas = np.concatenate([b.reshape(-1) for b in blocks])
    which = np.flatnonzero(rng.random(len(blocks)) < 0.8).astype(np.int64)
    for d in range(4):
        out = native.footprint_runs(canvas.view(np.uint8), np.array(base, np.int64), np.array(H, np.int64),
                                    np.array(W, np.int64), which, d)
        cols, co, rws, ro = (np.frombuffer(b or b"", dtype=np.int64) for b in out)
        cols, rws = cols.reshape(-1, 3), rws.reshape(-1, 3)
        for q, c in enumerate(which):
            Bm = blocks[c]
            if d > 0:
                Bm = footprint._dilate(Bm, d)
                Bm[0] = Bm[-1] = False
                Bm[:, -1] = False
            want_c, want_r = footprint._runs(Bm)
            assert np.array_equal(cols[co[q]:co[q + 1]], want_c.reshape(-1, 3)), (c, d)
            assert np.array_equal(rws[ro[q]:ro[q + 1]], want_r.reshape(-1, 3)), (c, d)


@needs_native
def test_footprints_equal_with_and_without_the_compiled_runs(monkeypatch):
    ch = Charts(_charts(3, 30))
    for r, g in ((0, 1), (2, 1), (2, 2), (3, 2)):
        (d1, r1), (d2, r2) = _both(monkeypatch, lambda: ch.footprints(11.0, r, 0, None, g))
        assert np.array_equal(d1, d2) and r1.keys() == r2.keys()
        for c in r1:
            assert np.array_equal(r1[c][0], r2[c][0]) and np.array_equal(r1[c][1], r2[c][1])


@needs_native
@pytest.mark.parametrize("R", [256, 2048])
def test_pack_charts_identical_with_and_without_the_compiled_loops(monkeypatch, R):
    """The whole scale search (coarse cells, fine cells, polish) gives the same atlas."""
    charts = _charts(11, 45)
    (u1, i1), (u2, i2) = _both(monkeypatch, lambda: pack_charts(charts, resolution=R, padding=4))
    assert i1["texels_per_unit"] == i2["texels_per_unit"] and i1["trials"] == i2["trials"]
    assert all(np.array_equal(a, b) for a, b in zip(u1, u2))


@needs_native
def test_asset_atlas_identical_with_and_without_the_compiled_loops(monkeypatch, tmp_path):
    """A real asset's whole unwrap: the same UVs byte for byte either way."""
    from uvtool.jobs.unwrap import unwrap_file

    mesh = shared_mesh("assets/3d-platformer-character.glb")
    outs = []
    for flag in (True, False):
        monkeypatch.setattr(compiled.LOOPS, "enabled", flag)
        out = tmp_path / f"{flag}.obj"
        unwrap_file(str(mesh), str(out), resolution=1024)
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


@needs_native
def test_compiled_loops_refuse_malformed_input():
    """Runs outside their box or the grid, wrong dtypes and blocks past the canvas are
    ValueErrors, not reads or writes out of bounds."""
    a = native.Atlas(16)
    ok_runs = np.array([[0, 0, 1], [1, 0, 0]], np.int32)
    meta = np.array([[0, 2, 2, 2, 1]], np.int32)
    assert a.best(ok_runs, meta) == (0, 0, 0)
    a.put(ok_runs, meta, 0, 0, 0)
    assert a.top == 2
    # the same footprint again: beside the first (key 1), not on it (x = 1: y = 1, key 2)
    assert a.best(ok_runs, meta) == (0, 2, 0)
    bad = [
        (np.array([[0, 0, 5]], np.int32), np.array([[0, 1, 1, 2, 1]], np.int32)),  # run above its box
        (np.array([[3, 0, 0]], np.int32), np.array([[0, 1, 2, 2, 1]], np.int32)),  # column past the width
        (ok_runs, np.array([[0, 3, 2, 2, 1]], np.int32)),  # more runs than given
        (ok_runs, np.array([[0, 2, 17, 2, 1]], np.int32)),  # wider than the grid
        (ok_runs.astype(np.int64), meta),  # wrong dtype
    ]
    for ru, me in bad:
        with pytest.raises(ValueError):
            a.best(ru, me)
    with pytest.raises(ValueError):
        a.put(ok_runs, meta, 0, 15, 0)  # past the right border
    with pytest.raises(ValueError):
        a.put(ok_runs, meta, 1, 0, 0)  # no such orientation
    with pytest.raises(ValueError):
        native.footprint_runs(np.zeros(5, np.uint8), np.array([0], np.int64), np.array([3], np.int64),
                              np.array([3], np.int64), np.array([0], np.int64), 1)
    with pytest.raises(ValueError):
        native.footprint_runs(np.zeros(50, np.uint8), np.array([0], np.int64), np.array([3], np.int64),
                              np.array([3], np.int64), np.array([1], np.int64), 1)


@needs_native
@pytest.mark.parametrize("kw", [1.0, 0.5, 0.0])
def test_orientations_equal_the_numpy_orientations(kw):
    """Every distinct quarter turn that fits, its runs, box and key height (half-even rounding
    as Python's round), in the same order, over two footprint variants and a square too
    small for some turns."""
    ch = Charts(_charts(5, 40))
    fps = [ch.footprints(12.0, 2, 0, None, 1), ch.footprints(12.0, 2, 0, np.arange(0, 40, 3), 1)]
    Rc = int(np.median(fps[0][0].max(1)))  # some charts fit one way only, some not at all
    for c in range(ch.n):
        want = grid._orientations(c, fps, Rc, 1, kw)
        got = grid._native_orientations(c, fps, Rc, 1, kw)
        if not want:
            assert got is None
            continue
        ru, meta, kv = got
        meta = meta.reshape(-1, 5)
        assert kv == [[o[0], o[1]] for o in want]
        for (k, v, r, w, h, kh), m in zip(want, meta):
            assert (m[2], m[3], m[4]) == (w, h, kh)
            assert np.array_equal(ru.reshape(-1, 3)[m[0]:m[0] + m[1]], r)


def _meets(a, b, i, j, grow):
    """Whether segment a-b meets the square [i - grow, i + 1 + grow] x [j - grow, j + 1 + grow]
    (Liang-Barsky clipping: an independent test from the separating axes)."""
    t0, t1 = 0.0, 1.0
    d = b - a
    for k, lo, hi in ((0, i - grow, i + 1 + grow), (1, j - grow, j + 1 + grow)):
        if d[k] == 0:
            if not lo <= a[k] <= hi:
                return False
            continue
        u, v = sorted(((lo - a[k]) / d[k], (hi - a[k]) / d[k]))
        t0, t1 = max(t0, u), min(t1, v)
    return t0 <= t1


@pytest.mark.parametrize("enabled", [True, False])
def test_segment_cells_touch_the_cells_the_segments_meet(monkeypatch, enabled):
    """Footprint boundary cells (compiled and numpy): every cell a segment meets with a margin
    is marked, none is marked that the segment misses by more than the growth; both paths
    mark the same cells; blocks stay apart."""
    if enabled and native is None:
        pytest.skip("the compiled packer loops were not built")
    rng = np.random.default_rng(7)
    W = np.array([9, 14, 5], np.int64)
    H = np.array([11, 6, 5], np.int64)
    st = W + 1
    base = np.r_[0, np.cumsum((H + 2) * st)]
    ns = 60
    seg_chart = rng.integers(0, 3, ns)
    A = rng.random((ns, 2)) * np.c_[W[seg_chart], H[seg_chart]]
    B = rng.random((ns, 2)) * np.c_[W[seg_chart], H[seg_chart]]
    B[:5] = A[:5]  # points
    A[5:10, 1] = np.floor(A[5:10, 1])  # horizontal segments on a cell border
    B[5:10, 1] = A[5:10, 1]
    out = []
    for flag in (enabled, False):
        monkeypatch.setattr(compiled.LOOPS, "enabled", flag)
        canvas = np.zeros(int(base[-1]), bool)
        footprint.segment_cells(canvas, A, B, seg_chart, base, st, W, H, eps=1e-6)
        out.append(canvas)
    assert np.array_equal(out[0], out[1])
    canvas = out[0]
    for c in range(3):
        block = canvas[base[c]:base[c + 1]].reshape(H[c] + 2, st[c])
        assert not block[0].any() and not block[-1].any() and not block[:, -1].any()
        for j in range(H[c]):
            for i in range(W[c]):
                segs = [(A[k], B[k]) for k in np.flatnonzero(seg_chart == c)]
                inner = any(_meets(a, b, i, j, -1e-7) for a, b in segs)
                outer = any(_meets(a, b, i, j, 2e-6) for a, b in segs)
                assert not inner or block[j + 1, i], (c, i, j)
                assert outer or not block[j + 1, i], (c, i, j)


@needs_native
def test_winding_fill_and_segment_cells_refuse_malformed_input():
    rng = np.random.default_rng(3)
    canvas = np.zeros(1000, np.uint8)
    delta = rng.integers(-2, 3, 1000).astype(np.int32)
    want = canvas.astype(bool) | (np.cumsum(delta) != 0)
    native.winding_fill(canvas, delta)
    assert np.array_equal(canvas.astype(bool), want)
    with pytest.raises(ValueError):
        native.winding_fill(np.zeros(10, np.uint8), np.zeros(9, np.int32))
    one = [np.array([0, 30], np.int64), np.array([5], np.int64), np.array([4], np.int64), np.array([3], np.int64)]
    A = np.array([[0.5, 0.5]])
    with pytest.raises(ValueError):  # block past the canvas
        native.segment_cells(np.zeros(20, np.uint8), A, A, np.array([0], np.int64), *one, 1e-6, 4.0)
    with pytest.raises(ValueError):  # no such chart
        native.segment_cells(np.zeros(30, np.uint8), A, A, np.array([1], np.int64), *one, 1e-6, 4.0)
    with pytest.raises(ValueError):  # not finite
        native.segment_cells(np.zeros(30, np.uint8), A, np.array([[np.nan, 1.0]]), np.array([0], np.int64), *one,
                             1e-6, 4.0)
