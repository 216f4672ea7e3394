"""The occupancy-grid placement strategy, with its exact best-first candidate search.

Used for at most `uvtool.atlas.pack.search.GRID_MAX_CHARTS` charts (tighter than the
skyline; the search runs compiled, `uvtool.atlas.pack.compiled`). The atlas is a grid of
cells of ``g x g`` pixels (``g = CELL`` from resolution 1024 on, else 1); each chart comes as its dilated footprint
(`uvtool.atlas.pack.footprint.Charts.footprints`): vertical cell runs ``(a, 3)`` int64
rows ``(i, j0, j1)``, horizontal ones ``(b, 3)`` rows ``(j, i0, i1)``. Integer (cell)
offsets keep every footprint exact: disjoint cells mean disjoint pixels.

Charts, in the order given (largest first), are placed on the occupancy grid (`Atlas`)
over their orientations (4 turns by 90 degrees, `turned_runs`; more for charts above 0.1% of
the atlas when `footprint.VARIANTS` has extra angles) and column offsets (a stride of ``w // _STRIDE``,
then refined), each at the lowest free row offset, holes under earlier charts included;
the candidate whose centre of mass (row offset plus the footprint's mean row,
`key_height`) is lowest wins (gravity: it sinks into holes; the lowest top instead left
wide gaps, 4-8% less utilization on the shared meshes). Per column the next occupied and
next free rows and the first free stretch of each length class (`FIT_CLASSES` per octave)
are tabulated, and updated incrementally by every placement (`Atlas.put`: only the rows a
footprint changes, from the stretch under it up to its top): every candidate starts at
the rows where each of its runs can first fit (a lower bound), candidates are climbed
best bound first, `BATCH` at a time, past the occupied cells their runs meet (every
`_SUB`-th column first, then all), and a candidate whose bound cannot beat the best key
found (a skyline drop gives a feasible one first; the refinement around the coarse winner
starts from the winner's key) is given up. The search is exact: the result does not
depend on the batches, the bounds or the table update order.
"""

import math

import numpy as np

from .compiled import LOOPS

#: column offsets are first scanned with a stride of w // _STRIDE, then refined around the best
_STRIDE = 8
#: the first climb of the placement search uses the runs of every _SUB-th column
_SUB = 4
#: candidates climbed at a time, lowest bounds first
BATCH = 256
#: cell size (pixels) of the placement search at resolutions >= 1024
CELL = 2
#: "no free row" in the next-free table
NONE = 1 << 29
#: run length classes per octave of the first-fit table (`Atlas.ffit`): finer classes give
#: tighter lower bounds to the placement search
FIT_CLASSES = 4


def turned_runs(k, W, H, cols, rows):
    """Vertical runs ``(i, j0, j1)``, width and height of a footprint turned by k * 90 degrees.

    Rotation k maps pixel (i, j) of a ``W x H`` footprint to: k=1 ``(H-1-j, i)``,
    k=2 ``(W-1-i, H-1-j)``, k=3 ``(j, W-1-i)`` (counter-clockwise turns).
    """
    if k == 0:
        return cols, W, H
    if k == 1:
        out = np.stack([H - 1 - rows[:, 0], rows[:, 1], rows[:, 2]], 1)[::-1]
        return out, H, W
    if k == 2:
        return np.stack([W - 1 - cols[:, 0], H - 1 - cols[:, 2], H - 1 - cols[:, 1]], 1)[::-1], W, H
    return np.stack([rows[:, 0], W - 1 - rows[:, 2], W - 1 - rows[:, 1]], 1), H, W


class Atlas:
    """Occupancy of the ``R x R`` atlas with, per column, the next occupied / free row.

    The occupancy itself (cell (column i, row j) taken by a dilated footprint) is kept only
    through the tables: ``nocc[i, j]`` (``j <= R``): the lowest occupied row ``>= j`` (``R``
    for none: the border); ``nfree[i, j]``: the lowest free row ``>= j`` (``NONE`` for none);
    row j of column i is occupied exactly when ``nocc[i, j] == j``. All tables are updated
    incrementally by `put`.
    """

    def __init__(self, R):
        self.R = R
        self.nocc = np.full((R, R + 1), R, dtype=np.int32)
        self.nfree = np.tile(np.arange(R + 1, dtype=np.int32), (R, 1))
        self.nfree[:, R] = NONE
        self.sky = np.zeros(R, dtype=np.int64)  # first row above every occupied pixel
        self.top = 0
        # ffit[i, k]: first row of column i starting a free stretch of at least thr[k] rows
        # (R: none; thr: FIT_CLASSES lengths per octave, from 1 to R); a run of length
        # L >= thr[k] meets no occupied row only from there on
        thr = np.unique(np.ceil(2.0 ** (np.arange(FIT_CLASSES * R.bit_length()) / FIT_CLASSES) - 1e-9))
        self.thr = thr[thr <= R].astype(np.int64)
        self.K = len(self.thr)
        # lg[L]: the class of a run of length L (the largest k with thr[k] <= L)
        self.lg = np.searchsorted(self.thr, np.arange(R + 1), side="right") - 1
        self.ffit = np.zeros((R, self.K), dtype=np.int64)

    def lowest(self, runs, xs, known=None):
        """Lowest free row offset of footprints at column offsets (exact, holes included).

        Only candidates that can still reach the lowest top are followed (branch and
        bound): a skyline drop gives a feasible top first, and a candidate whose top
        exceeds the best one found is given up.

        Parameters
        ----------
        runs : list of ((a_o, 3) int64, h_o)
            Vertical runs of each footprint (sorted by column) and its height.
        xs : list of (b_o,) int64
            Column offsets tried for footprint o (the footprint fits the width there).
        known : int or None
            A key (row offset plus key height) that one of the candidates is known to reach
            (every candidate whose key passes it is then given up from the start).

        Returns
        -------
        y : (sum b_o,) int64
            Lowest row offset at which no run meets an occupied pixel and the footprint stays
            below row ``R``, for the candidates whose top ``y + h_o`` is the lowest one;
            ``NONE`` for the others.
        """
        R = self.R
        L = R + 1
        K = self.K
        ffit = self.ffit.reshape(-1)
        nb = np.array([len(x) for x in xs])
        na = np.array([len(o[0]) for o in runs])
        offs = np.r_[0, np.cumsum(nb)]
        roff = np.r_[0, np.cumsum(na)]
        n0 = int(offs[-1])
        h = np.repeat([o[1] for o in runs], nb).astype(np.int64)
        kh = np.repeat([o[2] for o in runs], nb).astype(np.int64)
        # every orientation's runs, concatenated (orientation o: rows roff[o]:roff[o + 1])
        RU = np.concatenate([o[0] for o in runs])
        CS, RB, RT = RU[:, 0], RU[:, 1], RU[:, 2]
        # the runs of the first climb: every _SUB-th column and the last one
        SB = (CS % _SUB == 0) | (CS == np.repeat(CS[roff[1:] - 1], na))
        # per orientation, over all its offsets at once ((b, a) offsets x runs): the skyline
        # drop (above every occupied pixel of the columns: always free) and the lower bound
        # (every run starts at or above its column's first long enough stretch)
        ysky = np.zeros(n0, dtype=np.int64)
        y = np.zeros(n0, dtype=np.int64)
        LG = self.lg[RT - RB + 1]
        for o, x in enumerate(xs):
            r = slice(roff[o], roff[o + 1])
            rb = RB[r]
            q = x[:, None] + CS[r]
            sl = slice(offs[o], offs[o + 1])
            ysky[sl] = np.maximum((self.sky[q] - rb).max(1), 0)
            y[sl] = np.maximum((ffit[q * K + LG[r]] - rb).max(1), 0)
        X = np.concatenate(xs)
        ori = np.repeat(np.arange(len(xs)), nb)
        fits = ysky + h <= R
        bound = int((ysky + kh)[fits].min()) if fits.any() else R + int(kh.max())
        if known is not None:
            bound = min(bound, int(known))
        dead = (y + kh > bound) | (y + h > R)
        # best first: climb the candidates of the lowest bounds in batches; the rest die as
        # soon as their bound passes the best key found
        todo = ~dead
        while True:
            idx = np.flatnonzero(todo)
            if not len(idx):
                break
            if len(idx) > BATCH:
                idx = np.sort(idx[np.argpartition((y + kh)[idx], BATCH - 1)[:BATCH]])
            todo[idx] = False
            # the pairs (candidate, run) of the batch; candidates numbered 0.. within it
            oi = ori[idx]
            cnt = na[oi]
            pl = np.repeat(np.arange(len(idx)), cnt)
            r = np.arange(len(pl)) + np.repeat(roff[oi] - (np.cumsum(cnt) - cnt), cnt)
            Z = np.stack([pl, (X[idx][pl] + CS[r]) * L, RB[r], RT[r] - RB[r]])
            yl, dl, hl, kl = y[idx], dead[idx], h[idx], kh[idx]
            # first the runs of every _SUB-th column (a lower bound on y), then all of them
            yl, dl, bound = self._climb(yl, dl, bound, hl, kl, Z[:, SB[r]], exact=False)
            yl, dl, bound = self._climb(yl, dl, bound, hl, kl, Z[:, ~dl[pl]], exact=True)
            y[idx], dead[idx] = yl, dl
            over = todo & (y + kh > bound)
            dead |= over
            todo &= ~over
        y = np.where(dead, ysky, y)  # given up: the drop (feasible) when it fits
        return np.where(y + h <= R, y, NONE)

    def _climb(self, y, dead, bound, h, kh, Z, exact):
        """Raise candidate offsets `y` until their runs meet nothing.

        `Z` (4, m) int64: per (candidate, run) pair, the candidate, the run's column as a flat
        table offset, its first row and its length minus one. Candidates whose top
        ``y + h`` passes `bound` die; with `exact` (all runs given), settled candidates lower
        the bound.
        """
        R = self.R
        n0 = len(y)
        nocc, nfree = self.nocc.reshape(-1), self.nfree.reshape(-1)
        while Z.shape[1]:
            p = y[Z[0]] + Z[2]  # first row of each run
            o = nocc[Z[1] + p]
            bad = o <= p + Z[3]
            Zb = Z[:, bad]
            moved = np.zeros(n0, dtype=bool)
            moved[Zb[0]] = True
            if exact:  # settled candidates (all runs free) are feasible tops
                done = np.zeros(n0, dtype=bool)
                done[Z[0]] = True
                done &= ~moved & ~dead
                if done.any():
                    bound = min(bound, int((y + kh)[done].min()))
            if not Zb.shape[1]:
                break
            # a run meets row o: it must start at a free row above o, in a free stretch at
            # least as long as the run (a few stretches are skipped at once)
            qb, ln = Zb[1], Zb[3]
            j = nfree[qb + o[bad]]
            for _ in range(3):
                sh = np.flatnonzero(j < R)
                js = j[sh]
                nx = nocc[qb[sh] + js]
                m = nx - js <= ln[sh]
                if not m.any():
                    break
                sh = sh[m]
                j[sh] = nfree[qb[sh] + nx[m]]
            np.maximum.at(y, Zb[0], j - Zb[2])
            dead = dead | (y + kh > bound) | (y + h > R)
            y[dead] = 0
            Z = Z[:, (moved & ~dead)[Z[0]]]
        return y, dead, bound

    def put(self, ru, x, y, h):
        """Occupy vertical runs `ru` at offset (x, y); update the tables incrementally.

        In a column whose new runs span rows ``a..b``, the next-occupied and next-free
        entries change only from the start ``lo`` of the stretch (free or occupied) holding
        row ``a - 1`` up to ``b``: below ``lo`` every entry points below ``a`` (``lo`` is found
        by bisection, both tables being nondecreasing along a column). The windows
        ``lo..b`` of all touched columns are rewritten at once: by direct writes where a
        column gains one run (`_put_one`), else by suffix minima over the old occupancy,
        ``nocc[j] == j``, and the new runs (`_put_many`; one flat pass). The first-fit
        entries that pointed at or above ``lo`` are found again by hopping from free stretch
        to free stretch upwards. Work: the rows rewritten (about the footprint's area), not
        the columns' whole height.
        """
        R = self.R
        L = R + 1
        c = x + ru[:, 0]
        j0, j1 = y + ru[:, 1], y + ru[:, 2]
        nocc, nfree = self.nocc.reshape(-1), self.nfree.reshape(-1)
        # per touched column (runs grouped by column): the lowest new row a, the highest b
        first = np.flatnonzero(np.r_[True, c[1:] != c[:-1]])
        col = c[first]
        a = np.minimum.reduceat(j0, first)
        b = np.maximum.reduceat(j1, first)
        base = col * L
        # lo: the first row j < a with nocc[j] > a (free stretch under a) or nfree[j] >= a
        # (occupied stretch under a); a when there is none. Bisection over [lo, lo + n).
        lo, n = np.zeros_like(a), a.copy()
        for _ in range(int(a.max()).bit_length()):
            half = n >> 1
            q = base + lo + half
            go = (nocc[q] <= a) & (nfree[q] < a) & (n > 0)
            lo = np.where(go, lo + half + 1, lo)
            n = np.where(go, n - half - 1, half)
        cnt = np.diff(np.r_[first, len(c)])
        one = np.flatnonzero(cnt == 1)
        if len(one):  # columns of one new run: direct writes
            self._put_one(base[one], a[one], b[one], lo[one])
        many = np.flatnonzero(cnt > 1)
        if len(many):  # columns of several new runs: suffix minima
            rsel = np.flatnonzero(np.repeat(cnt > 1, cnt))
            self._put_many(base[many], b[many], lo[many], np.repeat(np.arange(len(many)), cnt[many]),
                           j0[rsel], j1[rsel])
        np.maximum.at(self.sky, c, j1 + 1)
        self.top = max(self.top, y + h)
        # first-fit entries at or above lo: hop up the free stretches from lo
        ff = self.ffit[col]
        ci, kk = np.nonzero(ff >= lo[:, None])
        need = self.thr[kk]
        bc = base[ci]
        j = nfree[bc + lo[ci]].astype(np.int64)
        res = np.full(len(ci), R, dtype=np.int64)
        act = np.arange(len(ci))
        while len(act):
            jj = j[act]
            alive = jj < R
            act, jj = act[alive], jj[alive]
            if not len(act):
                break
            o = nocc[bc[act] + jj]
            ok = o - jj >= need[act]
            res[act[ok]] = jj[ok]
            act, o = act[~ok], o[~ok]
            j[act] = nfree[bc[act] + o]
        ff[ci, kk] = res
        self.ffit[col] = ff


    def _put_one(self, base, a, b, lo):
        """Table updates of columns (flat row offsets `base`) that gain one run ``a..b`` each,
        with ``lo`` as in `put`: rows ``a..b`` are occupied up to ``b`` and free from
        ``nfree[b + 1]`` on; rows ``lo..a - 1`` form one stretch: free ones now meet ``a``,
        occupied ones are now free from ``nfree[b + 1]`` on."""
        nocc, nfree = self.nocc.reshape(-1), self.nfree.reshape(-1)
        nxt = nfree[base + b + 1]
        below_free = nocc[base + np.maximum(a - 1, 0)] != a - 1  # (no row below when lo == a)
        ln = b + 1 - a
        rows = np.arange(int(ln.sum())) + np.repeat(a - (np.cumsum(ln) - ln), ln)
        at = np.repeat(base, ln) + rows
        nocc[at] = rows
        nfree[at] = np.repeat(nxt, ln)
        ln = a - lo
        rows = np.arange(int(ln.sum())) + np.repeat(lo - (np.cumsum(ln) - ln), ln)
        at = np.repeat(base, ln) + rows
        f = np.repeat(below_free, ln)
        nocc[at[f]] = np.repeat(a, ln)[f]
        nfree[at[~f]] = np.repeat(nxt, ln)[~f]

    def _put_many(self, base, b, lo, rc, j0, j1):
        """Table updates of columns (flat row offsets `base`) that gain several runs ``j0..j1``
        (run i in column ``rc[i]``; rows up to ``b``), with ``lo`` as in `put`: over the
        windows ``b + 1`` down to ``lo``, the last column first, the suffix minima of the
        occupied (old: ``nocc[j] == j``, or new) and free rows are running minima (row
        ``b + 1`` keeps its entries: the tails)."""
        R = self.R
        nocc, nfree = self.nocc.reshape(-1), self.nfree.reshape(-1)
        nw = len(base)
        wl = (b + 2 - lo)[::-1]
        top = (b + 1)[::-1]
        woff = np.cumsum(wl) - wl
        seg = np.repeat(np.arange(nw), wl)  # window t holds column nw - 1 - t
        rows = np.repeat(top + woff, wl) - np.arange(len(seg))
        flat = np.repeat(base[::-1], wl) + rows
        # occupancy in the windows: the old one, or a new run (marked by its start and end)
        rc = nw - 1 - rc
        mark = np.zeros(len(seg) + 1, dtype=np.int32)
        pos = woff[rc] + top[rc] - j1
        mark[pos] = 1
        mark[pos + (j1 - j0 + 1)] = -1
        old = nocc[flat]
        taken = (old == rows) | (np.cumsum(mark[:-1]) > 0)
        # running minima per window: window t is shifted down by t * 2^31 so that none sees
        # the values of the one before it
        shift = seg.astype(np.int64) << 31
        for tab, v_in, v_out, tl in ((nocc, rows, R, old[woff]), (nfree, NONE, rows, nfree[flat[woff]])):
            val = np.where(taken, v_in, v_out) - shift
            val[woff] = tl - shift[woff]
            tab[flat] = np.minimum.accumulate(val) + shift


def place(order, fps, R, g=1, kw=1.0, turned=None, scratch=None):
    """Place footprints, in `order`, each at its lowest top over orientations and offsets.

    The search runs on cells of ``g x g`` pixels: a footprint covers the cells its pixels
    touch, at offsets that are multiples of `g`, so disjoint cells mean disjoint pixels.

    Parameters
    ----------
    order : (n,) int64
        Charts in placement order.
    fps : list of (dims, runs)
        Footprints (`uvtool.atlas.pack.footprint.Charts.footprints`) of every orientation
        variant (runs only for the charts tried in that variant).
    R : int
    g : int
        Cell size in pixels.
    kw : float
        Placement key: ``kw`` times the height of the candidate's centre of mass plus
        ``1 - kw`` times the height of its top (1: centre of mass, 0: lowest top).
    turned : dict or None
        Orientations of the charts by (chart, kw) and by (footprint, kw), kept across calls on
        the same `fps` (placements of other orders at the same scale).
    scratch : dict or None
        Compiled grids by size, reused (emptied) across the calls of one search: a new one
        is tens of MB of fresh pages at 2048 (3.6 ms at 1028 cells a side).

    Returns
    -------
    height : int or float
        Rows used (``<= R``: all placed); when a chart finds no room, ``R / f`` with ``f``
        the fraction of the footprint area placed (``inf`` if none).
    place : (n, 4) int64
        Column offset, row offset, turn k (by k * 90 degrees) and variant of each chart.
    """
    Rc = R // g
    place = np.zeros((len(order), 4), dtype=np.int64)
    turned = {} if turned is None else turned
    native = LOOPS.enabled
    if native and scratch is not None and Rc in scratch:
        atlas = scratch[Rc]
        atlas.reset()
    else:
        atlas = LOOPS.native.Atlas(Rc) if native else Atlas(Rc)
        if native and scratch is not None:
            scratch[Rc] = atlas
    dims0 = fps[0][0]
    total = float((dims0[:, 0] * dims0[:, 1]).sum())
    done = 0.0
    for c in order:
        key = (c, kw, native)
        opts = turned.get(key)
        if opts is None:
            # charts of equal footprints (a low-poly model's repeated quads and triangles) share
            # their orientations
            same = tuple((int(d[c, 0]), int(d[c, 1]), ru[c][0].tobytes()) if c in ru else None for d, ru in fps)
            opts = turned.get((same, kw, native))
            if opts is None:
                opts = turned[same, kw, native] = (_native_orientations if native else _orientations)(c, fps, Rc, g, kw)
            turned[key] = opts
        if not opts:
            return (R / (done / total) if done > 0 else math.inf), place
        if native:
            best = atlas.place(opts[0], opts[1])  # (the winner, occupied)
            if best is None:
                return (R / (done / total) if done > 0 else math.inf), place
            i, x, yy = best
            k, v = opts[2][i]
        else:
            # coarse scan of the offsets, then every offset around the coarse winner
            sts = [max(1, o[3] // _STRIDE) for o in opts]
            xs = [np.arange(0, Rc - o[3] + 1, s_) for o, s_ in zip(opts, sts)]
            y = atlas.lowest([(o[2], o[4], o[5]) for o in opts], xs)
            best = _best(y, opts, xs)
            if best is None:
                return (R / (done / total) if done > 0 else math.inf), place
            i, x, yy = best
            if sts[i] > 1:
                o = opts[i]
                xr = [np.arange(max(0, x - sts[i] + 1), min(Rc - o[3], x + sts[i] - 1) + 1)]
                _, x, yy = _best(atlas.lowest([(o[2], o[4], o[5])], xr, yy + o[5]), [o], xr)
            k, v, ru, _, h, _ = opts[i]
            atlas.put(ru, x, yy, h)
        place[c] = (g * x, g * yy, k, v)
        done += float(dims0[c, 0] * dims0[c, 1])
    return g * atlas.top, place


def _native_orientations(c, fps, Rc, g, kw):
    """`_orientations` by the compiled loop: (runs, options, turns) as `_packc.Atlas.place`
    takes them (int32 runs (a, 3), options (n, 5) rows (first run, run count, w, h, key
    height), turns (n, 2) rows (k, v)); None when no orientation fits."""
    variants = []
    for v, (dims, runs) in enumerate(fps):
        if c in runs:
            cols, rows = runs[c]
            variants.append((v, cols, rows, int(dims[c, 0]) // g, int(dims[c, 1]) // g))
    ru, meta, kv = LOOPS.native.orientations(variants, Rc, float(kw))
    if not meta:
        return None
    return (np.frombuffer(ru, np.int32), np.frombuffer(meta, np.int32),
            np.frombuffer(kv, np.int32).reshape(-1, 2).tolist())


def _orientations(c, fps, Rc, g, kw):
    """(k, v, cell runs, w, h, key height) of each distinct orientation of chart c that fits the square."""
    opts, seen = [], set()
    for v, (dims, runs) in enumerate(fps):
        if c not in runs:
            continue
        W, H = int(dims[c, 0]), int(dims[c, 1])
        cols, rows = runs[c]
        for k in range(4):
            ru, w, h = turned_runs(k, W // g, H // g, cols, rows)
            # a turn whose cells equal an earlier one's (a rectangle's half turn) never wins
            # (`_best`: ties go to the first orientation): not searched
            key = (w, h, ru.tobytes())
            if w <= Rc and h <= Rc and len(ru) and key not in seen:
                seen.add(key)
                opts.append((k, v, ru, w, h, key_height(ru, h, kw)))
    return opts


def key_height(ru, h, kw=1.0):
    """Key height of a footprint of vertical runs `ru` and height `h` (rounded): the
    placement key of a candidate is its row offset plus this. ``kw`` times the mean row of
    the footprint cells (the height of its centre of mass) plus ``1 - kw`` times `h` (its
    top)."""
    ln = ru[:, 2] - ru[:, 1] + 1
    com = float(((ru[:, 1] + ru[:, 2]) * ln).sum()) / (2.0 * ln.sum())
    return round(kw * com + (1.0 - kw) * h)


def _best(y, opts, xs):
    """(orientation, x, y) of the lowest top among candidates (ties: lower x, first orientation)."""
    oi = np.concatenate([np.full(len(x), i) for i, x in enumerate(xs)])
    xx = np.concatenate(xs)
    hh = np.array([o[5] for o in opts])[oi]
    ok = y < NONE
    if not ok.any():
        return None
    top = np.where(ok, y + hh, NONE)
    j = np.lexsort((oi, xx, top))[0]
    return int(oi[j]), int(xx[j]), int(y[j])
