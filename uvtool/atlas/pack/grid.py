"""The occupancy-grid placement strategy, with its exact best-first candidate search.

Used for at most `uvtool.atlas.pack.search.GRID_MAX_CHARTS` charts (tighter than the
skyline, slower). The atlas is a grid of cells of ``g x g`` pixels (``g = CELL`` from
resolution 1024 on, else 1); each chart comes as its dilated footprint
(`uvtool.atlas.pack.footprint.Charts.footprints`): vertical cell runs ``(a, 3)`` int64
rows ``(i, j0, j1)``, horizontal ones ``(b, 3)`` rows ``(j, i0, i1)``. Integer (cell)
offsets keep every footprint exact: disjoint cells mean disjoint pixels.

Charts, in the order given (largest first), are placed on the occupancy grid (`Atlas`)
over their orientations (4 turns by 90 degrees, `turned_runs`; 8 for charts above 0.1% of
the atlas, also turned by 45 degrees) and column offsets (a stride of ``w // _STRIDE``,
then refined), each at the lowest free row offset, holes under earlier charts included;
the candidate whose centre of mass (row offset plus the footprint's mean row,
`key_height`) is lowest wins (gravity: it sinks into holes; the lowest top instead left
wide gaps, 4-8% less utilization on the shared meshes). Per column the next occupied and
next free rows and the first free stretch of each power-of-two length are tabulated:
every candidate starts at the rows where each of its runs can first fit (a lower bound),
candidates are climbed best bound first, `BATCH` at a time, past the occupied cells their
runs meet (every `_SUB`-th column first, then all), and a candidate whose bound cannot
beat the best key found (a skyline drop gives a feasible one first) is given up. The
search is exact: the result does not depend on the batches.
"""

import math

import numpy as np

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

    ``occ[i, j]``: pixel (column i, row j) is taken by a dilated footprint. ``nocc[i, j]``
    (``j <= R``): the lowest occupied row ``>= j`` (``R`` for none: the border);
    ``nfree[i, j]``: the lowest free row ``>= j`` (``NONE`` for none).
    """

    def __init__(self, R):
        self.R = R
        self.occ = np.zeros((R, R), dtype=bool)
        self.nocc = np.full((R, R + 1), R, dtype=np.int32)
        self.nfree = np.tile(np.arange(R + 1, dtype=np.int32), (R, 1))
        self.nfree[:, R] = NONE
        self.sky = np.zeros(R, dtype=np.int64)  # first row above every occupied pixel
        self.top = 0
        # ffit[i, k]: first row of column i starting a free stretch of at least 2^k rows
        # (R: none); a run of length L >= 2^k meets no occupied row only from there on
        self.K = R.bit_length()
        self.lg = np.r_[-1, np.floor(np.log2(np.arange(1, R + 1))).astype(np.int64)]  # floor(log2 L)
        self.ffit = np.where(2 ** np.arange(self.K) <= R, 0, R)[None].repeat(R, 0).astype(np.int64)

    def lowest(self, runs, xs):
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

        Returns
        -------
        y : (sum b_o,) int64
            Lowest row offset at which no run meets an occupied pixel and the footprint stays
            below row ``R``, for the candidates whose top ``y + h_o`` is the lowest one;
            ``NONE`` for the others.
        """
        R = self.R
        L = R + 1
        cand_h, cand_k, pc, qc, rb, rt, sub = [], [], [], [], [], [], []
        n0 = 0
        for (ru, h, kh), x in zip(runs, xs):
            a, b = len(ru), len(x)
            cand_h.append(np.full(b, h))
            cand_k.append(np.full(b, kh))
            pc.append(n0 + np.repeat(np.arange(b), a))
            qc.append(np.repeat(x, a) + np.tile(ru[:, 0], b))
            rb.append(np.tile(ru[:, 1], b))
            rt.append(np.tile(ru[:, 2], b))
            cs = ru[:, 0]
            sub.append(np.tile((cs % _SUB == 0) | (cs == cs[-1]), b))
            n0 += b
        h = np.concatenate(cand_h)
        kh = np.concatenate(cand_k)
        pc, qc, rb, rt, sub = (np.concatenate(z) for z in (pc, qc, rb, rt, sub))
        # skyline drop: above every occupied pixel of the columns (always free)
        ysky = np.zeros(n0, dtype=np.int64)
        np.maximum.at(ysky, pc, self.sky[qc] - rb)
        fits = ysky + h <= R
        bound = int((ysky + kh)[fits].min()) if fits.any() else R + int(kh.max())
        # lower bound: every run starts at or above its column's first long enough stretch
        y = np.zeros(n0, dtype=np.int64)
        np.maximum.at(y, pc, self.ffit.reshape(-1)[qc * self.K + self.lg[rt - rb + 1]] - rb)
        qc = qc * L
        dead = (y + kh > bound) | (y + h > R)
        # best first: climb the candidates of the lowest bounds in batches; the rest die as
        # soon as their bound passes the best key found
        todo = ~dead
        while todo.any():
            idx = np.flatnonzero(todo)
            if len(idx) > BATCH:
                lbk = (y + kh)[idx]
                idx = idx[np.argpartition(lbk, BATCH - 1)[:BATCH]]
            bat = np.zeros(n0, dtype=bool)
            bat[idx] = True
            todo[idx] = False
            inb = bat[pc]
            bpc, bqc, brb, brt, bsub = pc[inb], qc[inb], rb[inb], rt[inb], sub[inb]
            # first the runs of every _SUB-th column (a lower bound on y), then all of them
            for phase in (0, 1):
                keep = ~dead[bpc] & (bsub if phase == 0 else True)
                y, dead, bound = self._climb(y, dead, bound, h, kh, bpc[keep], bqc[keep], brb[keep], brt[keep],
                                             exact=phase == 1)
            over = todo & (y + kh > bound)
            dead |= over
            todo &= ~over
        y = np.where(dead, ysky, y)  # given up: the drop (feasible) when it fits
        return np.where(y + h <= R, y, NONE)

    def _climb(self, y, dead, bound, h, kh, pc, qc, rb, rt, exact):
        """Raise candidate offsets `y` until their runs (pairs pc, qc, rb, rt) meet nothing.

        Candidates whose top ``y + h`` passes `bound` die; with `exact` (all runs given),
        settled candidates lower the bound.
        """
        R = self.R
        n0 = len(y)
        nocc, nfree = self.nocc.reshape(-1), self.nfree.reshape(-1)
        while len(pc):
            yp = y[pc]
            o = nocc[qc + yp + rb]
            bad = o <= yp + rt
            pcb = pc[bad]
            moved = np.zeros(n0, dtype=bool)
            moved[pcb] = True
            if exact:  # settled candidates (all runs free) are feasible tops
                done = np.zeros(n0, dtype=bool)
                done[pc] = True
                done &= ~moved & ~dead
                if done.any():
                    bound = min(bound, int((y + kh)[done].min()))
            if not bad.any():
                break
            # a run meets row o: it must start at a free row above o, in a free stretch at
            # least as long as the run (a few stretches are skipped at once)
            qb, rbb = qc[bad], rb[bad]
            ln = rt[bad] - rbb
            j = nfree[qb + o[bad]]
            for _ in range(3):
                short = j < R
                short[short] = nocc[qb[short] + j[short]] - j[short] <= ln[short]
                if not short.any():
                    break
                j[short] = nfree[qb[short] + nocc[qb[short] + j[short]]]
            newy = y.copy()
            np.maximum.at(newy, pcb, j - rbb)
            dead = dead | (newy + kh > bound) | (newy + h > R)
            y = np.where(dead, 0, newy)
            keep = (moved & ~dead)[pc]
            pc, qc, rb, rt = pc[keep], qc[keep], rb[keep], rt[keep]
        return y, dead, bound

    def put(self, ru, x, y, h):
        """Occupy vertical runs `ru` at offset (x, y); update the next-row tables below y + h."""
        R = self.R
        ln = ru[:, 2] - ru[:, 1] + 1
        k = np.arange(ln.sum()) - np.repeat(np.cumsum(ln) - ln, ln)
        self.occ.reshape(-1)[np.repeat((x + ru[:, 0]) * R + y + ru[:, 1], ln) + k] = True
        w = int(ru[:, 0].max()) + 1
        T = y + h
        sub = self.occ[x:x + w, :T]
        ar = np.arange(T, dtype=np.int32)
        for tab, val in ((self.nocc, np.where(sub, ar, R)), (self.nfree, np.where(sub, NONE, ar))):
            val = np.concatenate([val, tab[x:x + w, T:T + 1]], axis=1)
            tab[x:x + w, :T] = np.minimum.accumulate(val[:, ::-1], axis=1)[:, :0:-1]
        np.maximum.at(self.sky, x + ru[:, 0], y + ru[:, 2] + 1)
        self.top = max(self.top, T)
        # first-fit table of the columns: the running maximum of the free stretch lengths,
        # counted per power of two
        P = np.maximum.accumulate(self.nocc[x:x + w, :R] - np.arange(R, dtype=np.int32), axis=1)
        K = self.K
        cls = self.lg[P] + 1  # 0: no free row yet
        cnt = np.bincount((np.arange(w)[:, None] * (K + 1) + cls).reshape(-1), minlength=w * (K + 1))
        self.ffit[x:x + w] = np.cumsum(cnt.reshape(w, K + 1), axis=1)[:, :K]


def place(order, fps, R, g=1, kw=1.0):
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

    Returns
    -------
    height : int or float
        Rows used (``<= R``: all placed); when a chart finds no room, ``R / f`` with ``f``
        the fraction of the footprint area placed (``inf`` if none).
    place : (n, 4) int64
        Column offset, row offset, turn k (by k * 90 degrees) and variant of each chart.
    """
    Rc = R // g
    atlas = Atlas(Rc)
    place = np.zeros((len(order), 4), dtype=np.int64)
    dims0 = fps[0][0]
    total = float((dims0[:, 0] * dims0[:, 1]).sum())
    done = 0.0
    for c in order:
        opts = []  # (k, v, cell runs, w, h) of each orientation that fits the square
        for v, (dims, runs) in enumerate(fps):
            if c not in runs:
                continue
            W, H = int(dims[c, 0]), int(dims[c, 1])
            cols, rows = runs[c]
            for k in range(4):
                ru, w, h = turned_runs(k, W // g, H // g, cols, rows)
                if w <= Rc and h <= Rc and len(ru):
                    opts.append((k, v, ru, w, h, key_height(ru, h, kw)))
        if not opts:
            return (R / (done / total) if done > 0 else math.inf), place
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
            _, x, yy = _best(atlas.lowest([(o[2], o[4], o[5])], xr), [o], xr)
        k, v, ru, w, h, _ = opts[i]
        atlas.put(ru, x, yy, h)
        place[c] = (g * x, g * yy, k, v)
        done += float(dims0[c, 0] * dims0[c, 1])
    return g * atlas.top, place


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
