"""Scanline spans of many triangles, vectorized: the core of the rasterizers.

Each triangle is cut into the pixel rows it touches; on each row its x-interval (on the
row's strip for conservative coverage, on the row's centre line for the centre rule) gives
one run of pixels. The cost is O(rows + pixels) per triangle whatever its shape: a sliver
across the grid costs its length, not its bounding box.

Floating point: an interval end is known to within ``tol`` (``1e-12`` of the corners'
magnitude, about a thousand times the worst rounding error of `strip_range` and
`line_range`). A pixel that is covered or not depending on an end that close to its border
(a tie) is decided by the caller's per-pixel predicate, every other pixel by the interval
alone. So the result is the caller's predicate on ties and the exact closed-set answer
elsewhere.

Used by the UV-space coverage of atlases (`uvtool.raster.coverage`) and by the screen-space
z-buffer of the renderer (`uvtool.raster.zbuffer`).
"""

import numpy as np

#: pixels emitted at once: a block holds fewer than 2 CHUNK (triangle, column, row) triples of
#: int64 and their temporaries, about 70 MB (1 << 21 took 80 MB more on a 100-face fan at 2048
#: for no measurable speed: docs/benchmarks.md, Scaling); the atlas pixel report uses a quarter
#: of it (`uvtool.raster.coverage.REPORT_CHUNK`)
CHUNK = 1 << 19
#: rows cut at once (a few tens of float64 temporaries each)
ROWS = 1 << 16
#: relative accuracy claimed for the interval ends (see the module docstring)
TOL = 1e-12


def scan_setup(X):
    """Per-triangle data of `strip_range` and `line_range`: corners sorted by y, inverse slopes.

    Parameters
    ----------
    X : (m, 3, 2) float64
        Triangle corners (any winding; zero-area triangles allowed).

    Returns
    -------
    S : (8, m) float64
        Rows ``ya, yb, yc`` (corner heights, sorted), ``xa, xb`` (x of the lowest and middle
        corner) and the inverse slopes ``sab, sbc, sac`` (dx/dy of the edges a-b, b-c, a-c;
        0 for a horizontal edge). A triangle with all corners at one height gets ``xa`` its
        smallest and ``xb`` its largest x, so that its section is its whole extent.
    tol : (m,) float64
        Accuracy of the interval ends; ``inf`` where a slope overflows (then the caller's
        predicate decides every pixel of the bounding box).
    """
    X = np.asarray(X, dtype=np.float64).reshape(-1, 3, 2)
    order = np.argsort(X[..., 1], axis=1, kind="stable")
    Y = np.take_along_axis(X[..., 1], order, axis=1)
    Xs = np.take_along_axis(X[..., 0], order, axis=1)
    ya, yb, yc = Y[:, 0], Y[:, 1], Y[:, 2]
    xa, xb, xc = Xs[:, 0], Xs[:, 1], Xs[:, 2]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        sab = np.where(yb > ya, (xb - xa) / (yb - ya), 0.0)
        sbc = np.where(yc > yb, (xc - xb) / (yc - yb), 0.0)
        sac = np.where(yc > ya, (xc - xa) / (yc - ya), 0.0)
        tol = TOL * (1.0 + np.abs(X).max(axis=(1, 2)))
    bad = ~(np.isfinite(sab) & np.isfinite(sbc) & np.isfinite(sac))
    if bad.any():
        sab[bad] = sbc[bad] = sac[bad] = 0.0
        tol[bad] = np.inf
    flat = yc == ya
    if flat.any():
        lo = Xs.min(axis=1)
        hi = Xs.max(axis=1)
        xa = np.where(flat, lo, xa)
        xb = np.where(flat, hi, xb)
    return np.stack([ya, yb, yc, xa, xb, sab, sbc, sac]), tol


def line_range(S, y):
    """x-interval of triangles on horizontal lines.

    Parameters
    ----------
    S : (8, n) float64
        `scan_setup` columns of the triangle of each line.
    y : (n,) float64

    Returns
    -------
    xmin, xmax : (n,) float64
        The closed triangle meets the line at ``[xmin, xmax]`` (``inf, -inf`` if not at all).
    """
    ya, yb, yc, xa, xb, sab, sbc, sac = S
    d = y - ya
    # the long edge a-c on one side, the chain a-b-c on the other (b-c from y = yb on, so
    # that a horizontal edge at the line's height gives both its ends)
    xl = xa + d * sac
    xs = np.where(y < yb, xa + d * sab, xb + (y - yb) * sbc)
    miss = (y < ya) | (y > yc)
    return np.where(miss, np.inf, np.minimum(xl, xs)), np.where(miss, -np.inf, np.maximum(xl, xs))


def strip_range(S, lo, hi):
    """x-interval of triangles on horizontal strips ``lo <= y <= hi``.

    The section of a triangle with the strip is the convex hull of its sections with the
    strip's two lines (clamped to the triangle's height range) and of the middle corner when
    that lies in the strip; the interval is the x-range of those at most five points.

    Parameters
    ----------
    S : (8, n) float64
        `scan_setup` columns of the triangle of each strip.
    lo, hi : (n,) float64

    Returns
    -------
    xmin, xmax : (n,) float64
        ``inf, -inf`` where the strip misses the triangle.
    """
    ya, yb, yc, xa, xb, sab, sbc, sac = S
    xmin = xmax = None
    for y in (lo, hi):
        y = np.minimum(np.maximum(y, ya), yc)
        d = y - ya
        xl = xa + d * sac
        xs = np.where(y < yb, xa + d * sab, xb + (y - yb) * sbc)
        a, b = np.minimum(xl, xs), np.maximum(xl, xs)
        xmin = a if xmin is None else np.minimum(xmin, a)
        xmax = b if xmax is None else np.maximum(xmax, b)
    mid = (yb >= lo) & (yb <= hi)
    xmin = np.where(mid, np.minimum(xmin, xb), xmin)
    xmax = np.where(mid, np.maximum(xmax, xb), xmax)
    miss = (hi < ya) | (lo > yc)
    return np.where(miss, np.inf, xmin), np.where(miss, -np.inf, xmax)


def row_blocks(j0, j1, rows=ROWS):
    """The rows of many triangles, in blocks of about `rows` rows (`runs` of rows).

    Parameters
    ----------
    j0, j1 : (m,) int64
        Inclusive row range of each triangle (empty when ``j1 < j0``).

    Yields
    ------
    t : (n,) int64
        Triangle of each row (non-decreasing; a triangle of more than `rows` rows is split
        over blocks).
    j : (n,) int64
        The row.
    """
    yield from runs(j0, j1, rows)


def runs(lo, hi, chunk=CHUNK):
    """The items of many runs ``[lo, hi]`` (one per owner), in blocks of fewer than ``2 chunk``.

    Parameters
    ----------
    lo, hi : (n,) int64
        Inclusive range of each run (empty when ``hi < lo``).

    Yields
    ------
    r : (k,) int64
        Owner of each item (non-decreasing; a run longer than `chunk` is split over blocks).
    i : (k,) int64
        The item (a column, or a row).
    """
    n = np.maximum(hi - lo + 1, 0)
    live = np.flatnonzero(n)
    if not len(live):
        return
    # pieces of at most `chunk` items, then blocks of consecutive pieces starting within
    # one multiple of `chunk`: a block has fewer than 2 * chunk items
    npc = -(-n[live] // chunk)
    pr = np.repeat(live, npc)
    k = np.arange(len(pr)) - np.repeat(np.cumsum(npc) - npc, npc)
    ps = lo[pr] + k * chunk
    pn = np.minimum(hi[pr] - ps + 1, chunk)
    start = np.cumsum(pn) - pn
    cuts = np.unique(np.searchsorted(start, np.arange(0, start[-1] + pn[-1], chunk)))
    cuts = cuts[cuts < len(pr)]  # (a target past the last piece's start lands after it)
    for b0, b1 in zip(cuts, np.r_[cuts[1:], len(pr)]):
        cnt = pn[b0:b1]
        off = np.cumsum(cnt) - cnt
        r = np.repeat(pr[b0:b1], cnt)
        yield r, np.arange(len(r)) + np.repeat(ps[b0:b1] - off, cnt)


def span_pixels(X, i0, i1, j0, j1, section, shift, test, chunk=CHUNK, rows=ROWS):
    """Pixels of many triangles, row by row: an interval per row, the predicate on its ties.

    Row ``j`` of triangle ``t`` covers the columns ``i`` with ``ceil(xmin + shift[0]) <= i
    <= floor(xmax + shift[1])``, ``[xmin, xmax]`` the triangle's `section` on that row,
    clipped to ``[i0[t], i1[t]]``. Columns whose membership depends on an end within ``tol``
    of an integer go through ``test(t, i, j)`` instead (at most one at each end of a row;
    every column of the box row where ``tol`` is infinite). Cost: O(rows + pixels).

    Parameters
    ----------
    X : (m, 3, 2) float64
        Triangle corners.
    i0, i1, j0, j1 : (m,) int64
        Inclusive column and row ranges (the grid-clipped box; empty rows cover nothing).
    section : callable
        ``section(S, j)`` -> ``(xmin, xmax)`` for rows ``j`` of the triangles whose
        `scan_setup` columns are ``S``, e.g. `line_range` at ``j + 0.5``.
    shift : (float, float)
        Offsets of the two ends (e.g. ``(-0.5, -0.5)`` for pixel centres).
    test : callable
        ``test(t, i, j)`` -> (k,) bool, the exact predicate of the caller.

    Yields
    ------
    t, i, j : (k,) int64
        Triangle, column and row of covered pixels (each triple once over all chunks).
    """
    for t, j, a, b in span_runs(X, i0, i1, j0, j1, section, shift, test, chunk, rows):
        for r, i in runs(a, b, chunk):
            yield t[r], i, j[r]


def span_runs(X, i0, i1, j0, j1, section, shift, test, chunk=CHUNK, rows=ROWS):
    """`span_pixels` as runs: per triangle row, its sure columns and its tie columns that pass.

    Parameters
    ----------
    X, i0, i1, j0, j1, section, shift, test, chunk, rows
        As `span_pixels`.

    Yields
    ------
    t, j : (n,) int64
        Triangle and row of each run.
    a, b : (n,) int64
        Its columns ``a..b`` (inclusive; empty when ``b < a``). The runs of one triangle
        row are disjoint; together they are `span_pixels`' pixels.
    """
    # only the triangles with a pixel in their box (most faces of a large mesh at a small
    # size have none)
    keep = np.flatnonzero((i1 >= i0) & (j1 >= j0))
    X = np.asarray(X, dtype=np.float64).reshape(-1, 3, 2)[keep]
    S, tol = scan_setup(X)
    lo_x = hi_x = None
    for tk, j in row_blocks(j0[keep], j1[keep], rows):
        t = keep[tk]
        xmin, xmax = section(np.take(S, tk, axis=1), j)
        tt = np.take(tol, tk)
        if np.isinf(tt).any():
            # slopes overflowed: test the whole box row, as a brute-force rasterizer would
            if lo_x is None:
                lo_x, hi_x = X[..., 0].min(axis=1), X[..., 0].max(axis=1)
            fb = np.isinf(tt)
            xmin = np.where(fb, lo_x[tk], xmin)
            xmax = np.where(fb, hi_x[tk], xmax)
        a = xmin + shift[0]
        b = xmax + shift[1]
        il = np.take(i0, t).astype(np.float64)
        ih = np.take(i1, t).astype(np.float64)
        with np.errstate(invalid="ignore"):
            # candidates [c0, c1] and sure columns [s0, s1], c0 <= s0 <= c0 + 1, c1 - 1 <= s1 <= c1
            c0 = np.maximum(np.ceil(a - tt), il)
            s0 = np.maximum(np.ceil(a + tt), il)
            c1 = np.minimum(np.floor(b + tt), ih)
            s1 = np.minimum(np.floor(b - tt), ih)
        empty = ~(c0 <= c1)
        none_sure = ~(s0 <= s1)
        c0[empty], c1[empty] = 0, -1
        s0 = np.where(none_sure | empty, c1 + 1, s0).astype(np.int64)
        s1 = np.where(none_sure | empty, c1, s1).astype(np.int64)
        c0 = c0.astype(np.int64)
        c1 = c1.astype(np.int64)
        yield t, j, s0, s1
        # the ties: [c0, s0 - 1] and [s1 + 1, c1], disjoint from the sure run
        for lo, hi in ((c0, s0 - 1), (s1 + 1, c1)):
            for r, i in runs(lo, hi, chunk):
                tr, jr = t[r], j[r]
                ok = test(tr, i, jr)
                if ok.any():
                    yield tr[ok], jr[ok], i[ok], i[ok]
